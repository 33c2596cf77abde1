#pragma once
/// `armada run` and `armada launch`: start a run's services on this host, in one process
/// (a component host) or each in a process of its own, and watch the run to its end.
#include <cstdint>
#include <iosfwd>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armada/scenario.hpp"
#include "armada/services/context.hpp"

namespace armada::svc {

/// How a host runs its services: all in one process (each still its own DDS participant,
/// delivery in memory, one executor thread) or each in a process of its own (DDS over UDP
/// between them).
enum class process_layout { single, per_service };
const char* to_string(process_layout l);
/// "single" | "per-service"; throws input_error naming `what` otherwise.
process_layout parse_process_layout(const std::string& text, const std::string& what);

struct run_command_options {
  std::string scenario_path;
  std::string out_dir;
  std::optional<time_mode> mode;
  std::optional<double> rtf;
  std::optional<double> duration;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> overrides;  ///< --set PATH=VALUE, given to every service
  std::string bin_dir;        ///< where the armada-* executables are (default: next to this one)
  bool progress = true;       ///< print progress on stderr
  double lease = 2.0;         ///< participant lease [s]
  bool record = true;         ///< the logger writes run.mcap
  std::string dds_config;     ///< a Cyclone XML or file URI for every service (replaces the generated one)
  std::string secure_dir;     ///< DDS Security files (deploy/security/make-certs.sh); overrides scenario security.dir
  bool force = false;         ///< replace the outputs of an earlier run in out_dir (else refuse)
  /// --processes; unset: the manifest host's `processes`, else single.
  std::optional<process_layout> processes;
  std::string live;                   ///< --live [ADDR:]PORT: the logger serves the live view (empty: off)
  double live_rate = 100;             ///< --live-rate HZ
  bool live_unauthenticated = false;  ///< --live-unauthenticated: a secured run may serve it off loopback
  /// --external NAME[,NAME...] (armada run): services armada does not start; they are the
  /// user's own programs (docs/protocol.md), waited for like armada's.
  std::vector<std::string> external;
  /// --external-timeout: how long an external service may take to announce itself
  /// (EVENT_STARTED) before the run fails naming it [s].
  double external_timeout = 60.0;
};

/// Checks --live against the run: a well-formed [ADDR:]PORT, and no address other than
/// loopback for a run with DDS Security unless --live-unauthenticated (the live view has no
/// authentication). Throws input_error naming the flag.
void check_live(const run_command_options& o, const scenario& sc);

/// Makes `out_dir` ready for a run: creates it; if it holds outputs of an earlier run
/// (summary.json, trajectory.csv, run.mcap, report.html, logs/, cyclonedds.xml, the
/// *.before-restart-N.* files), throws input_error naming them unless `force`, in which case
/// they are removed (so one folder never mixes two runs). Other files are left alone.
void prepare_out_dir(const std::string& out_dir, bool force);

/// The layout a run on this host uses: `wanted`, except that DDS Security (an identity per
/// service, from its process's configuration) needs per-service: then throws input_error if
/// single was asked for explicitly (o.processes), else says so on `out`.
process_layout layout_for(const run_command_options& o, const scenario& sc, process_layout wanted, std::ostream& out);

/// The service options that a run's command-line overrides give (scenario, mode, rtf,
/// duration, seed, lease); run id, domain and partition are the caller's.
service_options service_options_of(const run_command_options& o);

/// The DDS configuration of a run on this machine: `o.dds_config`, else the scenario's
/// dds.config (both win over everything else), else, with DDS Security (`o.secure_dir` or
/// security.dir), the loopback configuration plus `fast_repair_xml()` and <Security> written to
/// OUT_DIR/cyclonedds.xml; else empty (each service makes the isolated loopback one).
/// Returns what goes to `--dds-config` (XML or a file URI).
std::string local_dds_config(const run_command_options& o, const scenario& sc, const std::string& out_dir);
/// Writes `xml` to OUT_DIR/cyclonedds.xml; returns its file URI. Throws std::runtime_error.
std::string write_config(const std::string& xml, const std::string& out_dir);

/// What one host of a run starts: the run's identity (run id, domain, partition, DDS
/// configuration in `so`) and the services that run here.
struct service_plan {
  service_options so;                 ///< run id, domain, partition, dds_config, lease, overrides
  std::vector<std::string> services;  ///< names as in armada::service_names()
  std::string host;                   ///< for messages; empty: this machine runs everything
  /// Services nobody of armada starts (run --external, manifest hosts with external: true):
  /// waited for, reported by name if they never come.
  std::vector<std::string> external;
  process_layout layout = process_layout::single;
};

/// Starts `plan.services` in `plan.layout` (all in this process, or each its own process
/// with ARMADA_SERVICE=<name> in its environment) and watches the run until it ends: when the logger exits if it runs
/// here, else when the logger announces its end (STOPPED on the events topic) or every
/// service here has exited. Injected crashes apply to the services started here. Stops
/// every child on SIGINT/SIGTERM. Returns 0 if every service succeeded.
/// Exit codes: 0 the run completed (in lockstep: exactly); 3 it completed, but a lockstep
/// run that is not exact (inputs given up, steps recorded with samples missing, a second
/// writer on a stream: summary.json run.exact false, run.exactness says why); 1 a service
/// failed or the logger stopped early; 128 + signal when interrupted.
int run_services(const run_command_options& o, const scenario& sc, const service_plan& plan, std::ostream& out);

/// `--external` checked against the run's `services`: names of its services, each once, not
/// all of them; empty entries skipped. Throws input_error naming the bad one.
std::vector<std::string> checked_external(const std::vector<std::string>& names, const std::vector<std::string>& services);

/// Writes OUT_DIR/external/NAME.json for each of `names` (docs/protocol.md#the-setup-file):
/// the run's identity, timing and, for plant i / follower i, robot i as resolved (initial
/// values drawn). Returns the files. Throws std::runtime_error if one cannot be written.
std::vector<std::string> write_external_setups(const scenario& sc, const service_options& so, const std::vector<std::string>& names,
                                               const std::string& out_dir);

/// Starts topology, logger, plants, followers and leader in an isolated DDS domain and
/// partition, shows progress, stops every child on SIGINT/SIGTERM (none outlives it:
/// each child also gets SIGTERM if this process dies), and leaves DIR/summary.json,
/// DIR/trajectory.csv and DIR/logs/<service>.log. Returns 0 if every service succeeded.
int run_command(const run_command_options& o, std::ostream& out);

}  // namespace armada::svc

