#include "armada/services/orchestrator.hpp"
#include "armada/out_dir.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <boost/asio/io_context.hpp>

#include "armada/live/server.hpp"
#include "armada/services/context.hpp"
#include "armada/services/cyclone_config.hpp"
#include "armada/services/wire.hpp"
#include "service_sets.hpp"
#include <spdlog/fmt/fmt.h>

namespace armada::svc {

namespace {
namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;
}  // namespace

std::string self_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}


std::string local_dds_config(const run_command_options& o, const scenario& sc, const std::string& out_dir) {
  const std::string secure = !o.secure_dir.empty() ? o.secure_dir : sc.deploy.security.dir;
  const std::string user = !o.dds_config.empty() ? o.dds_config : sc.deploy.dds.config;
  if (!user.empty()) return user.find('<') == std::string::npos && !user.starts_with("file:") ? "file://" + user : user;
  if (secure.empty()) return {};  // every service makes the isolated loopback configuration itself
  service_options lo;
  lo.lease = o.lease;
  return write_config(with_security(with_fast_repair(dds_config_of(lo)), fs::absolute(secure).string()), out_dir);
}

std::string write_config(const std::string& xml, const std::string& out_dir) {
  const fs::path file = fs::absolute(fs::path(out_dir) / "cyclonedds.xml");
  fs::create_directories(file.parent_path());
  std::ofstream f(file);
  f << xml << "\n";
  if (!f) throw std::runtime_error("cannot write " + file.string());
  return "file://" + file.string();
}

void prepare_out_dir(const std::string& out_dir, bool force) {
  armada::prepare_out_dir(out_dir, force, [](const std::string& name) {
    return name == "summary.json" || name == "trajectory.csv" || name == "run.mcap" || name == "report.html" || name == "logs" ||
           name == "cyclonedds.xml" || name.find(".before-restart-") != std::string::npos;
  });
}

process_layout layout_for(const run_command_options& o, const scenario& sc, process_layout wanted, std::ostream& out) {
  const bool secured = !o.secure_dir.empty() || !sc.deploy.security.dir.empty();
  if (!secured || wanted == process_layout::per_service) return wanted;
  // DDS Security gives every service its own identity, from the configuration of its
  // process (ARMADA_SERVICE): one process per service.
  if (o.processes) throw input_error("--processes single: a run with DDS Security needs a process per service (--processes per-service)");
  (void)out;  // the run's first line says "(a process each)"
  return process_layout::per_service;
}

service_options service_options_of(const run_command_options& o) {
  service_options so;
  so.scenario_path = o.scenario_path;
  so.mode = o.mode;
  so.rtf = o.rtf;
  so.duration = o.duration;
  so.seed = o.seed;
  so.overrides = o.overrides;
  so.lease = o.lease;
  so.live = o.live;
  so.live_rate = o.live_rate;
  return so;
}

void check_live(const run_command_options& o, const scenario& sc) {
  if (o.live.empty()) return;
  live::endpoint e;
  try {
    e = live::parse_endpoint(o.live);
  } catch (const std::invalid_argument& x) {
    throw input_error(std::string("--live ") + x.what());
  }
  const bool secured = !o.secure_dir.empty() || !sc.deploy.security.dir.empty();
  if (secured && !e.loopback && !o.live_unauthenticated)
    throw input_error("--live " + o.live + ": this run uses DDS Security, but the live view is unauthenticated: anyone who reaches " +
                      e.address + " can watch it. Serve it on 127.0.0.1 (and tunnel), or add --live-unauthenticated");
}

std::vector<std::string> checked_external(const std::vector<std::string>& names, const std::vector<std::string>& services) {
  std::vector<std::string> out;
  for (const std::string& n : names) {
    if (n.empty()) continue;
    if (std::find(services.begin(), services.end(), n) == services.end()) {
      std::string all;
      for (const std::string& s : services) all.append(all.empty() ? "" : ", ").append(s);
      throw input_error("--external " + n + ": not a service of this run (" + all + ")");
    }
    if (std::find(out.begin(), out.end(), n) != out.end()) throw input_error("--external " + n + ": given twice");
    out.push_back(n);
  }
  if (out.size() == services.size()) throw input_error("--external: every service is external; armada would start nothing");
  return out;
}

int run_command(const run_command_options& o, std::ostream& out) {
  service_options so = service_options_of(o);
  const scenario sc = load_for_service(so);  // bad input fails here, before any process starts
  check_live(o, sc);

  std::random_device rd;
  std::uint64_t run_id = 0;
  while (run_id == 0)
    run_id = (std::uint64_t{rd()} << 32 | rd()) ^ static_cast<std::uint64_t>(clock_type::now().time_since_epoch().count());
  so.run_id = run_id >> 1;  // fits an int64 on every command line
  so.domain = static_cast<int>(1 + so.run_id % 99);  // 1..99; the DDS unit tests use 100..199
  so.partition = partition_of(so);
  prepare_out_dir(o.out_dir, o.force);
  so.dds_config = local_dds_config(o, sc, o.out_dir);

  service_plan plan;
  plan.services = service_names(static_cast<int>(sc.sim.followers.size()));
  plan.external = checked_external(o.external, plan.services);
  if (!plan.external.empty()) {
    // The external services need the configuration the run's own use, as a file.
    if (so.dds_config.empty()) so.dds_config = write_config(dds_config_of(so), o.out_dir);
    so.external = plan.external;
    std::erase_if(plan.services, [&](const std::string& s) {
      return std::find(plan.external.begin(), plan.external.end(), s) != plan.external.end();
    });
  }
  plan.so = so;
  if (!plan.external.empty()) write_external_setups(sc, so, plan.external, o.out_dir);
  plan.layout = layout_for(o, sc, o.processes.value_or(process_layout::single), out);
  return run_services(o, sc, plan, out);
}


const char* to_string(process_layout l) { return l == process_layout::single ? "single" : "per-service"; }

process_layout parse_process_layout(const std::string& text, const std::string& what) {
  if (text == "single") return process_layout::single;
  if (text == "per-service") return process_layout::per_service;
  throw input_error(what + ": '" + text + "' is not a layout (single | per-service)");
}

}  // namespace armada::svc
