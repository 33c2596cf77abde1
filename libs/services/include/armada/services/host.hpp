#pragma once
/// The component host: any set of a run's services in this process, each with its own DDS
/// participant, talking to each other only through DDS topics. One executor thread runs
/// every service's steps and writes; data-available listeners only mark a service
/// runnable (writing from inside a listener deadlocks in one process: local delivery is
/// synchronous inside dds_write, which holds the writer's lock). A host of one service
/// instead runs its steps on Cyclone's delivering thread, one thread hop less (the
/// per-service layout). The run's mode picks the driver (lockstep or realtime); the
/// services never know it, nor whether they run alone.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armada/exit_status.hpp"
#include "armada/services/context.hpp"

namespace armada::svc {

/// The exit status of a service process that died by its crash schedule
/// (faults.crashes): what tells `armada run` that the death was the scenario's, not a
/// real crash (a SIGKILL from outside is 128 + 9, and a failure).
inline constexpr int scheduled_crash_exit = scheduled_crash_status;

struct host_options {
  std::vector<std::string> services;  ///< as in armada::service_names(); each at most once
  /// Empty: every service logs to stderr; else each to LOG_DIR/<service>.log (a restart to
  /// <service>.restart-N.log).
  std::string log_dir;
  /// Handle SIGINT/SIGTERM itself (a process of its own); else the caller calls
  /// request_stop().
  bool handle_signals = true;
  /// A service that dies by its crash schedule ends this process (_exit with
  /// scheduled_crash_exit, as abruptly as a SIGKILL): for a process of one service. Else
  /// (several services in one process) its participant is deleted.
  bool exit_on_crash = false;
};

class component_host {
public:
  /// Parses the scenario once for every service here, creates the domain and the services.
  /// `o.restart`: every service here is a restart after a crash (it joins where the run
  /// is). Throws scenario_error, input_error (an unknown service), armada::dds::error.
  component_host(const service_options& o, host_options h);
  /// The same on an environment the caller owns (and shares: `armada run` in one process).
  component_host(run_env& env, host_options h);
  ~component_host();
  component_host(const component_host&) = delete;
  component_host& operator=(const component_host&) = delete;

  /// Runs the services on the calling thread until the logger, if it runs here, has
  /// written its outputs, or until stopped (request_stop, a signal), or until a service
  /// fails. Returns the exit status (armada/exit_status.hpp): 1 if a service failed (it is
  /// named in the log); 128 + N if signal N stopped it; else the logger's (0 complete and,
  /// in lockstep, exact; 3 not exact; 4 stopped before its end), 0 for a host without it.
  int run();
  /// Thread-safe: stops the run (the logger writes what it has recorded); run() returns.
  void request_stop(int signal = 0);
  /// Thread-safe: the service stops abruptly, as a crash would: its participant is
  /// deleted without the end-of-run protocol (no reports, no stop event).
  void kill(const std::string& service);
  /// Thread-safe: re-creates a killed service as a restart (it joins where the run is).
  void restart(const std::string& service);
  /// Thread-safe: whether the service finished its last step (and its end-of-run reports).
  bool finished(const std::string& service) const;
  /// Whether the service failed (an exception in one of its calls: logged, and sent as an
  /// EVENT_ERROR naming what failed, e.g. the file and the OS error of a full disk).
  bool failed(const std::string& service) const;
  /// Thread-safe: whether the service died by its crash schedule (and was not restarted since).
  bool crashed(const std::string& service) const;
  /// When it died by its crash schedule [s since the Unix epoch], if it did.
  std::optional<double> crashed_at(const std::string& service) const;

  const run_env& env() const;

private:
  struct impl;
  std::unique_ptr<impl> p_;
};

/// The standalone host's `main` (armada-host and every armada-SERVICE executable): parses
/// the shared service options (plus --services for armada-host, which is `kind` empty),
/// sets up logging, runs a component_host, maps exceptions to exit codes
/// (armada/exit_status.hpp).
int host_main(int argc, char** argv, std::optional<service_kind> kind);

}  // namespace armada::svc