namespace armada::svc {

/// `armada launch SCENARIO --host NAME`: the services of one host of the scenario's
/// `hosts` section, on a DDS configuration generated from the manifest.
struct launch_command_options {
  run_command_options run;              ///< scenario, out dir, overrides, lease, dds_config, secure_dir
  std::string host;                     ///< a name in hosts
  /// --host-from-env: the host is the Slurm task's (host_from_env); a host without the
  /// logger then writes into out_dir/hosts/<name>, so that tasks may share one folder.
  bool host_from_env = false;
  std::optional<std::uint64_t> run_id;  ///< unset: derived from the scenario text and the overrides
  std::optional<int> domain;            ///< unset: dds.domain, else 1 + run_id % 99
};

/// The run id every host derives alike when none is given: a hash (FNV-1a) of the
/// scenario's text and of the overrides that change the run (mode, rtf, duration, seed),
/// in 1..2^62. Equal files and flags on every host give the same id.
std::uint64_t derived_run_id(const std::string& scenario_text, const run_command_options& o);

/// The manifest host of this Slurm task (`srun --ntasks=K armada launch --host-from-env`):
/// the host named SLURMD_NODENAME (hosts named after their nodes, one task per node), else
/// the SLURM_PROCID-th host armada starts (the hosts section's order, external hosts left
/// out); K (SLURM_NTASKS) must be their count. `env` reads a variable (nullopt: unset).
/// Throws input_error naming the variable otherwise.
const host_spec& host_from_env(const deployment& d, const std::string& scenario_path,
                               const std::function<std::optional<std::string>(const char*)>& env);

/// Starts the services of `o.host` (see service_plan) and returns when the run ends:
/// 0 if every one of them succeeded. The logger's host writes summary.json,
/// trajectory.csv and run.mcap to the out dir; every host writes logs/ and, unless a
/// user configuration is given, cyclonedds.xml. Throws input_error / scenario_error.
int launch_command(const launch_command_options& o, std::ostream& out);

}  // namespace armada::svc
