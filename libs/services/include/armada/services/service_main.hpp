#pragma once
/// The command-line options every service executable shares (see host_main in host.hpp).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "armada/error.hpp"
#include "armada/exit_status.hpp"
#include "armada/limits.hpp"
#include "armada/scenario.hpp"
#include "armada/services/context.hpp"

namespace armada::svc {

/// Numeric option checks shared by every executable. CLI11 2.1 alone lets `nan` through
/// PositiveNumber (every comparison with NaN is false) and reads an unsigned integer with
/// strtoull, which turns `-1` into 2^64 - 1 and saturates 2^64 to it.
///
/// A finite number > 0 (`what` names the unit in the error).
inline CLI::Validator finite_positive(const std::string& what = "") {
  return CLI::Validator(
      [what](std::string& text) -> std::string {
        double v = 0;
        const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v) || !(v > 0))
          return "must be a finite number > 0" + what + " (got '" + text + "')";
        return {};
      },
      "POSITIVE");
}
/// A finite number in [lo, hi].
inline CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || p != text.data() + text.size() || !(v >= lo && v <= hi))
          return "must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got '" + text + "')";
        return {};
      },
      "NUMBER");
}
/// An unsigned 64-bit integer in decimal digits: 0 .. 2^64 - 1 (seeds, run ids).
inline CLI::Validator uint64_digits() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (text.empty() || text[0] < '0' || text[0] > '9' || ec != std::errc() || p != text.data() + text.size())
          return "must be an integer 0.." + std::to_string(UINT64_MAX) + " in decimal digits (got '" + text + "')";
        return {};
      },
      "UINT64");
}

/// --live [ADDR:]PORT and --live-rate HZ (the logger's live view; docs/live.md).
/// `Options` has `live` and `live_rate` (service_options, run_command_options).
template <class Options>
void add_live_options(CLI::App& app, Options& o) {
  app.add_option("--live", o.live,
                 "Serve the live view (Foxglove WebSocket and a page at /) on [ADDR:]PORT; ADDR defaults to 127.0.0.1. "
                 "Unauthenticated: another address only on a trusted network");
  app.add_option("--live-rate", o.live_rate, "Live messages per client and topic [Hz of simulated time]; 0: every one")
      ->check(finite_in(0.0, 1e6))
      ->capture_default_str();
}
enum class needs { id, out, nothing };

inline void add_service_options(CLI::App& app, service_options& o, needs what) {
  app.add_option("--scenario", o.scenario_path, "Scenario file (YAML)")->required();
  app.add_option("--run-id", o.run_id, "Run id carried by every sample")->check(uint64_digits())->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id (0..232)")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--partition", o.partition, "DDS partition (default armada-RUNID)");
  app.add_option("--seed", o.seed, "Override the scenario's seed")->check(uint64_digits());
  app.add_option("--duration", o.duration, "Override time.duration [s]")->check(finite_positive(" [s]"));
  app.add_option("--set", o.overrides, "Override a scenario key: PATH=VALUE (repeatable; docs/scenario-format.md)");
  app.add_option("--rtf", o.rtf, "Real-time factor (realtime mode)")
      ->check(finite_in(limits::min_realtime_factor, limits::max_realtime_factor));
  app.add_option_function<std::string>(
         "--mode", [&o](const std::string& m) { o.mode = m == "lockstep" ? time_mode::lockstep : time_mode::realtime; },
         "lockstep | realtime (overrides time.mode)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS XML or file URI (default: isolated loopback)");
  app.add_option("--lease", o.lease, "Participant lease [s]")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_flag("--restart", o.restart, "This is a restart after a crash: join the run where it is");
  app.add_option("--start-epoch", o.start_epoch, "Realtime restart: the run's start time [s since the Unix epoch]")
      ->check(finite_positive(" [s]"));
  if (what == needs::id) app.add_option("--id", o.id, "Follower/plant id (1..N)")->required();
  if (what == needs::out) {
    app.add_option("--out", o.out_dir, "Output folder")->required();
    app.add_flag("!--no-mcap", o.record, "Do not record run.mcap (for benchmarks)");
    add_live_options(app, o);
    app.add_option("--external", o.external, "Services of this run that armada did not start (summary.json marks them)")
        ->delimiter(',');
  }
}

/// Parses the command line; the exit status to return at once when that ends the program:
/// 0 after --help, 2 (usage) for every CLI11 error (CLI11 prints the message), whatever
/// CLI11's own code for it (109 for an unknown flag).
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? code(exit_status::ok) : code(exit_status::usage);
  }
  return std::nullopt;
}

/// The exit status of an exception that ends an executable: bad input (a refused scenario,
/// a bad value) is usage; anything else (a full disk, an unreadable recording) is failed.
inline int exit_status_of(const std::exception& e) noexcept {
  if (dynamic_cast<const input_error*>(&e) || dynamic_cast<const scenario_error*>(&e) ||
      dynamic_cast<const std::invalid_argument*>(&e))
    return code(exit_status::usage);
  return code(exit_status::failed);
}

}  // namespace armada::svc
