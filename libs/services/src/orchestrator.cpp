#include "armada/services/orchestrator.hpp"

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

#include "armada/services/context.hpp"
#include "armada/services/cyclone_config.hpp"
#include "armada/services/wire.hpp"
#include "service_sets.hpp"
#include <spdlog/fmt/fmt.h>

namespace armada::svc {

namespace {

/// Realtime: the loop timing of the paced services, from the summary the logger wrote.
void print_timing(std::ostream& out, const std::filesystem::path& summary) {
  try {
    std::ifstream in(summary);
    const auto doc = nlohmann::json::parse(in);
    const auto& run = doc.at("run");
    if (!run.contains("timing")) return;
    double p50 = 0, p99 = 0, mx = 0;
    std::size_t n = 0;
    for (const auto& t : run.at("timing")) {
      p50 = std::max(p50, t.at("lateness_p50_us").get<double>());
      p99 = std::max(p99, t.at("lateness_p99_us").get<double>());
      mx = std::max(mx, t.at("lateness_max_us").get<double>());
      ++n;
    }
    out << "loop timing of " << n << " paced services (worst of each): wake-up lateness p50 " << std::fixed
        << std::setprecision(0) << p50 << " us, p99 " << p99 << " us, max " << mx << " us; deadline misses "
        << run.value("deadline_missed", std::uint64_t{0}) << "\n";
  } catch (const std::exception& e) {
    out << "no loop timing in " << summary.string() << ": " << e.what() << "\n";
  }
}


namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

/// A lockstep run that is not exact says so loudly, with summary.json's reasons.
void print_inexact(std::ostream& err, const std::filesystem::path& summary) {
  err << "NOT EXACT: this lockstep run is not what it claims (summary.json run.exact is false):\n";
  try {
    std::ifstream in(summary);
    const auto doc = nlohmann::json::parse(in);
    for (const auto& r : doc.at("run").at("exactness").at("reasons")) err << "  - " << r.get<std::string>() << "\n";
  } catch (const std::exception& e) {
    err << "  (no reasons in " << summary.string() << ": " << e.what() << ")\n";
  }
}

std::string self_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}

}  // namespace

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
  const fs::path dir(out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw input_error("--out " + out_dir + ": cannot create the folder: " + ec.message());
  std::vector<fs::path> earlier;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool ours = name == "summary.json" || name == "trajectory.csv" || name == "run.mcap" || name == "report.html" ||
                      name == "logs" || name == "cyclonedds.xml" || name.find(".before-restart-") != std::string::npos;
    if (ours) earlier.push_back(e.path());
  }
  if (ec) throw input_error("--out " + out_dir + ": cannot list the folder: " + ec.message());
  if (earlier.empty()) return;
  std::sort(earlier.begin(), earlier.end());
  if (!force) {
    std::string names;
    for (const auto& p : earlier) names += (names.empty() ? "" : ", ") + p.filename().string();
    throw input_error("--out " + out_dir + " holds the outputs of an earlier run (" + names +
                      "): choose another folder, or pass --force to replace them");
  }
  for (const auto& p : earlier) {
    fs::remove_all(p, ec);
    if (ec) throw input_error("--force: cannot remove " + p.string() + ": " + ec.message());
  }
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
  so.lease = o.lease;
  return so;
}

int run_command(const run_command_options& o, std::ostream& out) {
  service_options so = service_options_of(o);
  const scenario sc = load_for_service(so);  // bad input fails here, before any process starts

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
  plan.so = so;
  plan.services = service_names(static_cast<int>(sc.sim.followers.size()));
  plan.layout = layout_for(o, sc, o.processes.value_or(process_layout::single), out);
  return run_services(o, sc, plan, out);
}


const char* to_string(process_layout l) { return l == process_layout::single ? "single" : "per-service"; }

process_layout parse_process_layout(const std::string& text, const std::string& what) {
  if (text == "single") return process_layout::single;
  if (text == "per-service") return process_layout::per_service;
  throw input_error(what + ": '" + text + "' is not a layout (single | per-service)");
}

