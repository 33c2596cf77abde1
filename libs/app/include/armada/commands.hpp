#pragma once
/// The `armada` command-line tool's commands, as plain functions (main only parses).
#include <iosfwd>
#include <string>

namespace armada {

/// `armada validate SCENARIO`: prints the graph, H, the eigenvalues of P H + H^T P and
/// the spanning-tree check. Returns the process exit code.
int validate_command(const std::string& scenario_path, std::ostream& out);

struct simulate_options {
  std::string scenario_path;
  std::string out_dir;
  double duration = 0.0;  ///< > 0 overrides time.duration [s]
};

/// `armada simulate SCENARIO --out DIR`: runs in-process and writes DIR/summary.json and
/// DIR/trajectory.csv. Returns the process exit code.
int simulate_command(const simulate_options& o, std::ostream& out);

}  // namespace armada
