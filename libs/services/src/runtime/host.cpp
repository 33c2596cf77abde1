#include "armada/services/host.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <deque>
#include <filesystem>
#include <thread>

#include "runtime/asio_clock.hpp"
#include "runtime/driver.hpp"
#include "runtime/protocol.hpp"

namespace armada::svc {

std::unique_ptr<component> make_component(run_context& ctx);  // services.cpp

namespace {
thread_local const slot* current_slot = nullptr;  // the service this thread runs now

/// The settings the drivers go by, from the run's environment.
driver_config driver_config_of(const run_env& env) {
  driver_config c;
  c.lockstep_timeout = env.sc().lockstep_timeout;
  c.step = env.sc().sim.step;
  c.realtime_factor = env.sc().realtime_factor;
  c.deadline = env.deadline();
  c.start_epoch = env.options().start_epoch;
  c.logger_outage = env.outage_of(service_name(service_kind::logger));
  return c;
}
}  // namespace

struct component_host::impl {
  impl(std::unique_ptr<run_env> own, run_env& e, host_options h)
      : owned_env(std::move(own)), hopt(std::move(h)), env(e), work(io.get_executor()), signals(io) {
    const std::vector<std::string> known = service_names(static_cast<int>(env.sc().sim.followers.size()));
    if (hopt.services.size() == 1 && hopt.services.front() == "all") hopt.services = known;
    for (const std::string& name : hopt.services) {
      if (std::find(known.begin(), known.end(), name) == known.end())
        throw input_error("unknown service '" + name + "' (this scenario's services: " + fmt::format("{}", fmt::join(known, ", ")) + ")");
      for (const slot& s : slots)
        if (s.name == name) throw input_error("service '" + name + "' is given twice");
      slot& s = slots.emplace_back();
      s.name = name;
      s.id = *parse_service_id(name);
    }
    if (slots.empty()) throw input_error("no services to run");
    const host_view view{clock, driver_config_of(env), start_epoch, [this](slot& s, const std::function<void()>& fn) { guarded(s, fn); },
                         [this](slot& s) { crash(s); }};
    drv = env.lockstep() ? make_lockstep_driver(view) : make_realtime_driver(view);
    for (slot& s : slots) create(s, env.options().restart);
  }

  ~impl() {
    for (slot& s : slots) destroy(s);
  }

  /// A logger per service: its own file in log_dir, else stderr, with the service's name.
  std::shared_ptr<spdlog::logger> make_log(const slot& s) {
    spdlog::sink_ptr sink;
    if (hopt.log_dir.empty()) {
      sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    } else {
      std::filesystem::create_directories(hopt.log_dir);
      const std::string file = s.name + (s.restarts > 0 ? ".restart-" + std::to_string(s.restarts) : std::string()) + ".log";
      sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>((std::filesystem::path(hopt.log_dir) / file).string(), true);
    }
    auto log = std::make_shared<spdlog::logger>(s.name, sink);
    log->set_pattern("[%H:%M:%S.%e] [" + s.name + "] [%l] %v");
    log->flush_on(spdlog::level::info);
    return log;
  }

  /// Data arrived for `s`: one host service runs its steps right here, on Cyclone's
  /// delivering thread (one thread hop less); several post to the one executor thread.
  std::function<void(bool)> on_data(slot& s) {
    return [this, &s](bool step_input) {
      if (s.batched) return post_batched_poll(s);
      if (slots.size() == 1 && step_input) return kick(s);
      post_poll(s);
    };
  }

  /// A service that runs on its data (the logger) is polled at most every batch_period, on
  /// the executor thread, so that it takes many samples per poll: nothing waits for it but
  /// the progress window, over a hundred steps ahead.
  void post_batched_poll(slot& s) {
    if (s.queued.exchange(true)) return;
    boost::asio::post(io_of(s), [this, &s] {
      if (!s.batch_timer) s.batch_timer = std::make_unique<boost::asio::steady_timer>(io_of(s));
      s.batch_timer->expires_after(batch_period);
      s.batch_timer->async_wait([this, &s](const boost::system::error_code& ec) {
        s.queued = false;
        if (!ec) guarded(s, [this, &s] { drv->poll(s); });
      });
    });
  }
  static constexpr auto batch_period = std::chrono::milliseconds(1);

