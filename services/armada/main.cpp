// armada: validate scenarios and run the paper's system in-process.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "armada/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"armada: co-simulation of networked adaptive manipulators"};
  app.require_subcommand(1);

  std::string validate_path;
  auto* validate = app.add_subcommand("validate", "Check a scenario: graph, H, eigenvalues of PH + H^T P, spanning tree");
  validate->add_option("scenario", validate_path, "Scenario file (YAML)")->required();

  armada::simulate_options sim;
  auto* simulate = app.add_subcommand("simulate", "Run a scenario in-process (the reference result)");
  simulate->add_option("scenario", sim.scenario_path, "Scenario file (YAML)")->required();
  simulate->add_option("--out", sim.out_dir, "Output folder for summary.json and trajectory.csv")->required();
  simulate->add_option("--duration", sim.duration, "Override time.duration [s]")->check(CLI::PositiveNumber);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*validate) return armada::validate_command(validate_path, std::cout);
    if (*simulate) return armada::simulate_command(sim, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "armada: error: " << e.what() << "\n";
    return 2;
  }
  return 1;
}
