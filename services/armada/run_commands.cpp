// armada run and armada launch: the services of a run over DDS, on this host or on one host of
// a run across machines. Both share one block of run options.
#include <filesystem>
#include <iostream>
#include <memory>

#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/replay.hpp"
#include "armada/out_dir.hpp"
#include "armada/services/orchestrator.hpp"
#include "armada/services/service_main.hpp"
#include "cli.hpp"

namespace armada::cli {

namespace {

/// The options run and launch share. `across`: launch (one host of a hosts section), whose
/// texts say what differs there.
void add_run_options(CLI::App& c, svc::run_command_options& r, bool across) {
  c.add_option_function<std::string>(
       "--mode", [&r](const std::string& m) { r.mode = m == "lockstep" ? time_mode::lockstep : time_mode::realtime; },
       across ? "lockstep | realtime (overrides time.mode; the same on every host)" : "lockstep | realtime (overrides time.mode)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  c.add_option("--rtf", r.rtf, "Real-time factor for realtime mode")
      ->check(svc::finite_in(limits::min_realtime_factor, limits::max_realtime_factor));
  c.add_option("--duration", r.duration, "Override time.duration [s]")->check(svc::finite_positive(" [s]"));
  c.add_option("--seed", r.seed, "Override the scenario's seed")->check(svc::uint64_digits());
  c.add_option("--set", r.overrides, "Override a scenario key: PATH=VALUE, e.g. follower_defaults.controller.law=pd (repeatable)");
  c.add_option("--lease", r.lease, "DDS participant lease [s]")->check(CLI::PositiveNumber);
  c.add_option("--dds-config", r.dds_config,
               across ? "Your own Cyclone DDS XML or file (replaces the generated one)"
                      : "Cyclone DDS XML or file for every service (default: isolated loopback)");
  c.add_option("--secure", r.secure_dir,
               across ? "DDS Security files (deploy/security/make-certs.sh; overrides security.dir)"
                      : "Run with DDS Security, files from deploy/security/make-certs.sh (overrides security.dir)")
      ->check(CLI::ExistingDirectory);
  c.add_flag("!--no-progress", r.progress, "Do not print progress");
  c.add_option_function<std::string>(
       "--processes", [&r](const std::string& v) { r.processes = svc::parse_process_layout(v, "--processes"); },
       across ? "single | per-service (default: the host's processes in the manifest, else single)"
              : "single (default: every service in this process, fastest) | per-service (each its own process)")
      ->check(CLI::IsMember({"single", "per-service"}));
  c.add_flag("--force", r.force, force_help);
  c.add_flag("!--no-mcap", r.record, across ? "Do not record run.mcap" : "Do not record run.mcap (and so no report.html)");
  // --live and friends (docs/live.md).
  svc::add_live_options(c, r);
  c.add_flag("--live-unauthenticated", r.live_unauthenticated,
             "With DDS Security: allow --live on an address other than loopback (anyone who reaches it can watch)");
  c.add_option("--external-timeout", r.external_timeout,
               "How long an external service may take to announce itself before the run fails naming it [s]")
      ->check(svc::finite_positive(" [s]"))
      ->capture_default_str();
}

/// report.html from the run's run.mcap, also after a failed run (the report shows what was
/// recorded up to the failure); a report that cannot be written fails a run that did not.
int with_report(const svc::run_command_options& run, int rc) {
  const auto mcap = std::filesystem::path(run.out_dir) / "run.mcap";
  if (!std::filesystem::exists(mcap)) return rc;
  const auto html = std::filesystem::path(run.out_dir) / "report.html";
  try {
    const int report_rc = report_command(mcap.string(), html.string(), std::cout);
    if (rc == 0 && report_rc != 0) return report_rc;
  } catch (const std::exception& e) {  // e.g. a full disk: the run's own exit code stays
    std::cerr << "armada: report.html not written: " << e.what() << "\n";
    std::error_code ec;
    std::filesystem::remove(html, ec);
    if (rc == 0) return code(exit_status::failed);
  }
  return rc;
}

}  // namespace

command add_run(CLI::App& app) {
  struct state {
    svc::run_command_options run;
    bool report = true;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("run", "Run a scenario with every service over DDS on this host (one process by default: --processes)");
  c->add_option("scenario", s->run.scenario_path, "Scenario file (YAML)")->required();
  c->add_option("--out", s->run.out_dir, "Output folder (summary.json, trajectory.csv, logs/)")->required();
  add_run_options(*c, s->run, false);
  c->add_option("--external", s->run.external,
                "Services armada does not start: your own programs take their place (NAME[,NAME...], e.g. plant-2,follower-3; "
                "docs/protocol.md)")
      ->delimiter(',');
  c->add_flag("!--no-report", s->report, "Do not write report.html from run.mcap at the end");
  return {c, [s] {
            const int rc = svc::run_command(s->run, std::cout);
            return s->report ? with_report(s->run, rc) : rc;
          }};
}

command add_launch(CLI::App& app) {
  auto s = std::make_shared<svc::launch_command_options>();
  auto* c = app.add_subcommand("launch", "Start the services of one host of the scenario's hosts section (a run across machines)");
  c->add_option("scenario", s->run.scenario_path, "Scenario file (YAML) with a hosts section")->required();
  auto* host = c->add_option("--host", s->host, "This machine's name in hosts (or --host-from-env)");
  c->add_flag("--host-from-env", s->host_from_env,
              "Under srun: Slurm task SLURM_PROCID of SLURM_NTASKS runs the SLURM_PROCID-th host armada starts, in the hosts "
              "section's order (docs/cluster.md); a host without the logger writes into OUT/hosts/NAME")
      ->excludes(host);
  c->add_option("--out", s->run.out_dir, "Output folder (logs/, cyclonedds.xml; the logger's host: summary.json, trajectory.csv, run.mcap)")
      ->required();
  c->add_option("--run-id", s->run_id, "Run id, the same on every host (default: derived from the scenario text and the overrides)")
      ->check(svc::uint64_digits() & CLI::PositiveNumber);
  c->add_option("--domain", s->domain, "DDS domain id (default: dds.domain, else 1 + run id % 99)")->check(CLI::Range(0, 232));
  add_run_options(*c, s->run, true);
  return {c, [s] {
            if (s->host.empty() && !s->host_from_env) throw input_error("launch: give --host NAME or --host-from-env");
            return svc::launch_command(*s, std::cout);
          }};
}

}  // namespace armada::cli