int run_services(const run_command_options& o, const scenario& sc, const service_plan& plan, std::ostream& out) {
  service_options so = plan.so;
  so.out_dir = o.out_dir;  // the logger's, also when it runs in this process
  so.record = o.record;
  const fs::path dir(o.out_dir);
  fs::create_directories(dir / "logs");
  auto here = [&](const std::string& name) {
    return std::find(plan.services.begin(), plan.services.end(), name) != plan.services.end();
  };
  const bool logger_here = here("logger");
  // How long a service may take to stop on SIGTERM before it is killed: its peers notice a
  // dead one within the lease anyway.
  const auto grace = std::chrono::milliseconds(static_cast<std::int64_t>(1000 * std::min(5.0, o.lease + 1.0)));

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // The orchestrator watches the run on the events topic (progress, errors). With DDS
  // Security it is a participant of its own identity ("orchestrator").
  ::setenv("ARMADA_SERVICE", "orchestrator", 1);
  run_env env(so);
  boost::asio::io_context no_status;  // it watches no statuses
  run_context ctx(env, "orchestrator", spdlog::default_logger(), no_status.get_executor(), {});
  inbox<armada_ServiceEvent> events(ctx, ctx.events_topic, env.events_qos(), "events", 64, false);
  inbox<armada_ServiceEvent> progress(ctx, ctx.progress_topic, env.progress_qos(), "progress", 8, false);

  set_options so_set{plan.services, so, to_string(sc.mode), dir, o.bin_dir.empty() ? self_dir() : o.bin_dir};
  std::unique_ptr<service_set> set =
      plan.layout == process_layout::single ? start_in_process(so_set, env) : start_processes(so_set);
  out << "run " << so.run_id << ": " << plan.services.size() << " services" << (plan.host.empty() ? "" : " on host " + plan.host)
      << " (" << (plan.layout == process_layout::single ? "one process" : "a process each") << ") on domain " << so.domain
      << ", partition " << so.partition << ", mode " << to_string(sc.mode) << "; logs in " << (dir / "logs").string() << "\n"
      << std::flush;  // a script reads the run id, domain and partition from this line while the run goes on

  // Injected crashes (scenario faults.crashes): killed when the run reaches `at`, restarted
  // (as a restart) `restart_after` wall seconds later.
  struct pending_crash {
    crash_spec spec;
    bool killed = false, restarted = false;
    clock_type::time_point killed_at{};
  };
  std::vector<pending_crash> crashes;
  for (const crash_spec& c : sc.crashes)
    if (here(c.service)) crashes.push_back({c});
  auto crashed_on_purpose = [&](const std::string& name) {
    return std::any_of(crashes.begin(), crashes.end(),
                       [&](const pending_crash& p) { return p.spec.service == name && p.killed && !p.restarted; });
  };

  const double total = sc.sim.duration.seconds();
  const auto t0 = clock_type::now();
  auto last_print = t0;
  double sim_t = 0;
  int rc = 0;
  const bool tty = isatty(2);
  bool logger_stopped = false;        // the logger (on another host) announced the end of the run
  std::optional<double> start_epoch;  // realtime: the leader's announced start
  std::optional<int> logger_status;
  while (true) {
    progress.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == logger_sender) sim_t = e.value;
      return std::nullopt;
    });
    events.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == leader_sender && e.kind == armada_EVENT_STARTED && e.value > 0 && !start_epoch) start_epoch = e.value;
      if (e.header.sender_id == logger_sender && e.kind == armada_EVENT_STOPPED) logger_stopped = true;
      if (e.kind == armada_EVENT_ERROR) std::cerr << (tty ? "\r" : "") << "service " << e.service << ": " << e.text << "\n";
      return std::nullopt;
    });
    for (pending_crash& p : crashes) {
      const std::string& name = p.spec.service;
      if (!p.killed && sim_t >= p.spec.at.seconds() && !set->status(name)) {
        set->kill(name);
        p.killed = true;
        p.killed_at = clock_type::now();
        ctx.event(armada_EVENT_CRASH_INJECTED, fmt::format("killed {} at t = {:.3f} s", name, sim_t), 0, sim_t, 0, name);
        std::cerr << (tty ? "\r" : "") << "fault: killed " << name << " at t = " << std::fixed << std::setprecision(2) << sim_t
                  << " s" << (p.spec.restart_after ? "" : " (no restart)") << "\n";
      }
      if (p.killed && !p.restarted && p.spec.restart_after &&
          clock_type::now() - p.killed_at >= std::chrono::duration<double>(*p.spec.restart_after)) {
        set->restart(name, start_epoch);
        p.restarted = true;
        const double down = std::chrono::duration<double>(clock_type::now() - p.killed_at).count();
        ctx.event(armada_EVENT_RESTARTED, fmt::format("restarted {} after {:.3f} s", name, down), 0, down, 0, name);
        std::cerr << (tty ? "\r" : "") << "fault: restarted " << name << " after " << std::setprecision(2) << down << " s\n";
      }
    }
    // SIGINT/SIGTERM to this process (nothing else in it handles them).
    if (const int sig = g_signal.load()) {
      std::cerr << (tty ? "\n" : "") << "interrupted (" << strsignal(sig) << "): stopping every service\n";
      set->stop_all(grace);
      rc = 128 + sig;
      break;
    }
    if (logger_here && !crashed_on_purpose("logger")) {
      logger_status = set->status("logger");
      if (logger_status) break;
    }
    if (!logger_here && logger_stopped) {
      out << "the logger announced the end of the run: stopping the services of this host\n";
      break;
    }
    bool all_ended = true, failed = false;
    for (const std::string& name : plan.services) {
      const std::optional<int> st = set->status(name);
      all_ended = all_ended && st.has_value();
      if (st && *st != 0 && !crashed_on_purpose(name)) {
        std::cerr << (tty ? "\n" : "") << "service " << name << " exited with status " << *st << " (see "
                  << set->log_of(name).string() << ")\n";
        failed = true;
      }
    }
    if (!logger_here && all_ended) break;
    if (failed) {
      set->stop_all(grace);
      rc = 1;
      break;
    }
    const auto now = clock_type::now();
    if (o.progress && now - last_print > 500ms) {
      last_print = now;
      const double wall = std::chrono::duration<double>(now - t0).count();
      const double rtf = wall > 0 ? sim_t / wall : 0;
      std::cerr << (tty ? "\r" : "") << "t = " << std::fixed << std::setprecision(2) << sim_t << " / " << total << " s, "
                << std::setprecision(1) << rtf << "x real time, ETA "
                << (rtf > 0 ? std::to_string(static_cast<int>((total - sim_t) / rtf)) + " s" : std::string("?"))
                << (tty ? "   " : "\n") << std::flush;
    }
    std::this_thread::sleep_for(plan.layout == process_layout::single ? 20ms : 100ms);
  }
  bool inexact = false;
  if (rc == 0) {
    set->stop_all(grace);
    for (const std::string& name : plan.services) {
      const int st = set->status(name).value_or(0);
      if (name == "logger" && st == 5) {
        inexact = true;  // complete, but not exact: summary.json says why
      } else if (st != 0 && st != 128 + SIGTERM && !crashed_on_purpose(name)) {
        std::cerr << "service " << name << " exited with status " << st << " (see " << set->log_of(name).string() << ")\n";
        rc = 1;
      }
    }
    if (rc == 0 && inexact) rc = 3;
  }
  set.reset();
  const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
  if (o.progress && tty) std::cerr << "\n";
  if (rc == 0 && sc.mode != time_mode::lockstep && logger_here) print_timing(out, dir / "summary.json");
  if (inexact) print_inexact(std::cerr, dir / "summary.json");
  out << (rc == 0 ? "completed" : rc == 3 ? "completed, NOT EXACT" : "FAILED") << " in " << std::fixed << std::setprecision(2) << wall
      << " s wall; outputs in " << dir.string() << "\n";
  return rc;
}

}  // namespace armada::svc
