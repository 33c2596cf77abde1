#pragma once
/// Reading a run's recording (run.mcap) back: tidy CSV per topic, and the HTML report.
#include <iosfwd>
#include <string>

namespace armada {

/// `armada export RUN.mcap --csv DIR`: one CSV per topic (DIR/<topic>.csv), one row per
/// message: log_time_ns, publish_time_ns, the sample header, then every field (vectors
/// as name_1..name_n). Reads files that end early (a killed logger) up to their last
/// complete chunk and says so. Returns the process exit code.
int export_command(const std::string& mcap_path, const std::string& csv_dir, std::ostream& out, bool force = false);

/// `armada report RUN.mcap -o report.html`: one self-contained HTML file with the paper's
/// figures (positions and velocities against the leader's, paths in the plane, error
/// norms on a log scale), Θ̂, torques, σ_min(J) and a timeline of events. Returns the
/// process exit code.
int report_command(const std::string& mcap_path, const std::string& html_path, std::ostream& out);

}  // namespace armada
