#pragma once
/// The `armada` command-line tool's commands, as plain functions (main only parses).
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <vector>
#include <functional>
#include <string>

namespace armada {

/// `armada validate SCENARIO`: prints the graph, H, the eigenvalues of P H + H^T P and
/// the spanning-tree check. Returns the process exit code.
int validate_command(const std::string& scenario_path, std::ostream& out);

struct simulate_options {
  std::string scenario_path;
  std::string out_dir;
  double duration = 0.0;  ///< > 0 overrides time.duration [s]
  std::optional<std::uint64_t> seed;  ///< overrides the scenario's seed (random draws change)
};

/// `armada simulate SCENARIO --out DIR`: runs in-process and writes DIR/summary.json and
/// DIR/trajectory.csv. Returns the process exit code.
int simulate_command(const simulate_options& o, std::ostream& out);

struct compare_options {
  std::vector<std::string> scenario_paths;
  std::uint64_t first_seed = 1;
  std::uint64_t last_seed = 20;
};

/// `armada compare SCENARIO... --seeds A-B`: runs every scenario in-process once per seed
/// and prints a Markdown table: per follower the median and worst RMS of |e| over the
/// last 10 s among runs that did not diverge, and how many runs diverged.
int compare_command(const compare_options& o, std::ostream& out);

struct sweep_options {
  std::string scenario_path;
  std::vector<double> delays;  ///< [s], on every neighbour link
  std::vector<double> losses;  ///< Bernoulli loss fractions, on every neighbour link
  std::string out_dir;
  int jobs = 1;
  double duration = 0.0;  ///< > 0 overrides time.duration [s]
  /// Over DDS (`--dds`): runs one cell's scenario file as `armada run` does (lockstep),
  /// writing summary.json into the given folder; returns the exit code. Cells
  /// then run one after another, each in DIR/cells/<cell>/.
  std::function<int(const std::string& scenario_file, const std::string& out_dir)> dds_run;
};

/// `armada sweep SCENARIO --delay LIST --loss LIST --out DIR [--jobs N]`: one in-process
/// run per (delay, loss) cell; writes DIR/sweep.csv (delay_s, loss, follower, rms_e_last10,
/// diverged, neighbour_samples_sent, neighbour_samples_dropped) and DIR/sweep.html
/// (heatmaps of each follower's tracking RMS and of divergence). Returns the exit code.
int sweep_command(const sweep_options& o, std::ostream& out);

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
