#pragma once
/// Run outputs shared by `armada simulate` and the distributed run: trajectory.csv
/// (tidy, one row per follower per sample) and summary.json.
#include <array>
#include <optional>
#include <Eigen/Core>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "armada/faults.hpp"
#include "armada/substep_check.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "armada/statistics.hpp"

namespace armada {

/// Shortest decimal text that reads back to the same double (std::to_chars).
void append_number(std::string& out, double v);

/// trajectory.csv: t,follower,x_1,x_2,xd_1,xd_2,e_norm,q_1..q_n,qd_1..qd_n,tau_1..tau_n
/// where xd is the leader's position x_d and qd the joint velocity. With arms of
/// different n, the columns go to the largest n and shorter rows leave cells empty.
class trajectory_csv {
public:
  /// Throws std::runtime_error naming the path if it cannot be opened.
  trajectory_csv(const std::string& path, int max_dof);
  ~trajectory_csv();
  trajectory_csv(const trajectory_csv&) = delete;
  trajectory_csv& operator=(const trajectory_csv&) = delete;

  void row(sim_time t, int follower, const Eigen::Vector2d& x, const Eigen::Vector2d& xd, double e_norm,
           const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
           const Eigen::Ref<const Eigen::VectorXd>& tau);
  /// Writes buffered rows; throws std::runtime_error on a write error.
  void flush();

private:
  std::string path_;
  std::FILE* f_ = nullptr;
  int max_dof_;
  std::string buf_;
};

/// What a run measured, besides the per-follower statistics.
/// One paced service's loop timing (realtime runs).
struct loop_timing {
  std::string service;
  std::uint64_t ticks = 0;
  double lateness_p50_us = 0, lateness_p99_us = 0, lateness_max_us = 0;
  std::uint64_t late_inputs = 0;
  std::uint64_t deadline_missed = 0;
};

/// One recorded stream (a topic's samples from one sender) of a run's MCAP file.
struct recorded_stream {
  std::string topic;
  std::uint32_t sender_id = 0;
  std::uint64_t received = 0;  ///< valid samples the logger took from DDS
  std::uint64_t recorded = 0;  ///< messages written to the file
  std::uint64_t gaps = 0;      ///< steps missing between consecutive samples (per-step streams)
  std::uint64_t first_step = 0, last_step = 0;
};
struct recording_info {
  std::string file;  ///< relative to the output directory
  std::vector<recorded_stream> streams;
};

/// One scheduled service crash of a DDS run (scenario faults.crashes) and who noticed it.
struct crash_report {
  struct detection {
    std::string by;     ///< the service that noticed ("follower-2")
    std::string how;    ///< "liveliness" (a writer's lease ran out) or "input_lost" (an input down by the schedule, or given up)
    double after_s = 0; ///< wall seconds from the kill (0 for one the schedule told before the death was seen)
  };
  std::string service;               ///< "plant-2"
  double at_s = 0;                   ///< simulated time of the kill
  std::int64_t killed_at_step = 0;   ///< it ran its steps up to this one - 1
  std::optional<std::int64_t> rejoined_at_step;  ///< where its restart joined (none: not restarted)
  std::optional<double> down_s;      ///< simulated seconds it was down (none: not restarted)
  std::vector<detection> detections; ///< first per (by, how), in time order
  double limit_s = 0;                ///< twice the configured lease: detection must come before
  std::vector<std::string> notes;    ///< what the others did (resets, rejoins)
};

/// Communication incidents that one service saw on the streams of one peer (DDS
/// deadline misses and liveliness losses, lockstep inputs given up), from the events.
struct link_incidents {
  std::string service;  ///< who saw them ("follower-2")
  std::string peer;     ///< whose streams ("plant-2")
  std::uint64_t deadline_missed = 0, liveliness_lost = 0, inputs_lost = 0, inputs_resumed = 0;
};

/// One service's account of its part of a DDS run (its ServiceReport): summary.json "services".
struct service_account {
  std::string service;
  std::uint64_t steps = 0, received = 0;
  std::array<std::uint64_t, 6> rejected{};  ///< other_run, unknown_sender, wrong_dimension, not_finite, step_backwards, duplicate_step
  std::uint64_t inputs_lost = 0, inputs_resumed = 0, late_steps = 0, missed_steps = 0, deadline_missed = 0;
  bool external = false;  ///< a service armada did not start (docs/protocol.md)
};

/// Whether a lockstep run over DDS is what it claims, exact (summary.json run.exact and
/// run.exactness): every input of every step arrived, every step was recorded from
/// the samples of that step, no stream had a second writer, and the run went to its end.
struct exactness {
  bool exact = true;
  std::vector<std::string> reasons;   ///< why not, one line each (empty when exact)
  std::uint64_t inputs_lost = 0;       ///< lockstep inputs given up, over every service
  std::uint64_t steps_held = 0;        ///< steps the logger recorded with a stream held or missing
  std::uint64_t steps_missing = 0;     ///< steps of the run that were not recorded
  std::uint64_t duplicate_samples = 0; ///< samples refused as a repeated or backwards step (a second writer)
  /// Steps missing between consecutive samples of per-step streams in run.mcap (refused
  /// samples are recorded too, so it is a count for the record, not a reason).
  std::uint64_t recording_gaps = 0;
  std::uint64_t services_unreported = 0;  ///< services whose end-of-run report never came
};

/// A follower's law and its named parameters at the end of the run (summary.json
/// followers[].law and .parameters).
struct law_parameters {
  std::string law;
  std::vector<std::string> names;
  std::vector<double> values;
};

struct run_info {
  std::int64_t steps = 0;
  double wall_seconds = 0.0;
  std::string mode = "in-process";
  /// Realtime over DDS: every paced service's timing, and the deadline misses that every
  /// service (the logger too) was told of. Written as run.timing / run.deadline_missed.
  std::vector<loop_timing> timing;
  std::optional<std::uint64_t> deadline_missed;
  /// Over DDS: what the logger recorded (summary.json "recording").
  std::optional<recording_info> recording;
  /// With faults: per link ("leader->i", "j->i") what the fault model did (summary.json
  /// "faults.links").
  std::vector<std::pair<std::string, link_stats>> links;
  /// Crashes the orchestrator injected (summary.json "crashes").
  std::vector<crash_report> crashes;
  /// Per (service, peer): summary.json "incidents".
  std::vector<link_incidents> incidents;
  /// A restarted logger recorded from this step on; the steps before are in the files it
  /// moved aside (summary.json "recording.resumed_at_step", "recording.previous_files").
  std::optional<std::int64_t> resumed_at_step;
  std::vector<std::string> previous_files;
  /// Over DDS: every service's end-of-run report (summary.json "services").
  std::vector<service_account> services;
  /// Over DDS: the services armada did not start (summary.json run.external).
  std::vector<std::string> external;
  /// Lockstep over DDS: run.exact and run.exactness.
  std::optional<exactness> exact;
  /// With --live: the live server's counters per client (summary.json "live"), as the JSON
  /// object libs/live writes.
  std::optional<std::string> live;
  /// Per follower: its law and final parameters (summary.json followers[].law, .parameters).
  std::vector<law_parameters> laws;
  /// simulate --check-substep: the deviation from the run at a quarter of the sub-step
  /// (summary.json substep_check).
  std::optional<substep_check> integration_check;
  /// In-process: how many threads stepped the followers (summary.json run.threads).
  std::optional<int> threads;
};

/// One follower at one exchange step, as any transport delivers it.
struct step_record {
  int id = 0;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  ///< end-effector position at t_k
  int n = 0;                     ///< joints
  const double* q = nullptr;     ///< n joint positions
  const double* qd = nullptr;    ///< n joint velocities
  const double* tau = nullptr;   ///< n torques applied over [t_k, t_k+1)
  double sigma_min = 0.0;
  bool singular = false;
  std::optional<sim_time> diverged;
};

/// Feeds statistics every step and writes trajectory rows every sample period. The
/// in-process simulator and the DDS logger both go through add(), so their outputs agree.
class run_recorder final : public step_observer {
public:
  /// `csv_path` empty: no trajectory file.
  run_recorder(const scenario& sc, const std::string& csv_path);
  void on_step(std::int64_t k, sim_time t, const leader_sample& leader, std::span<const follower_view> followers) override;
  /// Step k at time t with the leader at x_d.
  void add(std::int64_t k, sim_time t, const Eigen::Vector2d& x_d, std::span<const step_record> followers);
  void finish();
  /// Writes the buffered trajectory rows to the OS (a killed process loses none of them).
  void flush() {
    if (csv_) csv_->flush();
  }
  const std::vector<tracking_statistics>& statistics() const { return stats_; }
  /// Follower i's law and its parameters now (on_step sets them from the views at the last
  /// step; the logger from the diagnostics it receives). The names are taken once.
  void set_parameters(std::size_t i, std::string_view law, const std::vector<std::string>& names, std::span<const double> values);
  /// Per follower (empty entries: none was set).
  const std::vector<law_parameters>& laws() const { return laws_; }
  /// Whether any follower diverged (summary.json run.diverged is not empty).
  bool any_diverged() const {
    for (const tracking_statistics& s : stats_)
      if (s.diverged()) return true;
    return false;
  }

private:
  std::int64_t sample_every_;
  std::int64_t last_step_;  // K: the run's last step (on_step's k = 0..K)
  std::vector<tracking_statistics> stats_;
  std::unique_ptr<trajectory_csv> csv_;
  std::vector<step_record> scratch_;
  std::vector<law_parameters> laws_;
};

/// Writes summary.json: followers (id, t_below, rms_e_last10, max_abs_tau, min_sigma_J,
/// diverged, ...), initial (q, qd, theta_hat per follower), scenario, run.
void write_summary(const std::string& path, const scenario& sc, const std::vector<tracking_statistics>& stats,
                   const run_info& run);

}  // namespace armada
