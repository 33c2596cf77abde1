// The checks of every merge of shard files (shards.hpp).
#include "shards.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "armada/error.hpp"
#include "sweep_table.hpp"

namespace armada::detail {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

shard_doc read_shard(const shard_kind& kind, const std::string& file) {
  shard_doc s{file, {}, {}};
  std::ifstream in(file);
  if (!in) throw input_error(file + ": cannot open the shard file");
  try {
    s.doc = json::parse(in);
  } catch (const json::exception& e) {
    throw input_error(file + ": not a shard file: not JSON (" + std::string(e.what()) + ")");
  }
  const json& format = field(s, kind.format_key, &json::is_number_integer, "an integer");
  if (format.get<int>() != 1)
    throw input_error(file + ": field '" + kind.format_key + "' is " + format.dump() + ": this armada reads shard format 1");
  field(s, "armada_version", &json::is_string, "a string");
  field(s, kind.items, &json::is_array, "an array");
  for (const char* k : {"shard.index", "shard.count"}) field(s, k, &json::is_number_unsigned, "an integer >= 0");
  s.shard = {s.doc["shard"]["index"].get<int>(), s.doc["shard"]["count"].get<int>()};
  if (s.shard.count < 1 || s.shard.index >= s.shard.count)
    throw input_error(file + ": field 'shard' is " + shard_name(s.shard) + ": I/N needs 0 <= I < N");
  kind.check(s);
  return s;
}

/// The shard files that `arg` names: the file itself, or a folder's PREFIX*.json.
std::vector<std::string> shard_files(const shard_kind& kind, const std::string& arg) {
  std::error_code ec;
  if (!fs::is_directory(arg, ec)) {
    if (!fs::exists(arg, ec)) throw input_error(arg + ": no such shard file or folder");
    return {arg};
  }
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(arg, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with(kind.prefix) && name.ends_with(".json")) files.push_back(e.path().string());
  }
  if (ec) throw input_error(arg + ": cannot list the folder: " + ec.message());
  if (files.empty()) throw input_error(arg + ": holds no shard file (" + kind.prefix + "I-of-N.json, written by " + kind.writer + ")");
  std::sort(files.begin(), files.end());
  return files;
}

/// Every shard must agree with the first on what makes it the same study.
void check_same_study(const shard_kind& kind, const std::vector<shard_doc>& shards) {
  const shard_doc& a = shards.front();
  std::vector<std::pair<std::string, std::string>> fields = {{"armada_version", "armada version"}};
  fields.insert(fields.end(), kind.same.begin(), kind.same.end());
  fields.emplace_back("shard.count", "shard count N");
  for (const shard_doc& b : shards)
    for (const auto& [path, what] : fields) {
      std::string pointer(1, '/');
      pointer += path;
      std::replace(pointer.begin(), pointer.end(), '.', '/');
      const json::json_pointer p(pointer);
      if (a.doc.at(p) != b.doc.at(p))
        throw input_error("shards of different studies: " + what + " differs (field '" + path + "'): " + a.file + " has " +
                          a.doc.at(p).dump() + ", " + b.file + " has " + b.doc.at(p).dump());
    }
}

}  // namespace

const json& field(const shard_doc& s, const std::string& path, bool (json::*is)() const noexcept, const char* kind) {
  const json* j = &s.doc;
  std::size_t from = 0;
  while (true) {
    const auto dot = path.find('.', from);
    const std::string key = path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!j->is_object() || !j->contains(key)) throw input_error(s.file + ": not a shard file: field '" + path + "' is missing");
    j = &(*j)[key];
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  if (!((*j).*is)()) throw input_error(s.file + ": not a shard file: field '" + path + "' is not " + kind);
  return *j;
}

std::string shard_name(const sweep_shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

void write_shard_file(const std::string& file, const json& doc) {
  const std::string part = file + ".part";
  {
    std::ofstream f(part);
    f << doc.dump(1) << "\n";
    f.close();
    if (!f) throw std::runtime_error(part + ": cannot write");
  }
  std::error_code ec;
  fs::rename(part, file, ec);
  if (ec) throw std::runtime_error(file + ": cannot write: " + ec.message());
}

json shard_header(const shard_kind& kind, const sweep_shard& shard) {
  json j;
  j[kind.format_key] = 1;
  j["armada_version"] = armada_version();
  j["shard"] = {{"index", shard.index}, {"count", shard.count}};
  return j;
}

merged_shards merge_shards(const shard_kind& kind, const std::vector<std::string>& args) {
  if (args.empty()) throw input_error("merge: give the shard files or their folders");
  merged_shards m;
  for (const std::string& arg : args)
    for (const std::string& f : shard_files(kind, arg)) m.docs.push_back(read_shard(kind, f));
  check_same_study(kind, m.docs);
  const int n = m.docs.front().shard.count;
  const std::size_t total = kind.total(m.docs.front().doc);

  // Each shard once, and every shard.
  std::map<int, const shard_doc*> by_index;
  for (const shard_doc& s : m.docs) {
    const auto [it, fresh] = by_index.emplace(s.shard.index, &s);
    if (!fresh)
      throw input_error("overlapping shards: shard " + shard_name(s.shard) + " is given twice (" + it->second->file + " and " + s.file + ")");
  }
  std::string missing;
  for (int i = 0; i < n; ++i)
    if (!by_index.contains(i)) missing += (missing.empty() ? "" : ", ") + shard_name({i, n});
  if (!missing.empty()) {
    std::string given;
    for (const auto& [i, s] : by_index) given += (given.empty() ? "" : ", ") + shard_name(s->shard) + " (" + s->file + ")";
    throw input_error("missing shards: " + missing + " of this study (given: " + given + ")");
  }

  // Each shard holds exactly its items (shard_cells).
  m.items.assign(total, {nullptr, nullptr});
  for (const auto& [i, s] : by_index) {
    const std::vector<std::size_t> mine = shard_cells(total, s->shard);
    const std::set<std::size_t> expected(mine.begin(), mine.end());
    std::set<std::size_t> seen;
    for (const json& c : s->doc[kind.items]) {
      if (!c.is_object() || !c.contains(kind.item) || !c[kind.item].is_number_unsigned())
        throw input_error(s->file + ": not a shard file: an entry of '" + kind.items + "' without field '" + kind.item + "' (its index)");
      const auto k = c[kind.item].get<std::size_t>();
      const std::string name = kind.item + " " + std::to_string(k);
      if (k >= total) throw input_error(s->file + ": " + name + " is outside the study's " + std::to_string(total) + " " + kind.items);
      if (!expected.contains(k))
        throw input_error("overlapping shards: " + s->file + " (shard " + shard_name(s->shard) + ") holds " + name + ", one of shard " +
                          shard_name({static_cast<int>(k % static_cast<std::size_t>(n)), n}));
      if (!seen.insert(k).second) throw input_error("overlapping " + kind.items + ": " + s->file + " holds " + name + " twice");
      m.items[k] = {s, &c};
    }
    std::string absent;
    for (std::size_t k : mine)
      if (!seen.contains(k)) absent += (absent.empty() ? "" : ", ") + std::to_string(k);
    if (!absent.empty())
      throw input_error("missing " + kind.items + ": " + s->file + " (shard " + shard_name(s->shard) + ") lacks " + kind.item + "(s) " +
                        absent + " (a shard that did not finish?)");
  }
  return m;
}

}  // namespace armada::detail
