// armada: validate scenarios, run the paper's system (in-process or over DDS), read recordings.
// Each command adds itself (cli.hpp); main parses and runs the one given.
#include <exception>
#include <iostream>

#include "armada/services/service_main.hpp"
#include "cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"armada: co-simulation of networked adaptive manipulators"};
  app.require_subcommand(1);
  app.footer(armada::exit_status_help);
  using namespace armada::cli;
  const std::vector<command> commands = {add_validate(app), add_simulate(app), add_compare(app), add_run(app),
                                         add_launch(app),   add_sweep(app),    add_mjcf(app),    add_export(app),
                                         add_catalog(app),  add_report(app)};
  if (const auto rc = armada::svc::parse_command_line(app, argc, argv)) return *rc;
  try {
    for (const command& c : commands)
      if (*c.sub) return c.action();
  } catch (const std::exception& e) {
    std::cerr << "armada: error: " << e.what() << "\n";
    return armada::svc::exit_status_of(e);
  }
  return armada::code(armada::exit_status::failed);
}
