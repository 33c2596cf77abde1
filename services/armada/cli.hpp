// The armada command line: each command adds its subcommand, options and action here, so
// that main() only parses and dispatches (services/armada/main.cpp).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <vector>

namespace armada::cli {

/// A subcommand and what it does once the command line is parsed (its exit status).
struct command {
  CLI::App* sub;
  std::function<int()> action;
};

command add_validate(CLI::App& app);
command add_simulate(CLI::App& app);
command add_compare(CLI::App& app);
command add_run(CLI::App& app);
command add_launch(CLI::App& app);
command add_sweep(CLI::App& app);
command add_mjcf(CLI::App& app);
command add_export(CLI::App& app);
command add_catalog(CLI::App& app);
command add_report(CLI::App& app);

}  // namespace armada::cli