  /// Polls `s` on the executor thread (at most one poll queued).
  void post_poll(slot& s) {
    if (!s.queued.exchange(true))
      boost::asio::post(io, [this, &s] {
        s.queued = false;
        guarded(s, [this, &s] { drv->poll(s); });
      });
  }

  /// A host of one service runs its steps right on Cyclone's delivering thread (one
  /// thread hop less), but never waits there: if the service is busy (on another thread,
  /// or this one: its own write delivered to its own reader), it is marked to poll again
  /// when the holder lets go. Waiting inside a listener would deadlock: Cyclone does not
  /// call a reader's listener while its previous call runs.
  void kick(slot& s) {
    s.again = true;
    if (current_slot == &s) return;
    // Only steps run in the listener; starting up and finishing create DDS entities and
    // files, which must not happen inside a listener: those go to the executor thread.
    // The executor thread never polls from inside a listener: it gets here from a write of
    // its own (an event from a status handler) delivered locally, inside dds_write.
    if (s.st != slot::state::running || std::this_thread::get_id() == executor_thread) return post_poll(s);
    while (s.again.load()) {
      if (s.waiters.load() > 0) return;  // the executor thread waits for it: it polls next (no starving it)
      std::unique_lock lock(s.m, std::try_to_lock);
      if (!lock) return;  // the holder polls again after it lets go
      s.again = false;
      run_locked(s, [this, &s] { drv->poll(s); });
    }
  }
  void create(slot& s, bool restart) {
    s.restart = restart;
    s.log = make_log(s);
    const int incarnation = s.restarts + (env.options().restart ? 1 : 0);
    s.ctx = std::make_unique<run_context>(env, s.name, s.log, io.get_executor(), on_data(s), incarnation);
    s.crash = env.outage_of(s.name);
    s.rejoins = env.restart_steps(s.name);
    s.matched_at = 0;
    s.crashed = false;
    s.c = make_component(*s.ctx);
    s.c->inputs().set_policy(drv->policy());
    s.batched = !s.c->phase();
    // Beside paced services, one that runs on its data (the logger: chunk compression, file
    // writes) gets a thread of its own, so that its work never delays a tick.
    s.own_thread = s.batched && slots.size() > 1;
    if (env.lockstep() && s.id.info().paced_by_progress) s.progress = std::make_unique<run_progress>(*s.ctx);
    // Realtime: where the leader's announced start comes from (when it is not in this host).
    if (!env.lockstep())
      s.start_events = std::make_unique<start_announcements>(*s.ctx);
    s.next = 0;
    s.steps_run = 0;
    s.missed = 0;
    s.lateness = {};
    s.window_lateness = {};
    s.window_late_base = s.window_missed_base = 0;
    s.since = s.progressed = steady_clock::now();
    s.st = slot::state::preparing;
  }

  /// Service `s` dies by its crash schedule (under its mutex, from its driver): what it
  /// wrote of its last step is delivered, then it ends as a SIGKILL would end it: a
  /// process of its own exits at once; beside others its participant is deleted without
  /// the end-of-run protocol.
  void crash(slot& s) {
    // Nothing more runs from here (run_locked skips a dead service); the end itself runs on
    // its executor thread: never inside a Cyclone listener, whose thread may be the one
    // that takes the acknowledgements it waits for.
    s.st = slot::state::dead;
    boost::asio::post(io_of(s), [this, &s] {
      std::lock_guard lock(s.m);
      const std::int64_t k = s.crash->from;  // (a service without steps dies somewhere after it)
      const sim_time at = sim_time::at_step(k, env.sc().sim.step);
      s.ctx->event(armada_EVENT_CRASH_INJECTED, fmt::format("{} dies by the crash schedule before step {}", s.name, k), 0, at.seconds(),
                   static_cast<std::uint64_t>(k), s.name);
      s.c->crash();
      if (dds_wait_for_acks(s.ctx->pub().get(), DDS_SECS(5)) != DDS_RETCODE_OK)
        s.log->warn("{}: not every reader acknowledged its last samples within 5 s (a dead reader?)", s.name);
      s.log->flush();
      if (hopt.exit_on_crash && slots.size() == 1) _exit(scheduled_crash_exit);
      destroy(s);
      // Only now may armada run restart it (restart() re-creates the slot).
      s.crashed_wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      s.crashed = true;
    });
  }

