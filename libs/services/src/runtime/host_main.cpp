#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <sstream>

#include "armada/services/host.hpp"
#include "armada/services/service_main.hpp"

namespace armada::svc {

int host_main(int argc, char** argv, std::optional<service_kind> kind) {
  const bool many = !kind;  // armada-host
  CLI::App app{many ? "armada-host: a set of a run's services in one process" : "armada service: " + std::string(row(*kind).name)};
  app.footer(exit_status_help);
  service_options o;
  host_options h;
  std::string list;
  if (many) {
    add_service_options(app, o, needs::nothing);
    app.add_option("--services", list, "Comma-separated services (" + service_forms_text() + "), or 'all'")->required();
    app.add_option("--out", o.out_dir, "Output folder (needed with the logger)");
    app.add_flag("!--no-mcap", o.record, "Do not record run.mcap (for benchmarks)");
    app.add_option("--log-dir", h.log_dir, "Write each service's log to DIR/<service>.log (default: stderr)");
  } else {
    add_service_options(app, o, row(*kind).indexed ? needs::id : row(*kind).ends_run ? needs::out : needs::nothing);
  }
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  if (many) {
    std::stringstream ss(list);
    for (std::string item; std::getline(ss, item, ',');)
      if (!item.empty()) h.services.push_back(item);
  } else {
    h.services.push_back(service_name(*kind, row(*kind).indexed ? o.id : 0));
  }
  spdlog::set_pattern("[%H:%M:%S.%e] [" + (many ? std::string("host") : h.services.front()) + "] [%l] %v");
  h.exit_on_crash = h.services.size() == 1;  // a process of one service dies with it
  try {
    component_host host(o, h);
    return host.run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return exit_status_of(e);
  }
}

}  // namespace armada::svc
