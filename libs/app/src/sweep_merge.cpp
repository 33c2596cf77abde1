// `armada sweep merge`: the shard files of one sweep back into its sweep.csv and sweep.html,
// refusing shards that are not exactly the shards of one sweep.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <set>

#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/out_dir.hpp"
#include "sweep_table.hpp"

namespace armada {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// One shard file as read: its path (for messages) and its document.
struct shard_doc {
  std::string file;
  json doc;
  sweep_shard shard;
};

/// `doc` at the dotted `path` (e.g. "grid.delays"), which must hold a value of the kind
/// `is` accepts; else input_error naming the file and the field.
const json& field(const shard_doc& s, const std::string& path, bool (json::*is)() const noexcept, const char* kind) {
  const json* j = &s.doc;
  std::size_t from = 0;
  while (true) {
    const auto dot = path.find('.', from);
    const std::string key = path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!j->is_object() || !j->contains(key)) throw input_error(s.file + ": not a sweep shard file: field '" + path + "' is missing");
    j = &(*j)[key];
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  if (!((*j).*is)()) throw input_error(s.file + ": not a sweep shard file: field '" + path + "' is not " + kind);
  return *j;
}

shard_doc read_shard(const std::string& file) {
  shard_doc s{file, {}, {}};
  std::ifstream in(file);
  if (!in) throw input_error(file + ": cannot open the shard file");
  try {
    s.doc = json::parse(in);
  } catch (const json::exception& e) {
    throw input_error(file + ": not a sweep shard file: not JSON (" + std::string(e.what()) + ")");
  }
  const json& format = field(s, "armada_sweep_shard", &json::is_number_integer, "an integer");
  if (format.get<int>() != 1)
    throw input_error(file + ": field 'armada_sweep_shard' is " + format.dump() + ": this armada reads shard format 1");
  for (const char* k : {"armada_version", "scenario.path", "scenario.name", "scenario.hash", "grid.links"})
    field(s, k, &json::is_string, "a string");
  for (const char* k : {"grid.delays", "grid.losses", "grid.overrides", "cells"}) field(s, k, &json::is_array, "an array");
  field(s, "grid.duration", &json::is_number, "a number");
  field(s, "grid.dds", &json::is_boolean, "true or false");
  for (const char* k : {"grid.followers", "shard.index", "shard.count"}) field(s, k, &json::is_number_unsigned, "an integer >= 0");
  s.shard = {s.doc["shard"]["index"].get<int>(), s.doc["shard"]["count"].get<int>()};
  if (s.shard.count < 1 || s.shard.index >= s.shard.count)
    throw input_error(file + ": field 'shard' is " + std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count) +
                      ": I/N needs 0 <= I < N");
  for (const char* k : {"delays", "losses"}) {
    if (s.doc["grid"][k].empty()) throw input_error(file + ": field 'grid." + k + "' is empty");
    for (const json& v : s.doc["grid"][k])
      if (!v.is_number()) throw input_error(file + ": field 'grid." + k + "' holds " + v.dump() + ", not a number");
  }
  return s;
}

/// The shard files that `arg` names: the file itself, or a folder's sweep-shard-*.json.
std::vector<std::string> shard_files(const std::string& arg) {
  std::error_code ec;
  if (!fs::is_directory(arg, ec)) {
    if (!fs::exists(arg, ec)) throw input_error(arg + ": no such shard file or folder");
    return {arg};
  }
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(arg, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("sweep-shard-") && name.ends_with(".json")) files.push_back(e.path().string());
  }
  if (ec) throw input_error(arg + ": cannot list the folder: " + ec.message());
  if (files.empty()) throw input_error(arg + ": holds no shard file (sweep-shard-I-of-N.json, written by armada sweep --shard I/N)");
  std::sort(files.begin(), files.end());
  return files;
}

std::string shard_name(const sweep_shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

/// Every shard must agree with the first on what makes it the same sweep.
void check_same_sweep(const std::vector<shard_doc>& shards) {
  const shard_doc& a = shards.front();
  const std::vector<std::pair<const char*, const char*>> fields = {
      {"armada_version", "armada version"}, {"scenario.hash", "scenario (its text after --set)"},
      {"scenario.path", "scenario path"},   {"scenario.name", "scenario name"},
      {"grid.delays", "grid (--delay)"},    {"grid.losses", "grid (--loss)"},
      {"grid.links", "grid (--links)"},     {"grid.duration", "grid (--duration)"},
      {"grid.overrides", "grid (--set)"},   {"grid.dds", "grid (--dds)"},
      {"grid.followers", "followers"},      {"shard.count", "shard count N"}};
  for (const shard_doc& b : shards)
    for (const auto& [path, what] : fields) {
      std::string pointer(1, '/');
      pointer += path;
      std::replace(pointer.begin(), pointer.end(), '.', '/');
      const json::json_pointer p(pointer);
      if (a.doc.at(p) != b.doc.at(p))
        throw input_error("shards of different sweeps: " + std::string(what) + " differs (field '" + path + "'): " + a.file + " has " +
                          a.doc.at(p).dump() + ", " + b.file + " has " + b.doc.at(p).dump());
    }
}

/// Cell `k` of a shard file, each field checked (the file and the field named otherwise).
detail::cell_result cell_of(const shard_doc& s, const json& c, std::size_t k, std::size_t followers) {
  const std::string where = s.file + ": not a sweep shard file: cell " + std::to_string(k) + ": field '";
  auto at = [&](const char* key, bool (json::*is)() const noexcept, const char* kind) -> const json& {
    if (!c.contains(key)) throw input_error(where + key + "' is missing");
    if (!(c[key].*is)()) throw input_error(where + key + "' is not " + kind);
    return c[key];
  };
  detail::cell_result r;
  r.delay = at("delay", &json::is_number, "a number").get<double>();
  r.loss = at("loss", &json::is_number, "a number").get<double>();
  for (const json& v : at("rms_e_last10", &json::is_array, "an array")) {
    if (!v.is_null() && !v.is_number()) throw input_error(where + "rms_e_last10' holds " + v.dump() + ", not a number or null");
    r.rms.push_back(v.is_null() ? std::nullopt : std::optional<double>(v.get<double>()));
  }
  for (const json& v : at("diverged", &json::is_array, "an array")) {
    if (!v.is_boolean()) throw input_error(where + "diverged' holds " + v.dump() + ", not true or false");
    r.diverged.push_back(v.get<bool>());
  }
  const char* count = "an integer >= 0";
  r.sent = at("neighbour_samples_sent", &json::is_number_unsigned, count).get<std::uint64_t>();
  r.dropped = at("neighbour_samples_dropped", &json::is_number_unsigned, count).get<std::uint64_t>();
  r.swept_sent = at("samples_sent", &json::is_number_unsigned, count).get<std::uint64_t>();
  r.swept_dropped = at("samples_dropped", &json::is_number_unsigned, count).get<std::uint64_t>();
  if (r.rms.size() != followers || r.diverged.size() != followers)
    throw input_error(where + "rms_e_last10' and 'diverged' need one value per follower (" + std::to_string(followers) + ")");
  return r;
}

}  // namespace

