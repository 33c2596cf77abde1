// `armada run` / `armada launch` on one host: start the services (in one process or each in
// its own), then watch the run to its end: progress, errors, injected crashes, signals.
#include <signal.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <set>
#include <iomanip>
#include <iostream>
#include <map>
#include <thread>

#include "armada/services/host.hpp"
#include "armada/services/orchestrator.hpp"
#include "armada/services/wire.hpp"
#include "service_sets.hpp"

namespace armada::svc {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

/// Realtime: the loop timing of the paced services, from the summary the logger wrote.
void print_timing(std::ostream& out, const fs::path& summary) {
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

/// A lockstep run that is not exact says so loudly, with summary.json's reasons.
void print_inexact(std::ostream& err, const fs::path& summary) {
  err << "NOT EXACT: this lockstep run is not what it claims (summary.json run.exact is false):\n";
  try {
    std::ifstream in(summary);
    const auto doc = nlohmann::json::parse(in);
    for (const auto& r : doc.at("run").at("exactness").at("reasons")) err << "  - " << r.get<std::string>() << "\n";
  } catch (const std::exception& e) {
    err << "  (no reasons in " << summary.string() << ": " << e.what() << ")\n";
  }
}

/// A run whose follower diverged says so as `armada simulate` does, from summary.json.
void print_diverged(std::ostream& out, const fs::path& summary) {
  out << "DIVERGED: follower";
  try {
    std::ifstream in(summary);
    const auto doc = nlohmann::json::parse(in);
    bool first = true;
    for (const auto& d : doc.at("run").at("diverged")) {
      out << (first ? " " : ", follower ") << d.at("id").get<int>() << " at t = " << d.at("at").get<double>() << " s";
      first = false;
    }
    out << "\n  (a non-finite torque or state: from then on its rows in trajectory.csv are not a solution; summary.json lists\n"
           "  it in run.diverged)\n";
  } catch (const std::exception& e) {
    out << "s: see run.diverged (" << summary.string() << ": " << e.what() << ")\n";
  }
}

/// The orchestrator's view of a run: its events and progress, the crashes to inject.
class run_watch {
public:
  run_watch(const run_command_options& o, const scenario& sc, const service_plan& plan, run_env& env)
      : o_(o), sc_(sc), plan_(plan),
        ctx_(env, std::string(orchestrator_name), spdlog::default_logger(), no_status_.get_executor(), {}),
        events_(ctx_, topics::events, 0, "events", 64, false),
        progress_(ctx_, topics::progress, 0, "progress", 8, false),
        timeout_(o.external_timeout),
        tty_(isatty(2)) {
    for (const crash_spec& c : sc.crashes)
      if (here(c.service)) crashes_.push_back({c});
  }
  bool external(const std::string& name) const {
    return std::find(plan_.external.begin(), plan_.external.end(), name) != plan_.external.end();
  }
  bool here(const std::string& name) const {
    return std::find(plan_.services.begin(), plan_.services.end(), name) != plan_.services.end();
  }
  bool error_told(const std::string& name) const { return errors_told_.count(name) > 0; }
  /// Exit status `st` of `name` is its crash schedule's (dead by it, and not restarted or
  /// about to be): no failure, not the end of the run.
  bool crashed_on_purpose(const std::string& name, std::optional<int> st) const {
    return st == scheduled_crash_exit &&
           std::any_of(crashes_.begin(), crashes_.end(), [&](const pending_crash& p) { return p.spec.service == name; });
  }

  /// Takes progress and events: simulated time, the realtime start, the logger's end, errors.
  void drain() {
    progress_.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == logger_sender) sim_t_ = e.value;
      return std::nullopt;
    });
    events_.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == leader_sender && e.kind == armada_EVENT_STARTED && e.value > 0 && !start_epoch_) start_epoch_ = e.value;
      if (e.header.sender_id == logger_sender && e.kind == armada_EVENT_STOPPED) logger_stopped_ = true;
      if (e.header.sender_id == logger_sender && e.kind == armada_EVENT_INFO && std::string_view(e.peer) == "live")
        std::cerr << (tty_ ? "\r" : "") << e.text << "\n";
      const bool error = e.kind == armada_EVENT_ERROR;
      const bool first_refusal = (error || refuses_identity(e)) && external(e.peer) &&
                                 refused_.try_emplace(e.peer, std::string(e.service) + ": " + e.text).second;
      if (error || first_refusal) std::cerr << (tty_ ? "\r" : "") << "service " << e.service << ": " << e.text << "\n";
      if (error) errors_told_.insert(e.service);
      if ((e.kind == armada_EVENT_STARTED || e.kind == armada_EVENT_RESTARTED) && external(e.service) && arrived_.insert(e.service).second)
        std::cerr << (tty_ ? "\r" : "") << "external service " << e.service << " is here: " << e.text << "\n";
      return std::nullopt;
    });
  }

  /// Scheduled crashes (scenario faults.crashes): each service dies by itself at its step
  /// (exit status scheduled_crash_exit); here it is announced and, if the schedule says so,
  /// started again at once as a restart, which joins exactly at its step.
  void follow_crashes(service_set& set) {
    for (pending_crash& p : crashes_) {
      const std::string& name = p.spec.service;
      if (p.killed || set.status(name) != scheduled_crash_exit) continue;
      p.killed = true;
      const double at = p.spec.at.seconds();
      // Dated when it died (as far as this host saw it), so that detections count from then.
      const double died = set.ended_at(name).value_or(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
      ctx_.event_at(died, armada_EVENT_CRASH_INJECTED,
                    fmt::format("{} died by the crash schedule before step {} (t = {:.3f} s)", name, p.spec.kill_step, at), 0, at,
                    static_cast<std::uint64_t>(p.spec.kill_step), name);
      std::cerr << (tty_ ? "\r" : "") << "fault: killed " << name << " at step " << p.spec.kill_step << " (t = " << std::fixed
                << std::setprecision(3) << at << " s) by the crash schedule" << (p.spec.restart_step ? "" : " (no restart)") << "\n";
      if (!p.spec.restart_step) continue;
      set.restart(name, start_epoch_);
      p.restarted = true;
      const double back = sim_time::at_step(*p.spec.restart_step, sc_.sim.step).seconds();
      ctx_.event(armada_EVENT_RESTARTED, fmt::format("restarted {}: it rejoins at step {} (t = {:.3f} s)", name, *p.spec.restart_step, back), 0,
                 p.spec.restart_after->seconds(), static_cast<std::uint64_t>(*p.spec.restart_step), name);
      if (!parse_service_id(name)->info().stepped)  // (the topology: it publishes its lists again as soon as it is up)
        std::cerr << (tty_ ? "\r" : "") << "fault: restarted " << name << ": it publishes its lists again at once\n";
      else
        std::cerr << (tty_ ? "\r" : "") << "fault: restarted " << name << ": it rejoins at step " << *p.spec.restart_step << " (t = "
                  << back << " s)\n";
    }
  }

  /// Whether the run is over, and if a service failed (named on stderr).
  enum class verdict { running, ended, failed };
  verdict check(service_set& set, std::ostream& out) {
    if (!externals_ok()) return verdict::failed;
    const std::string logger = service_name(service_kind::logger);
    if (here(logger))
      if (const auto st = set.status(logger); st && !crashed_on_purpose(logger, st)) return verdict::ended;
    if (!here(logger) && logger_stopped_) {
      out << "the logger announced the end of the run: stopping the services of this host\n";
      return verdict::ended;
    }
    bool all_ended = true, failed = false;
    for (const std::string& name : plan_.services) {
      const std::optional<int> st = set.status(name);
      all_ended = all_ended && st.has_value();
      if (st && *st != 0 && !crashed_on_purpose(name, st)) {
        std::cerr << (tty_ ? "\n" : "") << "service " << name << " exited with status " << *st << " (see " << set.log_of(name).string()
                  << ")\n";
        failed = true;
      }
    }
    if (failed) return verdict::failed;
    return !here(logger) && all_ended ? verdict::ended : verdict::running;
  }

  /// A warning that a sample of an external service's topic was refused for who it claims
  /// to be (another run id, another sender id: inbox::note's text with the reason's name):
  /// it is not the service it was meant to be.
  bool refuses_identity(const armada_ServiceEvent& e) const {
    if (e.kind != armada_EVENT_WARNING || !external(e.peer)) return false;
    const std::string_view text(e.text);
    auto says = [&](reject why) {
      return text.find(std::string("): ") + reject_names[static_cast<std::size_t>(why)]) != std::string_view::npos;
    };
    return text.starts_with("rejected ") && (says(reject::other_run) || says(reject::unknown_sender));
  }

  /// External services: refused (an error event about one: another protocol version), or
  /// not announced (EVENT_STARTED) within --external-timeout: the run fails, naming them.
  bool externals_ok() {
    if (!refused_.empty()) {
      const auto& [name, why] = *refused_.begin();
      std::cerr << (tty_ ? "\n" : "") << "external service " << name << " was refused (" << why << "): stopping the run\n";
      return false;
    }
    if (arrived_.size() == plan_.external.size() || clock_type::now() - started_ < timeout_) return true;
    std::string missing;
    for (const std::string& e : plan_.external)
      if (!arrived_.count(e)) missing.append(missing.empty() ? "" : ", ").append(e);
    std::cerr << (tty_ ? "\n" : "") << "external service" << (plan_.external.size() - arrived_.size() > 1 ? "s " : " ") << missing
              << " never came: no EVENT_STARTED from " << (plan_.external.size() - arrived_.size() > 1 ? "them" : "it") << " with run id "
              << plan_.so.run_id << " on domain " << plan_.so.domain << ", partition " << plan_.so.partition << " within "
              << std::chrono::duration<double>(timeout_).count()
              << " s (--external-timeout; a sample of another run id is refused; docs/protocol.md"
              << (representation_of(sc_) == dds::data_representation::xcdr2
                      ? "; a Fast DDS or ROS 2 program speaks XCDR1 and needs dds.representation: xcdr1, see the services' "
                        "warnings 'speaks another data representation'"
                      : "")
              << "): stopping the run\n";
    return false;
  }

  void print_progress(clock_type::time_point t0) {
    const auto now = clock_type::now();
    if (!o_.progress || now - last_print_ < 500ms) return;
    last_print_ = now;
    const double total = sc_.sim.duration.seconds();
    const double wall = std::chrono::duration<double>(now - t0).count();
    const double rtf = wall > 0 ? sim_t_ / wall : 0;
    std::cerr << (tty_ ? "\r" : "") << "t = " << std::fixed << std::setprecision(2) << sim_t_ << " / " << total << " s, "
              << std::setprecision(1) << rtf << "x real time, ETA "
              << (rtf > 0 ? std::to_string(static_cast<int>((total - sim_t_) / rtf)) + " s" : std::string("?")) << (tty_ ? "   " : "\n")
              << std::flush;
  }
  bool tty() const { return tty_; }

private:
  struct pending_crash {
    crash_spec spec;
    bool killed = false, restarted = false;
  };
  const run_command_options& o_;
  const scenario& sc_;
  const service_plan& plan_;
  boost::asio::io_context no_status_;  // it watches no statuses
  run_context ctx_;
  inbox<armada_ServiceEvent> events_, progress_;
  std::vector<pending_crash> crashes_;
  double sim_t_ = 0;
  bool logger_stopped_ = false;       // the logger (on another host) announced the end of the run
  std::optional<double> start_epoch_;  // realtime: the leader's announced start
  clock_type::time_point last_print_{};
  std::set<std::string> errors_told_;  // services whose EVENT_ERROR was printed
  std::set<std::string> arrived_;      // external services that announced themselves
  std::map<std::string, std::string> refused_;  // external services an error event was about
  clock_type::time_point started_ = clock_type::now();
  std::chrono::duration<double> timeout_;
  bool tty_;
};

