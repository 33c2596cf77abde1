#pragma once
/// The logger service's parts: per robot its streams, the run's end-of-run reports, and
/// the outputs (run.mcap, trajectory.csv, summary.json) with what a restart keeps.
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "logger/analysis.hpp"
#include "recording.hpp"
#include "runtime/step_input.hpp"
#include "services.hpp"

namespace armada::svc {

/// Robot i's streams as the logger records them: joint state, end effector and torque per
/// step (waited for in lockstep), diagnostics and leader estimates (recorded only).
struct logged_robot {
  logged_robot(run_context& ctx, input_set& inputs, int id);
  std::uint32_t id;
  int dof;
  inbox<armada_JointState> joint;
  inbox<armada_EndEffectorState> ee;
  inbox<armada_TorqueCommand> torque;
  inbox<armada_ControllerDiagnostics> diag;
  std::optional<inbox<armada_LeaderState>> estimate;  // with the leader observer
  step_input<joint_payload> jq;
  step_input<ee_payload> eq;
  step_input<torque_payload> tq;
  std::optional<joint_payload> last_joint;
  std::optional<ee_payload> last_ee;
  std::optional<torque_payload> last_torque;
  std::optional<sim_time> diverged;
  law_parameters params;          // its law's, from the newest diagnostics (summary.json)
  std::int64_t params_step = -1;  // that sample's step
  planar_arm model;  // sigma_min(J) of the recorded joint states, with the controller's functions
  arm_workspace ws;
  Eigen::MatrixXd J;
  void drain();
  /// Calls f(inbox) for each of its streams.
  template <class F>
  void for_each_stream(F&& f) {
    f(joint);
    f(ee);
    f(torque);
    f(diag);
    if (estimate) f(*estimate);
  }
};

/// What every service reports at its end, collected for summary.json.
struct end_reports {
  explicit end_reports(run_context& ctx);
  inbox<armada_ServiceEvent> events;
  inbox<armada_ServiceReport> reports;
  inbox<armada_NeighbourList> lists;
  std::optional<inbox<armada_LoopTiming>> timings;     // realtime
  std::optional<inbox<armada_LinkStats>> links;        // with faults
  std::optional<inbox<armada_LinkFaultLog>> fault_logs;
  /// Calls f(inbox) for each of its streams.
  template <class F>
  void for_each_stream(F&& f) {
    f(lists);  // (the order of run.mcap's channels)
    f(events);
    if (timings) f(*timings);
    if (links) f(*links);
    if (fault_logs) f(*fault_logs);
    f(reports);
  }
  /// The events the crash analysis reads (crash_relevant), in arrival order, at most
  /// protocol::max_kept_events (a long run's flood of deadline misses never grows it);
  /// every event is counted into `incidents` as it comes.
  std::vector<logged_event> log;
  std::vector<link_incidents> incidents;
  std::uint64_t events_not_kept = 0;
  std::map<std::string, loop_timing> timing;          // by service
  std::map<std::string, link_stats> link_by_name;
  std::set<std::string> link_reporters;               // services whose link stats came
  std::map<std::string, service_account> accounts;    // by service
  /// Takes what arrived; `on_event` sees every event (the live view forwards them).
  void drain(spdlog::logger& log_to, const std::function<void(const logged_event&)>& on_event = {});
};

/// What the logger knows at the end, for summary.json's run section.
struct run_facts {
  run_context& ctx;
  const end_reports& reports;
  std::optional<recording_info> recording;
  std::int64_t first_step, next_step;  ///< recorded steps first_step .. next_step - 1
  std::uint64_t steps_held;
  double wall_seconds;
  std::uint64_t inputs_lost, inputs_resumed;  ///< the logger's own
};
/// summary.json's run section from the facts: timing, links, incidents, crashes, every
/// service's account and, in lockstep, whether the run is exact.
run_info assemble_run_info(const run_facts& f);

/// Moves the outputs of the logger's earlier incarnation aside (run.mcap ->
/// run.before-restart-1.mcap, ...; a killed logger's files stay readable); returns their
/// new names.
std::vector<std::string> move_outputs_aside(const std::filesystem::path& dir);

}  // namespace armada::svc