int sweep_merge_command(const sweep_merge_options& o, std::ostream& out) {
  if (o.shards.empty()) throw input_error("sweep merge: give the shard files or their folders");
  std::vector<shard_doc> shards;
  for (const std::string& arg : o.shards)
    for (const std::string& f : shard_files(arg)) shards.push_back(read_shard(f));
  check_same_sweep(shards);

  const json& grid = shards.front().doc["grid"];
  detail::sweep_table t;
  t.scenario_path = shards.front().doc["scenario"]["path"].get<std::string>();
  t.scenario_name = shards.front().doc["scenario"]["name"].get<std::string>();
  t.delays = grid["delays"].get<std::vector<double>>();
  t.losses = grid["losses"].get<std::vector<double>>();
  t.links = parse_sweep_links(grid["links"].get<std::string>(), shards.front().file + ": field 'grid.links'");
  t.dds = grid["dds"].get<bool>();
  t.followers = grid["followers"].get<std::size_t>();
  const int n = shards.front().shard.count;
  const std::size_t total = t.delays.size() * t.losses.size();

  // Each shard once, and every shard.
  std::map<int, const shard_doc*> by_index;
  for (const shard_doc& s : shards) {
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
    throw input_error("missing shards: " + missing + " of this sweep (given: " + given + ")");
  }

  // Each shard holds exactly its cells (shard_cells), each at its place in the grid.
  std::vector<std::optional<detail::cell_result>> cells(total);
  for (const auto& [i, s] : by_index) {
    const std::vector<std::size_t> mine = shard_cells(total, s->shard);
    const std::set<std::size_t> expected(mine.begin(), mine.end());
    std::set<std::size_t> seen;
    for (const json& c : s->doc["cells"]) {
      if (!c.is_object() || !c.contains("cell") || !c["cell"].is_number_unsigned())
        throw input_error(s->file + ": not a sweep shard file: a cell without field 'cell' (its index)");
      const auto k = c["cell"].get<std::size_t>();
      const std::string name = "cell " + std::to_string(k);
      if (k >= total) throw input_error(s->file + ": " + name + " is outside the grid of " + std::to_string(total) + " cells");
      if (!expected.contains(k))
        throw input_error("overlapping shards: " + s->file + " (shard " + shard_name(s->shard) + ") holds " + name + ", a cell of shard " +
                          shard_name({static_cast<int>(k % static_cast<std::size_t>(n)), n}));
      if (!seen.insert(k).second) throw input_error("overlapping cells: " + s->file + " holds " + name + " twice");
      detail::cell_result r = cell_of(*s, c, k, t.followers);
      if (r.delay != t.delays[k / t.losses.size()] || r.loss != t.losses[k % t.losses.size()])
        throw input_error(s->file + ": " + name + " has delay " + json(r.delay).dump() + " and loss " + json(r.loss).dump() +
                          ", not its place in the grid (" + json(t.delays[k / t.losses.size()]).dump() + ", " +
                          json(t.losses[k % t.losses.size()]).dump() + ")");
      cells[k] = std::move(r);
    }
    std::string absent;
    for (std::size_t k : mine)
      if (!seen.contains(k)) absent += (absent.empty() ? "" : ", ") + std::to_string(k);
    if (!absent.empty())
      throw input_error("missing cells: " + s->file + " (shard " + shard_name(s->shard) + ") lacks cell(s) " + absent +
                        " (a shard that did not finish?)");
  }
  for (auto& c : cells) t.cells.push_back(std::move(*c));

  prepare_out_dir(o.out_dir, o.force, [](const std::string& name) { return name == "sweep.csv" || name == "sweep.html"; });
  const fs::path dir(o.out_dir);
  detail::write_sweep_outputs(dir, t);
  out << "merged " << n << " shard" << (n == 1 ? "" : "s") << " (" << total << " cells) into " << (dir / "sweep.csv").string() << " and "
      << (dir / "sweep.html").string() << "\n";
  return 0;
}

}  // namespace armada