/// The last error a service logged ("[...] [error] TEXT"), for a service that failed before
/// its error event reached the orchestrator (a process that exits at once may not deliver it).
std::string last_error_in(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (const auto at = line.find("] [error] "); at != std::string::npos) last = line.substr(at + 10);
  return last;
}

/// After the run: the exit status from every service's (the logger's not_exact: complete,
/// but not exact; diverged: complete, a follower diverged).
int final_code(service_set& set, const service_plan& plan, const run_watch& w, bool& inexact) {
  int rc = 0;
  bool diverged = false;
  for (const std::string& name : plan.services) {
    const int st = set.status(name).value_or(0);
    const bool decides = parse_service_id(name)->info().ends_run;  // the logger's status is the run's
    if (decides && st == code(exit_status::not_exact)) {
      inexact = true;
    } else if (decides && st == code(exit_status::diverged)) {
      diverged = true;
    } else if (st != 0 && st != signalled(SIGTERM) && !w.crashed_on_purpose(name, st)) {
      const std::string why = w.error_told(name) ? std::string() : last_error_in(set.log_of(name));
      std::cerr << "service " << name << " exited with status " << st << (why.empty() ? "" : ": " + why) << " (see "
                << set.log_of(name).string() << ")\n";
      rc = code(exit_status::failed);
    }
  }
  if (rc != 0) return rc;
  return code(inexact ? exit_status::not_exact : diverged ? exit_status::diverged : exit_status::ok);
}

