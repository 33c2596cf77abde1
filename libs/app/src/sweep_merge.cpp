// `armada sweep merge`: the shard files of one sweep back into its sweep.csv and sweep.html,
// refusing shards that are not exactly the shards of one sweep (shards.hpp).
#include <filesystem>
#include <ostream>

#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/out_dir.hpp"
#include "shards.hpp"
#include "sweep_table.hpp"

namespace armada {

namespace {

using nlohmann::json;
using detail::field;
using detail::shard_doc;

const detail::shard_kind& sweep_kind() {
  static const detail::shard_kind kind{
      "sweep-shard-",
      "armada_sweep_shard",
      "armada sweep --shard I/N",
      "cells",
      "cell",
      {{"scenario.hash", "scenario (its text after --set)"},
       {"scenario.path", "scenario path"},
       {"scenario.name", "scenario name"},
       {"grid.delays", "grid (--delay)"},
       {"grid.losses", "grid (--loss)"},
       {"grid.links", "grid (--links)"},
       {"grid.duration", "grid (--duration)"},
       {"grid.overrides", "grid (--set)"},
       {"grid.dds", "grid (--dds)"},
       {"grid.followers", "followers"}},
      [](const shard_doc& s) {
        for (const char* k : {"scenario.path", "scenario.name", "scenario.hash", "grid.links"}) field(s, k, &json::is_string, "a string");
        for (const char* k : {"grid.delays", "grid.losses", "grid.overrides"}) field(s, k, &json::is_array, "an array");
        field(s, "grid.duration", &json::is_number, "a number");
        field(s, "grid.dds", &json::is_boolean, "true or false");
        field(s, "grid.followers", &json::is_number_unsigned, "an integer >= 0");
        for (const char* k : {"delays", "losses"}) {
          if (s.doc["grid"][k].empty()) throw input_error(s.file + ": field 'grid." + k + "' is empty");
          for (const json& v : s.doc["grid"][k])
            if (!v.is_number()) throw input_error(s.file + ": field 'grid." + k + "' holds " + v.dump() + ", not a number");
        }
        parse_sweep_links(s.doc["grid"]["links"].get<std::string>(), s.file + ": field 'grid.links'");
      },
      [](const json& doc) { return doc["grid"]["delays"].size() * doc["grid"]["losses"].size(); }};
  return kind;
}

/// Cell `k` of a shard file, each field checked (the file and the field named otherwise).
detail::cell_result cell_of(const shard_doc& s, const json& c, std::size_t k, std::size_t followers) {
  const std::string where = s.file + ": not a shard file: cell " + std::to_string(k) + ": field '";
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

namespace detail {

nlohmann::json shard_json(const sweep_table& t, const std::string& scenario_hash, double duration,
                          const std::vector<std::string>& overrides, const sweep_shard& shard, const std::vector<std::size_t>& mine) {
  json j = shard_header(sweep_kind(), shard);
  j["scenario"] = {{"path", t.scenario_path}, {"name", t.scenario_name}, {"hash", scenario_hash}};
  j["grid"] = {{"delays", t.delays},     {"losses", t.losses}, {"links", to_string(t.links)}, {"duration", duration},
               {"overrides", overrides}, {"dds", t.dds},       {"followers", t.followers}};
  j["cells"] = json::array();
  for (std::size_t c : mine) {
    const cell_result& r = t.cells[c];
    json rms = json::array();
    for (const auto& v : r.rms) rms.push_back(v ? json(*v) : json(nullptr));
    j["cells"].push_back({{"cell", c},
                          {"delay", r.delay},
                          {"loss", r.loss},
                          {"rms_e_last10", rms},
                          {"diverged", r.diverged},
                          {"neighbour_samples_sent", r.sent},
                          {"neighbour_samples_dropped", r.dropped},
                          {"samples_sent", r.swept_sent},
                          {"samples_dropped", r.swept_dropped}});
  }
  return j;
}

}  // namespace detail

int sweep_merge_command(const sweep_merge_options& o, std::ostream& out) {
  const detail::merged_shards m = detail::merge_shards(sweep_kind(), o.shards);
  const json& first = m.docs.front().doc;
  detail::sweep_table t;
  t.scenario_path = first["scenario"]["path"].get<std::string>();
  t.scenario_name = first["scenario"]["name"].get<std::string>();
  t.delays = first["grid"]["delays"].get<std::vector<double>>();
  t.losses = first["grid"]["losses"].get<std::vector<double>>();
  t.links = parse_sweep_links(first["grid"]["links"].get<std::string>(), "grid.links");
  t.dds = first["grid"]["dds"].get<bool>();
  t.followers = first["grid"]["followers"].get<std::size_t>();
  for (std::size_t k = 0; k < m.items.size(); ++k) {
    const auto& [s, c] = m.items[k];
    detail::cell_result r = cell_of(*s, *c, k, t.followers);
    const double d = t.delays[k / t.losses.size()], l = t.losses[k % t.losses.size()];
    if (r.delay != d || r.loss != l)
      throw input_error(s->file + ": cell " + std::to_string(k) + " has delay " + json(r.delay).dump() + " and loss " + json(r.loss).dump() +
                        ", not its place in the grid (" + json(d).dump() + ", " + json(l).dump() + ")");
    t.cells.push_back(std::move(r));
  }

  prepare_out_dir(o.out_dir, o.force, [](const std::string& name) { return name == "sweep.csv" || name == "sweep.html"; });
  const std::filesystem::path dir(o.out_dir);
  detail::write_sweep_outputs(dir, t);
  const int n = m.docs.front().shard.count;
  out << "merged " << n << " shard" << (n == 1 ? "" : "s") << " (" << t.cells.size() << " cells) into " << (dir / "sweep.csv").string()
      << " and " << (dir / "sweep.html").string() << "\n";
  return 0;
}

}  // namespace armada
