#pragma once
/// `armada run`: every service of a run as its own process on this host.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "armada/scenario.hpp"

namespace armada::svc {

struct run_command_options {
  std::string scenario_path;
  std::string out_dir;
  std::optional<time_mode> mode;
  std::optional<double> rtf;
  std::optional<double> duration;
  std::optional<std::uint64_t> seed;
  std::string bin_dir;        ///< where the armada-* executables are (default: next to this one)
  bool progress = true;       ///< print progress on stderr
  double lease = 2.0;         ///< participant lease [s]
  bool record = true;         ///< the logger writes run.mcap
};

/// Starts topology, logger, plants, followers and leader in an isolated DDS domain and
/// partition, shows progress, stops every child on SIGINT/SIGTERM (none outlives it:
/// each child also gets SIGTERM if this process dies), and leaves DIR/summary.json,
/// DIR/trajectory.csv and DIR/logs/<service>.log. Returns 0 if every service succeeded.
int run_command(const run_command_options& o, std::ostream& out);

}  // namespace armada::svc
