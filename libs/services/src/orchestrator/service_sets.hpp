#pragma once
/// The services the orchestrator started, whatever the layout: each its own process
/// (per-service) or all in one component host in this process (single). The orchestrator's
/// loop (progress, crashes, the end of the run) is the same for both.
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armada/services/context.hpp"

namespace armada::svc {

class service_set {
public:
  virtual ~service_set() = default;
  /// The service's exit status once it ended (a code, or 128 + signal); none while it runs.
  virtual std::optional<int> status(const std::string& name) = 0;
  /// When the service's last exit was seen [s since the Unix epoch]; none while it runs.
  virtual std::optional<double> ended_at(const std::string& name) = 0;
  /// Stops the service abruptly, as a crash (SIGKILL, or its participant deleted).
  virtual void kill(const std::string& name) = 0;
  /// Starts a killed service again as a restart (it joins where the run is);
  /// `start_epoch`: realtime, the run's start.
  virtual void restart(const std::string& name, std::optional<double> start_epoch) = 0;
  /// Asks every service to stop, and kills those still running after `grace`.
  virtual void stop_all(std::chrono::milliseconds grace) = 0;
  /// Where the service's log is.
  virtual std::filesystem::path log_of(const std::string& name) const = 0;
};

struct set_options {
  std::vector<std::string> services;
  service_options so;      ///< the run's identity and overrides (as on every service's command line)
  std::string scenario_mode;
  std::filesystem::path out_dir;
  std::string bin_dir;     ///< where the armada-* executables are
};

/// The command-line arguments every service of the run gets (scenario, run id, domain,
/// partition, mode, lease, DDS configuration, rtf, duration, seed, --set): what an armada-*
/// executable is started with, and what `--external` prints for the user's own services.
std::vector<std::string> service_arguments(const service_options& so, const std::string& mode);

/// The folder of this executable (where the armada-* executables are).
std::string self_dir();

/// Every service its own process (fork + exec of armada-SERVICE), output in logs/.
std::unique_ptr<service_set> start_processes(const set_options& o);
/// Every service in one component host on a thread of this process, sharing `env`.
std::unique_ptr<service_set> start_in_process(const set_options& o, run_env& env);

}  // namespace armada::svc
