#pragma once
/// The host's per-service state (a slot) and the drivers that step services: lockstep
/// (step k runs once its inputs for k are in or given up) and realtime (each paced service
/// at its tick; one that runs on its data, the logger, as soon as a step is complete or has
/// waited a few periods). Internal to libs/services.
///
/// The drivers reach the outside world only through seams: time through a driver_clock,
/// the service's DDS side through its component's service_io, where the run is through a
/// progress_feed and a start_feed, the run's settings through a driver_config; so that
/// tests/services/test_drivers.cpp runs them on fakes, without DDS or processes.
#include <boost/asio/steady_timer.hpp>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "armada/histogram.hpp"
#include "runtime/clock.hpp"
#include "runtime/component.hpp"
#include "runtime/progress.hpp"

namespace armada::svc {

/// One service in a host.
struct slot {
  enum class state { preparing, joining, running, finishing, done, dead, failed };
  std::string name;
  service_id id;  // what it is (name is its to_string)
  bool restart = false;
  int restarts = 0;
  std::shared_ptr<spdlog::logger> log;
  std::unique_ptr<run_context> ctx;
  std::unique_ptr<component> c;
  std::unique_ptr<progress_feed> progress;  // lockstep pacing and restart joins
  std::unique_ptr<start_feed> start_events;  // realtime: the leader's announced start
  std::mutex m;                            // held while the service runs (steps, takes, timers)
  std::atomic<bool> queued{false};         // a poll is posted to the executor
  std::atomic<bool> again{false};          // data came during its own poll: poll once more
  std::atomic<int> waiters{0};             // threads blocked on m (the executor: it must not starve)
  std::atomic<state> st{state::preparing};
  std::atomic<bool> crashed{false};        // died by its crash schedule (until restarted)
  std::atomic<double> crashed_wall{0.0};   // ... at this time [s since the Unix epoch]
  std::int64_t next = 0;                   // the next step to run
  std::int64_t joined_at = 0;              // the step it started at (0, or where it rejoined)
  std::optional<outage> crash;             // its scheduled crash (faults.crashes), if any
  std::vector<std::int64_t> rejoins;       // steps at which other services rejoin (sorted)
  std::int64_t matched_at = 0;             // the last step at which its writers were checked (rejoins)
  std::int64_t steps_run = 0;
  steady_clock::time_point since{};        // when the current state began
  steady_clock::time_point progressed{};   // when the last step ran (or the state began)
  steady_clock::time_point stall_reported{};
  std::string stall_text;                  // what the last stall report said it waits for (cleared by a step)
  steady_clock::time_point paced_at{};     // lockstep without the logger: the last paced step
  // Realtime: the tick timer and its wake-up lateness [us]; ticks without the inputs.
  std::unique_ptr<driver_clock::timer> timer;
  std::unique_ptr<boost::asio::steady_timer> batch_timer;  // batched polls (see host.cpp)
  bool batched = false;
  bool own_thread = false;                 // batched beside paced services: on a thread of its own
  duration_histogram lateness;             // [ns], fixed memory whatever the run's length
  duration_histogram window_lateness;      // ... of the current timing window (protocol::timing_window)
  std::uint64_t window_late_base = 0, window_missed_base = 0;
  std::uint64_t missed = 0;
  int exit_code = 0;
};

/// The run's settings a driver goes by (run_env's, filled by the host).
struct driver_config {
  double lockstep_timeout = 10.0;       // [s] time.lockstep_timeout
  sim_duration step;                    // the simulation step
  double realtime_factor = 1.0;
  std::chrono::nanoseconds deadline{};  // run_env::deadline(): stall reports
  std::optional<double> start_epoch;    // --start-epoch (a realtime restart)
  std::optional<outage> logger_outage;  // the logger's scheduled crash, if any
};

/// What a driver needs of its host.
struct host_view {
  driver_clock& clock;  // now, and the timers (on the host's executor)
  driver_config cfg;
  /// Realtime: the run's start [s since the Unix epoch] once known.
  std::optional<double>& start_epoch;
  /// Runs `fn` on service `s` under its mutex, unless it is dead; an exception marks the
  /// service failed (named in the log) and stops the host.
  std::function<void(slot&, const std::function<void()>&)> guarded;
  /// Service `s` dies by its crash schedule, now (called under its mutex): its process
  /// exits, or, beside others in one process, its participant is deleted.
  std::function<void(slot&)> crash;
};

class driver {
public:
  explicit driver(host_view h) : h_(h) {}
  virtual ~driver() = default;
  /// Data arrived or a timer fired: take what is there, move the service on (under s.m).
  virtual void poll(slot& s) = 0;
  /// Every protocol::idle_period (under s.m): stalled steps, inputs to give up.
  virtual void idle(slot& s) = 0;

  /// How the inputs of a service are given up under this driver.
  virtual input_set::policy policy() const = 0;

protected:
  /// prepare -> join -> running; true while steps may run. `where` says where the run is
  /// (a join_point with step -1: not known yet, ask again).
  bool lifecycle(slot& s, const std::function<join_point()>& where);
  /// Runs every step that may run now; at the end begins finishing.
  void run_steps(slot& s);
  /// Whether step k may run now, apart from its inputs (lockstep: the progress window).
  virtual bool may_step(slot& s, std::int64_t k) = 0;
  /// The service ran its last step: its streams end, then finish().
  virtual void begin_finish(slot& s);
  /// finish() until the service is done; then its end-of-run report.
  void finish(slot& s);
  /// Polls `s` again at `at` (a timer of its own).
  void poll_at(slot& s, steady_clock::time_point at);
  /// Reports a step that waits longer than the run's deadline, at most once per deadline.
  void report_stall(slot& s, steady_clock::time_point now);
  /// The crash schedule before step k: true if `s` dies here (after its step k - 1).
  bool dies_before(slot& s, std::int64_t k);
  /// Before step k: where a reader service rejoins at k (the crash schedule), every
  /// writer of `s` must be matched with its new incarnation first (prepare() again, at k).
  bool rejoined_readers_matched(slot& s, std::int64_t k);
  /// A scheduled restart's join point at step `k` (none if `s` has no scheduled restart).
  std::optional<join_point> scheduled_join(const slot& s) const;
  host_view h_;
};

std::unique_ptr<driver> make_lockstep_driver(host_view h);
std::unique_ptr<driver> make_realtime_driver(host_view h);

}  // namespace armada::svc
