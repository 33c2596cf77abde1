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

#include "armada/services/context.hpp"
#include "armada/services/cyclone_config.hpp"
#include "armada/services/wire.hpp"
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

struct child {
  std::string name;
  pid_t pid = -1;
  std::optional<int> status;  // exit code, or 128 + signal
  std::vector<std::string> args;
  std::string exe;
  int restarts = 0;
};

/// fork + exec with stdout/stderr into `log`; the child dies with its parent. Everything the
/// child needs (argv, envp, the log path, the error text) is built before `fork`: the parent has
/// threads (DDS, Asio), and between fork and exec the child may only make async-signal-safe
/// calls (no malloc, no setenv, no stdio), or it could deadlock on a lock another thread held.
pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& log, const std::string& service) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The environment, with ARMADA_SERVICE=<name> (it picks the DDS Security identity, see
  // cyclone_config.hpp) replacing any inherited value.
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "ARMADA_SERVICE=", 15) != 0) env_strings.emplace_back(*e);
  env_strings.push_back("ARMADA_SERVICE=" + service);
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string log_path = log.string();
  const std::string exec_failed = "exec " + exe + " failed\n";
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the parent died before prctl
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigaction(SIGINT, &dfl, nullptr);
    sigaction(SIGTERM, &dfl, nullptr);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execve(exe.c_str(), argv.data(), envp.data());
    [[maybe_unused]] const ssize_t w = write(2, exec_failed.data(), exec_failed.size());
    _exit(127);
  }
  return pid;
}

void reap(std::vector<child>& kids) {
  for (auto& c : kids) {
    if (c.status || c.pid <= 0) continue;
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) c.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }
}