  /// Deletes the service's DDS entities (its participant last), as a crash leaves them.
  void destroy(slot& s) {
    if (s.timer) s.timer->cancel();
    s.timer.reset();
    if (s.batch_timer) s.batch_timer->cancel();
    s.batch_timer.reset();
    s.start_events.reset();
    s.progress.reset();
    s.c.reset();
    s.ctx.reset();
  }

  void guarded(slot& s, const std::function<void()>& fn) {
    {
      ++s.waiters;
      std::lock_guard lock(s.m);
      --s.waiters;
      run_locked(s, fn);
      if (s.again.exchange(false) && slots.size() == 1) run_locked(s, [this, &s] { drv->poll(s); });
    }
    if (s.again.load() && slots.size() == 1) kick(s);  // data came while it was held
  }

  /// Runs `fn` on service `s` (its mutex held); an exception marks it failed.
  void run_locked(slot& s, const std::function<void()>& fn) {
    if (!s.c || s.st == slot::state::dead || s.st == slot::state::failed) return;
    current_slot = &s;
    try {
      s.ctx->rethrow_listener_errors();
      fn();
    } catch (const std::exception& e) {
      (s.log ? s.log : spdlog::default_logger())->error("{} failed: {}", s.name, e.what());
      s.st = slot::state::failed;
      try {  // the orchestrator prints errors: say what failed (a file and errno, ...), not only an exit status
        s.ctx->event(armada_EVENT_ERROR, fmt::format("{} failed: {}", s.name, e.what()));
      } catch (const std::exception&) {
      }
      failed = true;
      boost::asio::post(io, [this] { check_end(); });  // (the main executor: it ends the host)
    }
    current_slot = nullptr;
  }

  void idle() {
    for (slot& s : slots) {
      if (s.own_thread) boost::asio::post(io_batched, [this, &s] { guarded(s, [this, &s] { drv->idle(s); }); });
      else guarded(s, [this, &s] { drv->idle(s); });
    }
    check_end();
    if (io.stopped()) return;
    idle_timer->expires_after(protocol::idle_period);
    idle_timer->async_wait([this](const boost::system::error_code& ec) {
      if (!ec) idle();
    });
  }

  /// The host ends when the logger (if here) is done, a service failed, or on a stop.
  void check_end() {
    bool end = failed || stop_signal.load() != 0 || stop_requested;
    for (const slot& s : slots)
      if (s.id.info().ends_run && s.st == slot::state::done) end = true;
    if (end) {
      work.reset();
      io.stop();
      work_batched.reset();
      io_batched.stop();
    }
  }

  /// The executor of service `s`: the host's, or the thread of its own (own_thread).
  boost::asio::io_context& io_of(const slot& s) { return s.own_thread ? io_batched : io; }

  void stop(int sig) {
    stop_signal = sig;
    stop_requested = true;
    for (slot& s : slots) guarded(s, [&s] { s.c->stop(); });
    check_end();
  }

  slot& find(const std::string& name) {
    for (slot& s : slots)
      if (s.name == name) return s;
    throw input_error("no service '" + name + "' in this host");
  }