/// What the external services must be given, for a person and (the `external:` line) a script.
void print_external(std::ostream& out, const run_command_options& o, const scenario& sc, const service_plan& plan,
                    const service_options& so) {
  std::string names;
  for (const std::string& e : plan.external) names.append(names.empty() ? "" : ",").append(e);
  out << "external services, not started by armada (start them yourself; docs/protocol.md): " << names << "\n"
      << "  run id " << so.run_id << ", domain " << so.domain << ", partition " << so.partition << ", mode " << to_string(sc.mode)
      << ", protocol " << protocol_version() << ", data representation " << dds::to_string(representation_of(sc))
      << (representation_of(sc) == dds::data_representation::xcdr1 ? " (the types' @final variant: Fast DDS's XCDR1)" : "") << "\n"
      << "  CYCLONEDDS_URI=" << so.dds_config << "\n"
      << "  each one's setup (model, initial state, timing): " << fs::absolute(fs::path(o.out_dir) / "external" / "NAME.json").string() << "\n"
      << "  armada's own services of this run are started with:";
  service_options abs = so;
  abs.scenario_path = fs::absolute(o.scenario_path).string();
  for (const std::string& a : service_arguments(abs, to_string(sc.mode)))
    out << " " << (a.find_first_of(" \"'$;&|<>()*?") == std::string::npos ? a : "'" + a + "'");
  out << "\n  waiting up to " << o.external_timeout << " s for each to announce itself (EVENT_STARTED)\n"
      << "external: services=" << names << " run_id=" << so.run_id << " domain=" << so.domain << " partition=" << so.partition
      << " protocol=" << protocol_version() << " representation=" << dds::to_string(representation_of(sc))
      << " dds_config=" << so.dds_config << "\n"
      << std::flush;
}

}  // namespace

