#pragma once
// What `armada sweep` writes, from the cells' results alone: the unsharded sweep and
// `armada sweep merge` both write sweep.csv and sweep.html through write_sweep_outputs, so
// merged shards give the unsharded bytes. A shard file carries the same results as JSON.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armada/commands.hpp"

#include <nlohmann/json.hpp>

namespace armada::detail {

/// One cell of the grid: its delay and loss and what its run reported.
struct cell_result {
  double delay = 0, loss = 0;
  std::vector<std::optional<double>> rms;  // per follower; null if diverged
  std::vector<bool> diverged;
  std::uint64_t dropped = 0, sent = 0;              // on the neighbour links
  std::uint64_t swept_dropped = 0, swept_sent = 0;  // on the swept links
};

/// Everything sweep.csv and sweep.html show: the grid, how it ran and every cell (delay-major).
struct sweep_table {
  std::string scenario_path;  ///< as given on the command line (sweep.html names it)
  std::string scenario_name;
  std::vector<double> delays, losses;
  sweep_links links = sweep_links::neighbour;
  bool dds = false;
  std::size_t followers = 0;
  std::vector<cell_result> cells;
};

/// Writes dir/sweep.csv and dir/sweep.html.
void write_sweep_outputs(const std::filesystem::path& dir, const sweep_table& t);

/// The shard file's JSON: the table's grid, the scenario's identity (`scenario_hash`, the
/// text after --set), `duration` and `overrides`, shard index/count and the cells `mine`.
nlohmann::json shard_json(const sweep_table& t, const std::string& scenario_hash, double duration,
                          const std::vector<std::string>& overrides, const sweep_shard& shard, const std::vector<std::size_t>& mine);

/// FNV-1a (64 bit) of a text, as 16 hex digits.
std::string text_hash(const std::string& text);

/// The version a shard file records (the project's version).
const char* armada_version();

}  // namespace armada::detail