/// SIGTERM to every running child, then SIGKILL to those still running after `grace`.
void stop_all(std::vector<child>& kids, std::chrono::milliseconds grace) {
  for (auto& c : kids)
    if (!c.status) kill(c.pid, SIGTERM);
  const auto until = clock_type::now() + grace;
  while (clock_type::now() < until) {
    reap(kids);
    bool all = true;
    for (auto& c : kids) all = all && c.status.has_value();
    if (all) return;
    std::this_thread::sleep_for(20ms);
  }
  for (auto& c : kids)
    if (!c.status) {
      kill(c.pid, SIGKILL);
      int st = 0;
      waitpid(c.pid, &st, 0);
      c.status = 128 + SIGKILL;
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
  return run_services(o, sc, plan, out);
}

int run_services(const run_command_options& o, const scenario& sc, const service_plan& plan, std::ostream& out) {
  const service_options& so = plan.so;
  const fs::path dir(o.out_dir);
  fs::create_directories(dir / "logs");
  const std::string bin = o.bin_dir.empty() ? self_dir() : o.bin_dir;
  std::vector<std::string> common = {"--scenario", o.scenario_path, "--run-id", std::to_string(so.run_id), "--domain",
                                     std::to_string(so.domain), "--partition", so.partition, "--mode", to_string(sc.mode),
                                     "--lease", std::to_string(o.lease)};
  if (!so.dds_config.empty()) common.insert(common.end(), {"--dds-config", so.dds_config});
  if (o.rtf) common.insert(common.end(), {"--rtf", std::to_string(*o.rtf)});
  if (o.duration) common.insert(common.end(), {"--duration", std::to_string(*o.duration)});
  if (o.seed) common.insert(common.end(), {"--seed", std::to_string(*o.seed)});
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
  run_context ctx(so, orchestrator_sender, "orchestrator");
  inbox<armada_ServiceEvent> events(ctx, ctx.events_topic, dds::qos().reliable().keep_all().transient_local(), "events",
                                    64, false);
  inbox<armada_ServiceEvent> progress(ctx, ctx.progress_topic, ctx.progress_qos(), "progress", 8, false);

  std::vector<child> kids;
  auto start = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = common;
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string exe = bin + "/armada-" + name.substr(0, name.find('-'));
    kids.push_back({name, spawn(exe, args, dir / "logs" / (name + ".log"), name), {}, args, exe});
  };
  // Injected crashes (scenario faults.crashes): SIGKILL when the run reaches `at`, a
  // restart (with --restart) `restart_after` wall seconds later.
  struct pending_crash {
    crash_spec spec;
    bool killed = false, restarted = false;
    clock_type::time_point killed_at{};
  };
  std::vector<pending_crash> crashes;
  for (const crash_spec& c : sc.crashes)
    if (here(c.service)) crashes.push_back({c});
  auto find_child = [&](const std::string& name) -> child& {
    for (auto& c : kids)
      if (c.name == name) return c;
    throw std::logic_error("no service " + name);
  };
  for (const std::string& name : plan.services) {
    if (name == "logger") {
      if (o.record) start("logger", {"--out", o.out_dir});
      else start("logger", {"--out", o.out_dir, "--no-mcap"});
    } else if (name.starts_with("plant-") || name.starts_with("follower-")) {
      start(name, {"--id", name.substr(name.find('-') + 1)});
    } else {
      start(name, {});
    }
  }
  out << "run " << so.run_id << ": " << kids.size() << " services" << (plan.host.empty() ? "" : " on host " + plan.host)
      << " on domain " << so.domain << ", partition " << so.partition << ", mode " << to_string(sc.mode) << "; logs in "
      << (dir / "logs").string() << "\n"
      << std::flush;  // a script reads the run id, domain and partition from this line while the run goes on

  const double total = sc.sim.duration.seconds();
  const bool lockstep_mode = sc.mode == time_mode::lockstep;
  const auto t0 = clock_type::now();
  auto last_print = t0;
  double sim_t = 0;
  int rc = 0;
  const bool tty = isatty(2);
  child* logger = logger_here ? &find_child("logger") : nullptr;
  bool logger_stopped = false;  // the logger (on another host) announced the end of the run
  std::optional<double> start_epoch;  // realtime: the leader's announced start
  auto crashed_on_purpose = [&](const child& c) {
    return std::any_of(crashes.begin(), crashes.end(),
                       [&](const pending_crash& p) { return p.spec.service == c.name && p.killed && !p.restarted; });
  };
  while (true) {
    reap(kids);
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
      child& c = find_child(p.spec.service);
      if (!p.killed && sim_t >= p.spec.at.seconds() && !c.status) {
        kill(c.pid, SIGKILL);
        int st = 0;
        waitpid(c.pid, &st, 0);
        c.status = 128 + SIGKILL;
        p.killed = true;
        p.killed_at = clock_type::now();
        ctx.event(armada_EVENT_CRASH_INJECTED, fmt::format("killed {} (SIGKILL) at t = {:.3f} s", c.name, sim_t), 0, sim_t, 0, c.name);
        std::cerr << (tty ? "\r" : "") << "fault: killed " << c.name << " at t = " << std::fixed << std::setprecision(2) << sim_t
                  << " s" << (p.spec.restart_after ? "" : " (no restart)") << "\n";
      }
      if (p.killed && !p.restarted && p.spec.restart_after &&
          clock_type::now() - p.killed_at >= std::chrono::duration<double>(*p.spec.restart_after)) {
        std::vector<std::string> args = c.args;
        args.push_back("--restart");
        if (start_epoch) args.insert(args.end(), {"--start-epoch", fmt::format("{:.6f}", *start_epoch)});
        ++c.restarts;
        c.pid = spawn(c.exe, args, dir / "logs" / (c.name + ".restart-" + std::to_string(c.restarts) + ".log"), c.name);
        c.status.reset();
        p.restarted = true;
        const double down = std::chrono::duration<double>(clock_type::now() - p.killed_at).count();
        ctx.event(armada_EVENT_RESTARTED, fmt::format("restarted {} after {:.3f} s", c.name, down), 0, down, 0, c.name);
        std::cerr << (tty ? "\r" : "") << "fault: restarted " << c.name << " after " << std::setprecision(2) << down << " s\n";
      }
    }
    // SIGINT/SIGTERM to this process: before the DDS context existed (g_signal), or since
    // (its Asio signal_set owns the signals then and sets stopping()).
    if (const int sig = g_signal.load() ? g_signal.load() : ctx.stop_signal()) {
      std::cerr << (tty ? "\n" : "") << "interrupted (" << strsignal(sig) << "): stopping every service\n";
      stop_all(kids, grace);
      rc = 128 + sig;
      break;
    }
    if (logger && logger->status && !crashed_on_purpose(*logger)) break;
    if (!logger && logger_stopped) {
      out << "the logger announced the end of the run: stopping the services of this host\n";
      break;
    }
    if (!logger && std::all_of(kids.begin(), kids.end(), [](const child& c) { return c.status.has_value(); })) break;
    bool failed = false;
    for (auto& c : kids)
      if (c.status && *c.status != 0 && !crashed_on_purpose(c)) {
        std::cerr << (tty ? "\n" : "") << "service " << c.name << " exited with status " << *c.status << " (see "
                  << (dir / "logs" / (c.name + ".log")).string() << ")\n";
        failed = true;
      }
    if (failed) {
      stop_all(kids, grace);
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
    std::this_thread::sleep_for(100ms);
  }
  if (rc == 0) {
    stop_all(kids, grace);
    for (auto& c : kids)
      if (c.status && *c.status != 0 && *c.status != 128 + SIGTERM && !crashed_on_purpose(c)) {
        std::cerr << "service " << c.name << " exited with status " << *c.status << "\n";
        rc = 1;
      }
  }
  const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
  if (o.progress && tty) std::cerr << "\n";
  if (rc == 0 && !lockstep_mode && logger_here) print_timing(out, dir / "summary.json");
  out << (rc == 0 ? "completed" : "FAILED") << " in " << std::fixed << std::setprecision(2) << wall << " s wall; outputs in "
      << dir.string() << "\n";
  return rc;
}

}  // namespace armada::svc
