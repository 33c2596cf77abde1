#pragma once
/// The `armada` command-line tool's commands, as plain functions (main only parses).
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <vector>
#include <functional>
#include <string>

namespace armada {

/// `armada validate SCENARIO`: prints the graph, H, the eigenvalues of P H + H^T P and
/// the spanning-tree check, each follower's law. `overrides`: --set PATH=VALUE.
/// Returns the process exit code.
/// `check_horizon` > 0: also the sub-step check (check_substep) over that much simulated time [s].
int validate_command(const std::string& scenario_path, std::ostream& out, const std::vector<std::string>& overrides = {},
                     double check_horizon = 0.0);

struct simulate_options {
  std::string scenario_path;
  std::string out_dir;
  double duration = 0.0;  ///< > 0 overrides time.duration [s]
  std::optional<std::uint64_t> seed;  ///< overrides the scenario's seed (random draws change)
  bool force = false;                 ///< replace summary.json and trajectory.csv of an earlier run in out_dir
  std::vector<std::string> overrides; ///< --set PATH=VALUE (load_scenario)
  bool check_substep = false;         ///< also run at a quarter of the sub-step: the integration error (summary.json substep_check)
  /// Threads that step the followers (the result does not depend on it); 0: the default
  /// for the network's size (default_step_threads: 1 for small ones, else the cores).
  int threads = 0;
};

/// `armada simulate SCENARIO --out DIR`: runs in-process and writes DIR/summary.json and
/// DIR/trajectory.csv. Returns the process exit code.
int simulate_command(const simulate_options& o, std::ostream& out);

/// One share of a study's cells or runs (`--shard I/N`, 0 <= I < N).
struct sweep_shard {
  int index = 0;
  int count = 1;
};

struct compare_options {
  std::vector<std::string> scenario_paths;
  std::uint64_t first_seed = 1;
  std::uint64_t last_seed = 20;
  std::vector<std::string> overrides;  ///< --set PATH=VALUE, for every run
  /// --variant "[LABEL: ]PATH=VALUE[;PATH=VALUE...]": each a column (headed LABEL, else
  /// the text), the scenario with those overrides too (none given: the table as before).
  std::vector<std::string> variants;
  int jobs = 1;  ///< runs in parallel (the table does not depend on it)
  /// --shard I/N: run only the runs r (scenario-major, then variant, then seed) with
  /// r mod N = I and write out_dir/compare-shard-I-of-N.json instead of the table.
  std::optional<sweep_shard> shard;
  std::string out_dir;  ///< with shard: where the shard file goes
  bool force = false;   ///< with shard: replace this shard's file of an earlier run
};

/// `armada compare SCENARIO... --seeds A-B`: runs every scenario in-process once per seed
/// and prints a Markdown table: per follower the median and worst RMS of |e| over the
/// last 10 s among runs that did not diverge, and how many runs diverged. With variants:
/// one row per scenario and follower, one column per variant ("median / worst, d/N diverged").
int compare_command(const compare_options& o, std::ostream& out);

/// `armada compare merge SHARD...`: checks that the shard files (or folders holding
/// compare-shard-*.json) are every shard of one compare (the same version, scenarios and
/// their hashes, seeds, --set, variants) with exactly their runs, and prints the table the
/// unsharded compare prints. Throws input_error naming the files and the field otherwise.
int compare_merge_command(const std::vector<std::string>& shards, std::ostream& out);

/// Which links a sweep's delay x loss grid applies to (`armada sweep --links`).
enum class sweep_links {
  neighbour,  ///< every neighbour link (end-effector states), as a scenario's `links: neighbours`
  plant,      ///< every robot's joint-state and torque links (`links: plant`)
  observer,   ///< every leader-estimate link (`links: estimates`; needs the leader observer)
  all,        ///< every link (`links: all`)
};
/// "neighbour" | "plant" | "observer" | "all"; throws input_error naming `what` otherwise.
sweep_links parse_sweep_links(const std::string& text, const std::string& what);
const char* to_string(sweep_links l);

/// The cells (indices into the grid, delay-major) that shard I of N runs: every c with
/// c mod N = I, so shards differ by at most one cell. Throws input_error unless 0 <= I < N.
std::vector<std::size_t> shard_cells(std::size_t cells, const sweep_shard& shard);
/// The shard file a sharded sweep writes into its folder: sweep-shard-I-of-N.json.
std::string shard_file_name(const sweep_shard& shard);

struct sweep_options {
  std::string scenario_path;
  std::vector<double> delays;  ///< [s], on every link of `links`
  std::vector<double> losses;  ///< Bernoulli loss fractions, on every link of `links`
  sweep_links links = sweep_links::neighbour;
  std::string out_dir;
  int jobs = 1;
  double duration = 0.0;  ///< > 0 overrides time.duration [s]
  std::vector<std::string> overrides;  ///< --set PATH=VALUE (in every cell, over DDS too)
  bool force = false;     ///< replace sweep.csv, sweep.html and cells/ of an earlier sweep in out_dir
  /// Over DDS (`--dds`): runs one cell's scenario file as `armada run` does (lockstep),
  /// writing summary.json into the given folder; returns the exit code. Cells
  /// then run one after another, each in DIR/cells/<cell>/.
  std::function<int(const std::string& scenario_file, const std::string& out_dir)> dds_run;
  /// --shard I/N: run only shard_cells(I/N) and write DIR/shard_file_name (the grid, the
  /// scenario's hash, the version and those cells' results) instead of sweep.csv and sweep.html.
  std::optional<sweep_shard> shard;
};

/// `armada sweep SCENARIO --delay LIST --loss LIST --out DIR [--jobs N] [--links L]`: one
/// in-process run per (delay, loss) cell, the faults on the links `L`; writes DIR/sweep.csv
/// (delay_s, loss, follower, rms_e_last10, diverged, neighbour_samples_sent,
/// neighbour_samples_dropped, links, samples_sent, samples_dropped: the last two over the
/// swept links) and DIR/sweep.html (heatmaps of each follower's tracking RMS and of
/// divergence). Returns the exit code.
int sweep_command(const sweep_options& o, std::ostream& out);

struct sweep_merge_options {
  std::string out_dir;
  std::vector<std::string> shards;  ///< shard files, or folders whose sweep-shard-*.json are read
  bool force = false;               ///< replace sweep.csv and sweep.html of an earlier sweep in out_dir
};

/// `armada sweep merge OUT SHARD_DIR...`: checks that the shards are every shard (0..N-1,
/// each once) of one sweep (the same version, scenario hash and path, grid) holding exactly
/// their cells, then writes OUT/sweep.csv and OUT/sweep.html, the bytes the unsharded sweep
/// writes. Throws input_error naming the files and the field otherwise.
int sweep_merge_command(const sweep_merge_options& o, std::ostream& out);

struct mjcf_command_options {
  std::string scenario_path;
  int follower = 1;  ///< 1-based follower id
  std::string out_file;
};

/// `armada mjcf SCENARIO --follower I --out FILE.xml`: writes the MJCF that a MuJoCo plant
/// without `plant.model` runs for follower I (libs/mujoco's generator, checked by compiling
/// it with MuJoCo), to open in MuJoCo's own tools. Returns the exit code.
int mjcf_command(const mjcf_command_options& o, std::ostream& out);

}  // namespace armada
