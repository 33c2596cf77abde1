#pragma once
/// The command-line options every service executable shares (see host_main in host.hpp).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <exception>
#include <functional>
#include <string>

#include "armada/services/context.hpp"

namespace armada::svc {

enum class needs { id, out, nothing };

inline void add_service_options(CLI::App& app, service_options& o, needs what) {
  app.add_option("--scenario", o.scenario_path, "Scenario file (YAML)")->required();
  app.add_option("--run-id", o.run_id, "Run id carried by every sample")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id (0..232)")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--partition", o.partition, "DDS partition (default armada-RUNID)");
  app.add_option("--seed", o.seed, "Override the scenario's seed");
  app.add_option("--duration", o.duration, "Override time.duration [s]")->check(CLI::PositiveNumber);
  app.add_option("--rtf", o.rtf, "Real-time factor (realtime mode)")->check(CLI::PositiveNumber);
  app.add_option_function<std::string>(
         "--mode", [&o](const std::string& m) { o.mode = m == "lockstep" ? time_mode::lockstep : time_mode::realtime; },
         "lockstep | realtime (overrides time.mode)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS XML or file URI (default: isolated loopback)");
  app.add_option("--lease", o.lease, "Participant lease [s]")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_flag("--restart", o.restart, "This is a restart after a crash: join the run where it is");
  app.add_option("--start-epoch", o.start_epoch, "Realtime restart: the run's start time [s since the Unix epoch]");
  if (what == needs::id) app.add_option("--id", o.id, "Follower/plant id (1..N)")->required();
  if (what == needs::out) {
    app.add_option("--out", o.out_dir, "Output folder")->required();
    app.add_flag("!--no-mcap", o.record, "Do not record run.mcap (for benchmarks)");
  }
}

}  // namespace armada::svc