  std::unique_ptr<run_env> owned_env;
  host_options hopt;
  run_env& env;
  boost::asio::io_context io{1};  // one thread runs it: posts from that thread need no lock
  asio_clock clock{io};           // the drivers' time and timers
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work;
  // The thread of a service that runs on its data beside paced ones (slot::own_thread).
  boost::asio::io_context io_batched{1};
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_batched{io_batched.get_executor()};
  boost::asio::signal_set signals;
  std::unique_ptr<boost::asio::steady_timer> idle_timer;
  std::optional<double> start_epoch;
  std::deque<slot> slots;  // stable addresses: listeners and timers hold references
  std::unique_ptr<driver> drv;
  std::atomic<int> stop_signal{0};
  std::thread::id executor_thread;
  bool stop_requested = false;
  std::atomic<bool> failed{false};
};

component_host::component_host(const service_options& o, host_options h) {
  auto env = std::make_unique<run_env>(o);
  run_env& e = *env;
  p_ = std::make_unique<impl>(std::move(env), e, std::move(h));
}
component_host::component_host(run_env& env, host_options h) : p_(std::make_unique<impl>(nullptr, env, std::move(h))) {}
component_host::~component_host() = default;

const run_env& component_host::env() const { return p_->env; }

int component_host::run() {
  prctl(PR_SET_TIMERSLACK, 1UL);  // the default 50 us slack is a twentieth of a realtime period at RTF 1
  if (p_->hopt.handle_signals) {
    p_->signals.add(SIGINT);
    p_->signals.add(SIGTERM);
    p_->signals.async_wait([this](const boost::system::error_code& ec, int sig) {
      if (ec) return;
      spdlog::info("signal {}: stopping", sig);
      p_->stop(sig);
    });
  }
  p_->executor_thread = std::this_thread::get_id();
  p_->idle_timer = std::make_unique<boost::asio::steady_timer>(p_->io);
  // Every first poll goes through the host's executor, even that of a service with a thread
  // of its own: a stop requested before run() is then handled before any service begins,
  // whichever thread is faster.
  for (slot& s : p_->slots)
    boost::asio::post(p_->io, [this, &s] {
      boost::asio::post(p_->io_of(s), [this, &s] { p_->guarded(s, [this, &s] { p_->drv->poll(s); }); });
    });
  boost::asio::post(p_->io, [this] { p_->idle(); });
  std::thread batched;
  if (std::any_of(p_->slots.begin(), p_->slots.end(), [](const slot& s) { return s.own_thread; }))
    batched = std::thread([this] { p_->io_batched.run(); });
  p_->io.run();
  p_->work_batched.reset();
  p_->io_batched.stop();
  if (batched.joinable()) batched.join();
  p_->signals.cancel();
  if (p_->failed) return code(exit_status::failed);
  // A logger that wrote its outputs decides (a stop that came after it changes nothing).
  for (const slot& s : p_->slots)
    if (s.id.info().ends_run && s.st == slot::state::done) return s.exit_code;
  if (const int sig = p_->stop_signal.load()) return signalled(sig);
  for (const slot& s : p_->slots)
    if (s.id.info().ends_run) return code(exit_status::incomplete);
  return code(exit_status::ok);
}

void component_host::request_stop(int signal) {
  boost::asio::post(p_->io, [this, signal] { p_->stop(signal); });
}

void component_host::kill(const std::string& service) {
  slot& s = p_->find(service);  // (the slots never change: safe from any thread)
  boost::asio::post(p_->io_of(s), [this, &s] {
    std::lock_guard lock(s.m);
    s.st = slot::state::dead;
    p_->destroy(s);
  });
}

void component_host::restart(const std::string& service) {
  slot& s = p_->find(service);
  boost::asio::post(p_->io_of(s), [this, &s] {  // on its own executor: its timers live there
    std::lock_guard lock(s.m);
    ++s.restarts;
    p_->destroy(s);  // (a crash has deleted it already)
    p_->create(s, true);
    boost::asio::post(p_->io_of(s), [this, &s] { p_->guarded(s, [this, &s] { p_->drv->poll(s); }); });
  });
}

bool component_host::failed(const std::string& service) const {
  for (const slot& s : p_->slots)
    if (s.name == service) return s.st == slot::state::failed;
  return false;
}

bool component_host::crashed(const std::string& service) const {
  for (const slot& s : p_->slots)
    if (s.name == service) return s.crashed.load();
  return false;
}

std::optional<double> component_host::crashed_at(const std::string& service) const {
  for (const slot& s : p_->slots)
    if (s.name == service && s.crashed.load()) return s.crashed_wall.load();
  return std::nullopt;
}

bool component_host::finished(const std::string& service) const {
  for (const slot& s : p_->slots)
    if (s.name == service) return s.st == slot::state::done;
  return false;
}

}  // namespace armada::svc