int run_services(const run_command_options& o, const scenario& sc, const service_plan& plan, std::ostream& out) {
  service_options so = plan.so;
  so.out_dir = o.out_dir;  // the logger's, also when it runs in this process
  so.record = o.record;
  const fs::path dir(o.out_dir);
  fs::create_directories(dir / "logs");
  // How long a service may take to stop on SIGTERM before it is killed: its peers notice a
  // dead one within the lease anyway.
  const auto grace = std::chrono::milliseconds(static_cast<std::int64_t>(1000 * std::min(5.0, o.lease + 1.0)));
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // With DDS Security the orchestrator is a participant of its own identity ("orchestrator").
  ::setenv("ARMADA_SERVICE", std::string(orchestrator_name).c_str(), 1);
  run_env env(so);
  run_watch watch(o, sc, plan, env);
  const set_options set_opts{plan.services, so, to_string(sc.mode), dir, o.bin_dir.empty() ? self_dir() : o.bin_dir};
  std::unique_ptr<service_set> set = plan.layout == process_layout::single ? start_in_process(set_opts, env) : start_processes(set_opts);
  out << "run " << so.run_id << ": " << plan.services.size() << " services" << (plan.host.empty() ? "" : " on host " + plan.host) << " ("
      << (plan.layout == process_layout::single ? "one process" : "a process each") << ") on domain " << so.domain << ", partition "
      << so.partition << ", mode " << to_string(sc.mode) << "; logs in " << (dir / "logs").string() << "\n"
      << std::flush;  // a script reads the run id, domain and partition from this line while the run goes on
  if (!plan.external.empty()) print_external(out, o, sc, plan, so);
  const auto t0 = clock_type::now();
  int rc = 0;
  while (true) {
    watch.drain();
    watch.follow_crashes(*set);
    if (const int sig = g_signal.load()) {  // SIGINT/SIGTERM to this process (nothing else in it handles them)
      std::cerr << (watch.tty() ? "\n" : "") << "interrupted (" << strsignal(sig) << "): stopping every service\n";
      set->stop_all(grace);
      rc = signalled(sig);
      break;
    }
    const auto v = watch.check(*set, out);
    if (v != run_watch::verdict::running) {
      set->stop_all(grace);
      rc = code(v == run_watch::verdict::failed ? exit_status::failed : exit_status::ok);
      break;
    }
    watch.print_progress(t0);
    std::this_thread::sleep_for(plan.layout == process_layout::single ? 20ms : 100ms);
  }
  bool inexact = false;
  if (rc == 0) rc = final_code(*set, plan, watch, inexact);
  set.reset();
  const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
  if (o.progress && watch.tty()) std::cerr << "\n";
  if (rc == 0 && sc.mode != time_mode::lockstep && watch.here(service_name(service_kind::logger))) print_timing(out, dir / "summary.json");
  if (inexact) print_inexact(std::cerr, dir / "summary.json");
  if (rc == code(exit_status::diverged)) print_diverged(out, dir / "summary.json");
  out << (rc == 0                                 ? "completed"
          : rc == code(exit_status::not_exact)      ? "completed, NOT EXACT"
          : rc == code(exit_status::diverged)       ? "completed, a follower DIVERGED"
                                                    : "FAILED")
      << " in " << std::fixed << std::setprecision(2) << wall
      << " s wall; outputs in " << dir.string() << "\n";
  return rc;
}

}  // namespace armada::svc
