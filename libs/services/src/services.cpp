#include "armada/services/services.hpp"

#include <spdlog/spdlog.h>
#include <sys/prctl.h>

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <set>
#include <thread>

#include "armada/recorder.hpp"
#include "armada/services/wire.hpp"
#include "recording.hpp"
#include "armada/simulator.hpp"

namespace armada::svc {

namespace {

using namespace std::chrono_literals;
using clock_type = std::chrono::steady_clock;

/// Waits for data on any of a set of readers (a waitset over their read conditions).
class waiter {
public:
  explicit waiter(run_context& ctx) : ws_(ctx.participant()) {}
  void add(const dds::reader_base& r) {
    conds_.emplace_back(r);
    ws_.attach(conds_.back(), static_cast<dds_attach_t>(conds_.size()));
  }
  void wait(std::chrono::nanoseconds timeout) { ws_.wait(timeout); }

private:
  dds::waitset ws_;
  std::deque<dds::read_condition> conds_;
};

/// Blocks until `w` is matched with at least `n` readers (every service of the run that
/// reads this topic). In lockstep nothing may be written before: a volatile sample
/// written before a reader matched would never reach it.
template <class W>
bool wait_matched(run_context& ctx, W& w, std::size_t n, const char* what) {
  auto last_report = clock_type::now();
  while (!ctx.stopping()) {
    if (w.wait_for_matched(n, 100ms)) return true;
    if (clock_type::now() - last_report > 5s) {
      spdlog::info("waiting for {} readers of {} (have {})", n, what, w.matched_count());
      last_report = clock_type::now();
    }
  }
  return false;
}

/// Idles until SIGINT/SIGTERM, running `poll` now and then (to drain readers).
template <class F>
void serve_until_stopped(run_context& ctx, F&& poll) {
  while (!ctx.stopping()) {
    poll();
    std::this_thread::sleep_for(20ms);
  }
}

/// Reports, at most every `period`, that step k is still waiting for something.
class stall_reporter {
public:
  explicit stall_reporter(run_context& ctx) : ctx_(&ctx), since_(clock_type::now()) {}
  void progressed() { since_ = clock_type::now(); }
  template <class F>
  void waiting(std::int64_t k, F&& describe) {
    const auto now = clock_type::now();
    if (now - since_ > ctx_->deadline() && now - last_ > ctx_->deadline()) {
      ctx_->event(armada_EVENT_DEADLINE_MISSED, fmt::format("step {}: still waiting for {}", k, describe()), 0,
                  std::chrono::duration<double>(now - since_).count(), static_cast<std::uint64_t>(k));
      last_ = now;
    }
  }

private:
  run_context* ctx_;
  clock_type::time_point since_, last_{};
};

/// The inputs of a lockstep service that may stop coming: a crashed peer. An input
/// waits for its sample of each step; once a step has waited `time.lockstep_timeout`, or
/// DDS reports its writer's liveliness lost, the input counts as lost (an
/// EVENT_INPUT_LOST) and the steps go on without it (the service's missing-data rule)
/// until it sends a sample of a recent step again (EVENT_INPUT_RESUMED). A stream that
/// has never sent is waited for however long it takes (the run waits for late services).
/// Without crashes nothing is ever lost, and lockstep stays exact.
class lockstep_inputs {
public:
  explicit lockstep_inputs(run_context& ctx)
      : ctx_(&ctx),
        timeout_(std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(ctx.sc().lockstep_timeout))) {}

  /// `what` names the stream in events, `peer` the service that writes it.
  /// `upstream`: a service the peer itself depends on; when DDS reports it dead, this
  /// input counts as lost too (a controller whose plant died sends nothing).
  std::size_t add(std::string what, std::string peer, std::string upstream = {}) {
    inputs_.push_back({std::move(what), std::move(peer), std::move(upstream), false, {}, {}});
    return inputs_.size() - 1;
  }
  bool lost(std::size_t i) const { return inputs_[i].lost; }
  bool any_lost() const {
    return std::any_of(inputs_.begin(), inputs_.end(), [](const input& in) { return in.lost; });
  }
  /// Step k runs now; `newest` is the newest step that input i has queued. A lost input
  /// that sends from step k - 1 on again is waited for again.
  void seen(std::size_t i, std::optional<std::uint64_t> newest, std::int64_t k) {
    input& in = inputs_[i];
    if (newest) in.newest = std::max(in.newest.value_or(0), *newest);
    // Back: a sample newer than any before the loss, of step k - 1 or later.
    if (!in.lost || !newest || (in.newest_when_lost && *newest <= *in.newest_when_lost) ||
        static_cast<std::int64_t>(*newest) + 1 < k)
      return;
    in.lost = false;
    ctx_->event(armada_EVENT_INPUT_RESUMED, fmt::format("{}: {} is back (its step {})", ctx_->name(), in.what, *newest), 0,
                static_cast<double>(*newest), static_cast<std::uint64_t>(k), in.peer);
  }
  /// Step k has waited `stalled`; `missing(i)` tells whether input i lacks its sample of
  /// step k. Marks as lost the missing inputs whose peer DDS reports dead, or every
  /// missing input after the timeout. True if any input was newly lost.
  template <class Missing>
  bool give_up(std::int64_t k, clock_type::duration stalled, Missing&& missing) {
    bool changed = false;
    for (std::size_t i = 0; i < inputs_.size(); ++i) {
      input& in = inputs_[i];
      if (in.lost || !missing(i)) continue;
      const bool dead = ctx_->peer_lost(in.peer);
      const bool upstream_dead = !in.upstream.empty() && ctx_->peer_lost(in.upstream);
      // A stream that never sent is waited for (a service that starts late is not dead).
      if (!dead && !upstream_dead && (stalled < timeout_ || !in.newest)) continue;
      in.lost = true;
      in.newest_when_lost = in.newest;
      changed = true;
      const double waited = std::chrono::duration<double>(stalled).count();
      ctx_->event(armada_EVENT_INPUT_LOST,
                  fmt::format("{}: {} counts as lost from step {} ({} after {:.3f} s)", ctx_->name(), in.what, k,
                              dead            ? "its writer lost liveliness"
                              : upstream_dead ? in.upstream + " lost liveliness"
                                              : "no sample",
                              waited),
                  0, waited, static_cast<std::uint64_t>(k), in.peer);
    }
    return changed;
  }

private:
  struct input {
    std::string what, peer, upstream;
    bool lost;
    std::optional<std::uint64_t> newest, newest_when_lost;
  };
  run_context* ctx_;
  clock_type::duration timeout_;
  std::vector<input> inputs_;
};

/// Lockstep without a thread hop. `advance` takes what has arrived and runs every step
/// whose inputs are complete; it is called on Cyclone's delivery thread whenever one of
/// the inputs gets data (pass `trigger()` to `run_context::watch`), under a mutex, so
/// a step's reply leaves from the thread that received its last input. The service's
/// own thread only starts it, reports stalls, gives up on inputs that stopped coming
/// (`idle`) and waits for the end.
class inline_lockstep {
public:
  /// `advance(k)`: runs steps from k on; returns the next step it still waits for.
  using advance_fn = std::function<std::int64_t(std::int64_t)>;
  /// `idle(k, stalled)`: step k has waited `stalled`; true to run `advance` now (an input
  /// was given up, or steps go on without one). Called under the same mutex.
  using idle_fn = std::function<bool(std::int64_t, clock_type::duration)>;
  inline_lockstep(run_context& ctx, advance_fn advance, idle_fn idle = {})
      : ctx_(&ctx), advance_(std::move(advance)), idle_(std::move(idle)) {}

  dds::status_listener::data_handler trigger() {
    return [this] { pump(); };
  }

  /// Runs steps `first`.. until `last` is done or the service is stopped; `describe`
  /// names what a stalled step waits for.
  template <class F>
  void run(std::int64_t first, std::int64_t last, F&& describe) {
    {
      std::lock_guard lock(mutex_);
      next_ = first;
      started_ = true;
    }
    pump();  // what arrived before the start
    stall_reporter stall(*ctx_);
    std::int64_t seen = first;
    auto since = clock_type::now();
    bool busy = false;
    while (!ctx_->stopping()) {
      ctx_->rethrow_listener_errors();
      std::int64_t k;
      {
        std::lock_guard lock(mutex_);
        if (next_ != seen) {
          seen = next_;
          since = clock_type::now();
          stall.progressed();
        }
        if (idle_) busy = idle_(next_, clock_type::now() - since);
        if (busy) next_ = advance_(next_);
        k = next_;
      }
      if (k > last) break;
      if (k == seen) stall.waiting(k, describe);
      std::this_thread::sleep_for(busy ? 2ms : 20ms);
    }
    std::lock_guard lock(mutex_);
    started_ = false;  // stopped: late deliveries no longer step
  }

private:
  void pump() {
    std::lock_guard lock(mutex_);
    if (started_) next_ = advance_(next_);
  }

  run_context* ctx_;
  advance_fn advance_;
  idle_fn idle_;
  std::mutex mutex_;
  bool started_ = false;
  std::int64_t next_ = 0;
};

/// Where the run is: the logger's newest progress (RunProgress, durable). Restarted
/// services join there; a plant whose controller is gone paces by it.
class run_progress {
public:
  explicit run_progress(run_context& ctx)
      : in_(ctx, ctx.progress_topic, ctx.progress_qos(), "progress", 8, false) {}
  /// The steps the logger has recorded (-1: no news yet).
  std::int64_t recorded() {
    in_.drain([this](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id != logger_sender) return reject::unknown_sender;
      recorded_ = std::max(recorded_, static_cast<std::int64_t>(e.header.step));
      last_news_ = clock_type::now();
      return std::nullopt;
    });
    return recorded_;
  }
  /// Waits up to `patience` for the first news.
  std::int64_t wait(run_context& ctx, clock_type::duration patience) {
    const auto until = clock_type::now() + patience;
    while (recorded() < 0 && clock_type::now() < until && !ctx.stopping()) std::this_thread::sleep_for(5ms);
    return recorded_;
  }
  clock_type::duration since_news() const { return clock_type::now() - last_news_; }
  dds::reader<armada_ServiceEvent>& reader() { return in_.reader(); }

private:
  inbox<armada_ServiceEvent> in_;
  std::int64_t recorded_ = -1;
  clock_type::time_point last_news_ = clock_type::now();
};

/// Wall-clock pacing for realtime mode: tick k happens at start + (k + phase) * step / rtf.
/// Plants and the leader tick at phase 0 (they publish the state of step k), followers at
/// phase 0.5 (the state of step k has arrived, the torque reaches the plant before its
/// next tick), so realtime runs the lockstep sequence whenever latencies stay below half
/// a period. Records how late each wake-up was.
class pacer {
public:
  pacer(const run_context& ctx, clock_type::time_point start, double phase)
      : period_(std::chrono::duration_cast<clock_type::duration>(
            std::chrono::duration<double>(ctx.sc().sim.step.seconds() / ctx.sc().realtime_factor))),
        start_(start + std::chrono::duration_cast<clock_type::duration>(period_ * phase)),
        timer_(io_) {
    prctl(PR_SET_TIMERSLACK, 1UL);  // the default 50 us slack is a twentieth of a period at RTF 1
  }
  void wait(std::int64_t k) {
    const auto at = start_ + period_ * k;
    timer_.expires_at(at);
    timer_.wait();
    late_.push_back(std::chrono::duration<double, std::micro>(clock_type::now() - at).count());
  }
  /// The first tick that is not yet due (a restart joins there).
  std::int64_t next_tick() const {
    const auto now = clock_type::now();
    if (now <= start_) return 0;
    return (now - start_) / period_ + 1;
  }
  struct lateness {
    std::uint64_t ticks = 0;
    double p50 = 0, p99 = 0, max = 0;  // [us]
  };
  lateness stats() {
    if (late_.empty()) return {};
    std::sort(late_.begin(), late_.end());
    auto pct = [&](double p) { return late_[static_cast<std::size_t>(p * static_cast<double>(late_.size() - 1))]; };
    return {late_.size(), pct(0.5), pct(0.99), late_.back()};
  }
  /// "p50 .. us, p99 .. us, max .. us" of the wake-up lateness.
  std::string jitter() {
    const lateness l = stats();
    return fmt::format("wake-up lateness p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over {} ticks", l.p50, l.p99, l.max,
                       l.ticks);
  }
  /// Logs the lateness (as an event) and publishes it for the run's summary.
  void report(run_context& ctx, const std::string& service, std::uint32_t related, std::uint64_t late_inputs,
              const std::string& late_what) {
    ctx.streams_ended();
    const lateness l = stats();
    ctx.event(armada_EVENT_INFO, fmt::format("{} {}; {} {}", service, jitter(), late_inputs, late_what), related,
              static_cast<double>(late_inputs));
    ctx.publish_timing(service, l.ticks, l.p50, l.p99, l.max, late_inputs);
  }

private:
  clock_type::duration period_;
  clock_type::time_point start_;
  boost::asio::io_context io_;
  boost::asio::steady_timer timer_;
  std::vector<double> late_;
};

/// Realtime runs start together: the leader announces a wall-clock start time on the
/// (durable) events topic, and every service paces from it. Same host, or hosts with
/// synchronised clocks (see README).
clock_type::time_point announced_start(run_context& ctx) {
  if (ctx.options().start_epoch) {
    const auto at = std::chrono::system_clock::time_point(std::chrono::duration_cast<std::chrono::system_clock::duration>(
        std::chrono::duration<double>(*ctx.options().start_epoch)));
    return clock_type::now() + std::chrono::duration_cast<clock_type::duration>(at - std::chrono::system_clock::now());
  }
  inbox<armada_ServiceEvent> ev(ctx, ctx.events_topic, dds::qos().reliable().keep_all().transient_local(), "events", 64, false);
  std::optional<double> epoch;
  auto since = clock_type::now();
  while (!ctx.stopping() && !epoch) {
    ev.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == leader_sender && e.kind == armada_EVENT_STARTED && e.value > 0) epoch = e.value;
      return std::nullopt;
    });
    if (!epoch) std::this_thread::sleep_for(5ms);
    if (clock_type::now() - since > 5s) {
      spdlog::info("waiting for the leader's start time");
      since = clock_type::now();
    }
  }
  const auto sys_now = std::chrono::system_clock::now();
  const auto steady_now = clock_type::now();
  const auto at = std::chrono::system_clock::time_point(std::chrono::duration_cast<std::chrono::system_clock::duration>(
      std::chrono::duration<double>(epoch.value_or(0))));
  return steady_now + std::chrono::duration_cast<clock_type::duration>(at - sys_now);
}

double epoch_seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

const follower_setup& follower_of(const run_context& ctx, int id) {
  const auto& fs = ctx.sc().sim.followers;
  if (id < 1 || id > static_cast<int>(fs.size()))
    throw input_error("--id must be a follower id 1.." + std::to_string(fs.size()) + ", got " + std::to_string(id));
  return fs[static_cast<std::size_t>(id - 1)];
}


std::size_t follower_count(const run_context& ctx) { return ctx.sc().sim.followers.size(); }

/// The followers that listen to robot `id` (a_ji > 0) in some topology version.
std::size_t listeners_of(const run_context& ctx, int id) {
  std::size_t n = 0;
  for (Eigen::Index j = 0; j < ctx.sc().sim.adjacency.rows(); ++j) {
    bool listens = ctx.sc().sim.adjacency(j, id - 1) > 0;
    for (const graph_change& c : ctx.sc().sim.graph_changes) listens = listens || c.adjacency(j, id - 1) > 0;
    n += listens ? 1 : 0;
  }
  return n;
}

/// A restart joins where the run is: waits up to `patience` until every queue that
/// `for_each_queue(fn)` visits has data (calling `drain` meanwhile) and returns the first
/// step they all have (the newest of their oldest steps), at least `from`.
template <class Drain, class ForEach>
std::int64_t first_step_with_data(run_context& ctx, clock_type::duration patience, std::int64_t from, Drain&& drain,
                                  ForEach&& for_each_queue) {
  const auto until = clock_type::now() + patience;
  bool have_all = false;
  while (!ctx.stopping() && !have_all && clock_type::now() < until) {
    std::this_thread::sleep_for(5ms);
    drain();
    have_all = true;
    for_each_queue([&](const auto& q) { have_all = have_all && !q.empty(); });
  }
  for_each_queue([&](const auto& q) {
    if (q.oldest_step()) from = std::max(from, static_cast<std::int64_t>(*q.oldest_step()));
  });
  return from;
}

}  // namespace

// ---------------------------------------------------------------------------------------
int run_topology(const service_options& o) {
  run_context ctx(o, topology_sender, "topology");
  const simulation_config& sim = ctx.sc().sim;
  // Version 1 is the scenario's graph from step 0; each graph change is a further version
  // from its step. All are published at once (durable), so every follower knows every
  // version, and every neighbour it will ever need, before the first step.
  std::vector<std::pair<std::uint64_t, network_graph>> versions;
  versions.emplace_back(0, network_graph(sim.adjacency, sim.leader_weights));
  for (const graph_change& c : sim.graph_changes)
    versions.emplace_back(static_cast<std::uint64_t>(c.at / sim.step), network_graph(c.adjacency, c.leader_weights));
  dds::writer<armada_NeighbourList> w(ctx.pub(), ctx.neighbours_topic, ctx.durable_qos());
  std::vector<std::uint32_t> nb_ids;
  std::vector<double> nb_weights;
  for (std::size_t v = 0; v < versions.size(); ++v) {
    const auto& [from, g] = versions[v];
    for (int i = 0; i < g.size(); ++i) {
      nb_ids.clear();
      nb_weights.clear();
      for (const auto& nb : g.neighbours(i)) {
        nb_ids.push_back(static_cast<std::uint32_t>(nb.index + 1));
        nb_weights.push_back(nb.weight);
      }
      armada_NeighbourList s{};
      s.header = ctx.header(static_cast<std::int64_t>(from));
      s.id = static_cast<std::uint32_t>(i + 1);
      dds::borrow(s.neighbour_ids, std::span<const std::uint32_t>(nb_ids));
      dds::borrow(s.neighbour_weights, std::span<const double>(nb_weights));
      s.leader_weight = g.leader_weights()[i];
      s.topology_version = static_cast<std::uint32_t>(v + 1);
      s.from_step = from;
      s.version_count = static_cast<std::uint32_t>(versions.size());
      w.write(s);
    }
    ctx.event(armada_EVENT_TOPOLOGY_CHANGED,
              fmt::format("published neighbour lists of {} followers, version {} from step {}", g.size(), v + 1, from), 0,
              static_cast<double>(v + 1), from);
  }
  serve_until_stopped(ctx, [] {});
  return 0;
}

// ---------------------------------------------------------------------------------------
int run_leader(const service_options& o) {
  run_context ctx(o, leader_sender, "leader");
  const auto traj = make_leader(ctx.sc().sim.leader);
  const std::int64_t K = ctx.steps();
  const std::size_t N = follower_count(ctx);
  dds::writer<armada_LeaderState> w(ctx.pub(), ctx.leader_topic, ctx.state_qos());
  // Lockstep pacing: the logger reports the steps it has recorded (RunProgress, every
  // few dozen steps); the leader stays at most `window` steps ahead of that. Reading the
  // torques instead would add a delivery per follower and step.
  run_progress progress(ctx);
  ctx.watch(progress.reader(), "the logger's progress", {}, "logger");
  auto publish = [&](std::int64_t k) {
    const leader_sample L = traj->at(sim_time::at_step(k, ctx.sc().sim.step));
    armada_LeaderState s{};
    s.header = ctx.header(k);
    borrow(s.x_d, L.x);
    borrow(s.xd_dot, L.xd);
    borrow(s.xd_ddot, L.xdd);
    borrow(s.v, L.v);
    w.write(s);
  };
  // Readers: the logger and every follower that reads the leader (with the distributed
  // leader observer, only those with b_i > 0).
  std::size_t readers = 1;
  for (std::size_t i = 1; i <= N; ++i) readers += ctx.reads_leader(static_cast<int>(i)) ? 1 : 0;
  if (!wait_matched(ctx, w, readers, "LeaderState")) return 0;
  // A restart joins where the run is (what the logger recorded last).
  std::int64_t first = 0;
  if (o.restart && ctx.lockstep()) first = std::max<std::int64_t>(0, progress.wait(ctx, 2s));
  // Realtime: everyone paces from a start time one second ahead (announced here), so
  // that every service is waiting, warm, when step 0 comes.
  const auto start_sys = std::chrono::system_clock::now() + 1s;
  const auto start = clock_type::now() + 1s;
  if (o.restart)
    ctx.event(armada_EVENT_INFO, fmt::format("leader restarted: publishing from step {}", first), 0, 0.0,
              static_cast<std::uint64_t>(first));
  else
    ctx.event(armada_EVENT_STARTED, fmt::format("leader started ({} steps, {})", K, to_string(ctx.sc().mode)), 0,
              ctx.lockstep() ? 0.0 : epoch_seconds(start_sys));
  if (ctx.lockstep()) {
    // The leader needs no input, so it only bounds how far ahead it runs. It polls: it
    // is off the critical path, and wake-ups cost the others CPU. While the logger is
    // gone (no progress for the lockstep timeout), it runs at five times real time.
    constexpr std::int64_t window = 128;
    const auto timeout = std::chrono::duration_cast<clock_type::duration>(
        std::chrono::duration<double>(ctx.sc().lockstep_timeout));
    const auto step_wall = std::chrono::duration_cast<clock_type::duration>(
        std::chrono::duration<double>(ctx.sc().sim.step.seconds() / 5));
    for (std::int64_t k = first; k <= K && !ctx.stopping(); ++k) {
      while (!ctx.stopping() && k > progress.recorded() + window) {
        if (progress.since_news() > timeout || ctx.peer_lost("logger")) {
          std::this_thread::sleep_for(step_wall);
          break;
        }
        std::this_thread::sleep_for(1ms);
      }
      publish(k);
    }
  } else {
    pacer p(ctx, o.restart ? announced_start(ctx) : start, 0.0);
    for (std::int64_t k = o.restart ? p.next_tick() : 0; k <= K && !ctx.stopping(); ++k) {
      p.wait(k);
      publish(k);
    }
    p.report(ctx, "leader", 0, 0, "late inputs (none: the leader has no inputs)");
  }
  ctx.event(armada_EVENT_STOPPED, "leader finished its trajectory", 0, 0.0, static_cast<std::uint64_t>(K));
  serve_until_stopped(ctx, [] {});
  return 0;
}

// ---------------------------------------------------------------------------------------
int run_plant(const service_options& o) {
  run_context ctx(o, static_cast<std::uint32_t>(o.id), "plant-" + std::to_string(o.id));
  const follower_setup& f = follower_of(ctx, o.id);
  const planar_arm model(link_lengths(f.arm), ctx.sc().sim.gravity);
  plant p(model, model.theta(f.arm), f.q0, f.qd0);
  const int n = model.dof();
  const std::int64_t K = ctx.steps();
  const auto id = static_cast<std::uint32_t>(o.id);
  arm_workspace ws(model);
  Eigen::MatrixXd J(2, n);
  Eigen::Vector2d x, xdot;
  dds::writer<armada_JointState> wj(ctx.pub(), ctx.joint_topic(o.id), ctx.state_qos());
  dds::writer<armada_EndEffectorState> we(ctx.pub(), ctx.ee_topic(o.id), ctx.state_qos());
  inbox<armada_TorqueCommand> torques(ctx, ctx.torque_topic(o.id), ctx.state_qos(), "torque");
  // Readers of this plant's end effector: the followers that listen to it in any topology
  // version, and the logger.
  const std::size_t ee_readers = 1 + listeners_of(ctx, o.id);
  step_queue<torque_payload> mine;
  bool diverged = false;
  auto drain = [&] {
    torques.drain(queue_torque(mine, id, n));
  };
  auto publish = [&](std::int64_t k) {
    end_effector_state(ws, J, p.q(), p.qd(), x, xdot);
    armada_JointState js{};
    js.header = ctx.header(k);
    js.id = id;
    borrow(js.q, p.q());
    borrow(js.q_dot, p.qd());
    js.diverged = diverged;
    wj.write(js);
    armada_EndEffectorState es{};
    es.header = ctx.header(k);
    es.id = id;
    borrow(es.x, x);
    borrow(es.x_dot, xdot);
    we.write(es);
  };
  auto apply = [&](std::int64_t k, const torque_payload& tau) {
    if (diverged) return;
    if (tau.diverged) {
      diverged = true;  // the controller diverged: the plant stops, as in-process
      return;
    }
    if (!p.step(tau.tau, ctx.sc().sim.step, ctx.sc().sim.substep)) {
      diverged = true;
      ctx.event(armada_EVENT_ERROR, fmt::format("plant {} diverged at t = {} s", id, sim_time::at_step(k + 1, ctx.sc().sim.step).seconds()),
                id, sim_time::at_step(k + 1, ctx.sc().sim.step).seconds(), static_cast<std::uint64_t>(k + 1));
    }
  };
  // Lockstep: step k waits for the torque of step k. If the controller is gone (see
  // lockstep_inputs), the drive switches the torque off (zero torque, like a drive's
  // safe torque off: holding the last torque for seconds would fling the arm) and the
  // plant keeps stepping, at most `window` steps ahead of what the logger recorded.
  lockstep_inputs inputs(ctx);
  const std::size_t torque_in = inputs.add("the torque of follower " + std::to_string(id), "follower-" + std::to_string(id));
  std::optional<run_progress> progress;
  if (ctx.lockstep()) progress.emplace(ctx);
  constexpr std::int64_t window = 64;
  const torque_payload torque_off{small_vector::Zero(n), false};
  std::uint64_t off_steps = 0;
  inline_lockstep lockstep(
      ctx,
      [&](std::int64_t k) {
        drain();
        for (; k < K; ++k) {
          const auto uk = static_cast<std::uint64_t>(k);
          inputs.seen(torque_in, mine.newest_step(), k);
          const torque_payload* tau = mine.at(uk);
          if (!tau) {
            const bool skipped = mine.newest_step() && *mine.newest_step() > uk;
            if (!inputs.lost(torque_in) && !skipped) break;
            if (k > progress->recorded() + window) break;
            tau = &torque_off;
            ++off_steps;
          }
          apply(k, *tau);
          publish(k + 1);
        }
        return k;
      },
      [&](std::int64_t k, clock_type::duration stalled) {
        const auto uk = static_cast<std::uint64_t>(k);
        const bool gave_up = inputs.give_up(k, stalled, [&](std::size_t) {
          return mine.at(uk) == nullptr && !(mine.newest_step() && *mine.newest_step() > uk);
        });
        return gave_up || inputs.lost(torque_in);
      });
  ctx.watch(torques.reader(), "torque of follower " + std::to_string(id),
            ctx.lockstep() ? lockstep.trigger() : dds::status_listener::data_handler{}, "follower-" + std::to_string(id));
  if (!wait_matched(ctx, wj, 2, "JointState") || !wait_matched(ctx, we, ee_readers, "EndEffectorState")) return 0;
  // A restart begins again from the initial state (a reset), at the step the run is at.
  std::int64_t first = 0;
  if (o.restart && ctx.lockstep()) {
    first = std::min<std::int64_t>(K - 1, std::max<std::int64_t>(0, progress->wait(ctx, 2s)));
    ctx.event(armada_EVENT_RESET, fmt::format("plant {} restarted: reset to its initial state at step {}", id, first), id,
              sim_time::at_step(first, ctx.sc().sim.step).seconds(), static_cast<std::uint64_t>(first));
  }
  ctx.event(armada_EVENT_STARTED, fmt::format("plant {} started ({} joints)", id, n), id);
  if (ctx.lockstep()) {
    publish(first);
    lockstep.run(first, K - 1, [&] { return fmt::format("the torque of follower {}", id); });
    if (off_steps > 0)
      ctx.event(armada_EVENT_WARNING, fmt::format("plant {} ran {} steps with the torque off (no controller)", id, off_steps), id,
                static_cast<double>(off_steps));
  } else {
    pacer pc(ctx, announced_start(ctx), 0.0);
    torque_payload hold{small_vector::Zero(n), false};
    std::int64_t stale = 0;
    const std::int64_t k0 = o.restart ? std::min(K, pc.next_tick()) : 0;
    pc.wait(k0);
    publish(k0);
    if (o.restart)
      ctx.event(armada_EVENT_RESET, fmt::format("plant {} restarted: reset to its initial state at step {}", id, k0), id,
                sim_time::at_step(k0, ctx.sc().sim.step).seconds(), static_cast<std::uint64_t>(k0));
    for (std::int64_t k = k0; k < K && !ctx.stopping(); ++k) {
      pc.wait(k + 1);
      drain();
      // The torque of step k should be here; if it is late, the last one is held.
      if (const torque_payload* tau = mine.at_or_before(static_cast<std::uint64_t>(k))) {
        stale += mine.newest_step() == static_cast<std::uint64_t>(k) ? 0 : 1;
        hold = *tau;
      } else {
        ++stale;
      }
      apply(k, hold);
      publish(k + 1);
    }
    pc.report(ctx, fmt::format("plant-{}", id), id, static_cast<std::uint64_t>(stale), "steps with a late torque");
  }
  ctx.event(armada_EVENT_STOPPED, fmt::format("plant {} finished", id), id, 0.0, static_cast<std::uint64_t>(K));
  serve_until_stopped(ctx, drain);
  return 0;
}

// ---------------------------------------------------------------------------------------
int run_follower(const service_options& o) {
  run_context ctx(o, static_cast<std::uint32_t>(o.id), "follower-" + std::to_string(o.id));
  const follower_setup& f = follower_of(ctx, o.id);
  const planar_arm model(link_lengths(f.arm), ctx.sc().sim.gravity);
  adaptive_controller ctrl(model, f.controller, f.theta_hat0);
  const int n = model.dof();
  const std::int64_t K = ctx.steps();
  const std::size_t N = follower_count(ctx);
  const auto id = static_cast<std::uint32_t>(o.id);

  inbox<armada_JointState> joints(ctx, ctx.joint_topic(o.id), ctx.state_qos(), "joint");
  // With the distributed leader observer a follower with b_i = 0 (in every topology
  // version) never subscribes to the leader: it estimates it from its neighbours.
  std::optional<inbox<armada_LeaderState>> leaders;
  if (ctx.reads_leader(o.id)) leaders.emplace(ctx, ctx.leader_topic, ctx.state_qos(), "leader", 256);
  inbox<armada_NeighbourList> lists(ctx, ctx.neighbours_topic, ctx.durable_qos(), "neighbours", 16);
  std::map<std::uint32_t, std::unique_ptr<inbox<armada_EndEffectorState>>> ees;  // one per neighbour, made on demand
  std::map<std::uint32_t, std::unique_ptr<inbox<armada_LeaderState>>> ests;      // the neighbours' leader estimates
  dds::writer<armada_TorqueCommand> wt(ctx.pub(), ctx.torque_topic(o.id), ctx.state_qos());
  dds::writer<armada_ControllerDiagnostics> wd(ctx.pub(), ctx.diagnostics_topic(o.id), ctx.state_qos());
  // The observer (simulator.cpp, "Observer" blocks): v_i(k) is published for step k once
  // step k - 1 is done (v_i(0) before the first step); step k uses the own estimate and
  // the neighbours' v_j(k), then computes v_i(k + 1) with the leader's v(k) if b_i > 0.
  std::optional<leader_observer> obs;
  std::optional<dds::writer<armada_LeaderState>> west;
  std::size_t est_readers = 1;  // the logger, and the followers that listen to this one
  if (ctx.observer()) {
    const exosystem exo = *make_leader(ctx.sc().sim.leader)->exosystem();
    observer_gains g = *f.observer;
    if (g.start_at_own_position) {
      arm_workspace ws0(model);
      Eigen::MatrixXd J0(2, n);
      Eigen::Vector2d x0, xd0;
      end_effector_state(ws0, J0, f.q0, f.qd0, x0, xd0);
      g.initial = least_norm_state(exo, x0);
    }
    obs.emplace(exo, g, ctx.sc().sim.step);
    west.emplace(ctx.pub(), ctx.estimate_topic(o.id), ctx.state_qos());
    est_readers += listeners_of(ctx, o.id);
  }
  auto publish_estimate = [&](std::int64_t k) {
    const leader_sample e = obs->estimate();
    armada_LeaderState s{};
    s.header = ctx.header(k);
    borrow(s.x_d, e.x);
    borrow(s.xd_dot, e.xd);
    borrow(s.xd_ddot, e.xdd);
    borrow(s.v, obs->state());
    west->write(s);
  };

  struct list_version {
    std::uint64_t from_step;
    std::vector<neighbour> nbs;  // 0-based indices
    double b;
  };
  std::map<std::uint32_t, list_version> versions;  // by topology version
  std::uint32_t version_count = 0;
  step_queue<joint_payload> own;
  std::vector<step_queue<ee_payload>> from(N);
  std::vector<step_queue<leader_sample>> est_from(N);
  step_queue<leader_sample> leader_q;

  auto drain = [&] {
    lists.drain([&](const armada_NeighbourList& s) -> std::optional<reject> {
      if (s.header.sender_id != topology_sender) return reject::unknown_sender;
      if (s.id != id) return std::nullopt;
      list_version v{s.from_step, {}, s.leader_weight};
      const auto ids = dds::view(s.neighbour_ids);
      const auto weights = dds::view(s.neighbour_weights);
      if (ids.size() != weights.size()) return reject::wrong_dimension;
      for (std::size_t m = 0; m < ids.size(); ++m) {
        if (ids[m] < 1 || ids[m] > N || ids[m] == id) return reject::unknown_sender;
        if (!(weights[m] >= 0) || !std::isfinite(weights[m])) return reject::not_finite;
        v.nbs.push_back({static_cast<int>(ids[m]) - 1, weights[m]});
      }
      if (!(s.leader_weight >= 0) || !std::isfinite(s.leader_weight)) return reject::not_finite;
      version_count = std::max(version_count, s.version_count);
      for (const neighbour& nb : v.nbs) {
        const auto j = static_cast<std::uint32_t>(nb.index + 1);
        if (!ees.count(j))
          ees.emplace(j, std::make_unique<inbox<armada_EndEffectorState>>(ctx, ctx.ee_topic(static_cast<int>(j)), ctx.state_qos(),
                                                                           "end_effector", 256));
        if (obs && !ests.count(j))
          ests.emplace(j, std::make_unique<inbox<armada_LeaderState>>(ctx, ctx.estimate_topic(static_cast<int>(j)), ctx.state_qos(),
                                                                      "leader estimate", 256));
      }
      if (versions.emplace(s.topology_version, std::move(v)).second)
        spdlog::info("neighbour list version {} (from step {})", s.topology_version, s.from_step);
      return std::nullopt;
    });
    joints.drain(queue_joint(own, id, n));
    for (auto& [j, in] : ees) in->drain(queue_ee(from[j - 1], j));
    for (auto& [j, in] : ests) in->drain(queue_leader(est_from[j - 1], j));
    if (leaders) leaders->drain(queue_leader(leader_q));
  };
  auto list_at = [&](std::uint64_t k) -> const list_version* {
    const list_version* best = nullptr;
    for (const auto& [ver, v] : versions)
      if (v.from_step <= k) best = &v;
    return best;
  };

  std::vector<neighbour_state> inbox_states;
  // Faults (scenario `faults`) are applied here, on the receiving side of each link, in
  // simulated time: the same model and random streams as `armada simulate`.
  // In lockstep they are also what keeps the steps going when an input stops coming (a
  // crashed peer, see lockstep_inputs): its term is missing, under the follower's
  // missing-data policy. Without faults the links pass every sample through unchanged.
  std::optional<follower_links> links;
  const bool faulty = ctx.sc().sim.faults.any();
  if (faulty || ctx.lockstep()) links.emplace(static_cast<int>(id), ctx.sc().sim.faults, f.missing, ctx.sc().sim.step);
  lockstep_inputs inputs(ctx);
  const std::size_t own_in = inputs.add("the joint state of plant " + std::to_string(id), "plant-" + std::to_string(id));
  const std::size_t leader_in = inputs.add("the leader state", "leader");
  std::vector<std::size_t> nb_in(N + 1, 0), est_in(N + 1, 0);  // by 1-based neighbour id
  for (std::size_t j = 1; j <= N; ++j)
    if (j != id) {
      nb_in[j] = inputs.add("the end effector of plant " + std::to_string(j), "plant-" + std::to_string(j));
      if (obs) est_in[j] = inputs.add("the leader estimate of follower " + std::to_string(j), "follower-" + std::to_string(j));
    }
  std::vector<neighbour_estimate> est_inbox;
  std::vector<std::optional<exo_vector>> last_est(N + 1);  // a lost neighbour's estimate is held
  std::vector<bool> nb_present;
  std::vector<std::int64_t> offered(N + 1, -1);  // last step offered per link (0: the leader)
  // Every sample the fault model delayed or dropped, published in batches for the
  // recording (next to the data it concerns).
  struct fault_logger {
    run_context* ctx;
    std::uint32_t id;
    bool on;
    std::optional<dds::writer<armada_LinkFaultLog>> w;
    std::vector<std::uint64_t> steps;
    std::vector<std::uint32_t> from;
    std::vector<std::int32_t> delay;
    void note(std::int64_t s, std::uint32_t j, const follower_links::outcome& o) {
      if (!on || (o.delay_steps && *o.delay_steps == 0)) return;
      steps.push_back(static_cast<std::uint64_t>(s));
      from.push_back(j);
      delay.push_back(o.delay_steps ? static_cast<std::int32_t>(*o.delay_steps) : (o.cut ? -2 : -1));
      if (steps.size() >= 8192) flush(s);
    }
    void flush(std::int64_t k) {
      if (!on || steps.empty()) return;
      armada_LinkFaultLog b{};
      b.header = ctx->header(k);
      b.id = id;
      dds::borrow(b.sent_step, std::span<const std::uint64_t>(steps));
      dds::borrow(b.from_id, std::span<const std::uint32_t>(from));
      dds::borrow(b.delay_steps, std::span<const std::int32_t>(delay));
      w->write(b);
      steps.clear();
      from.clear();
      delay.clear();
    }
  } fault_log{&ctx, id, faulty, {}, {}, {}, {}};
  if (faulty) fault_log.w.emplace(ctx.pub(), ctx.fault_log_topic, run_context::fault_log_qos());
  bool diverged = false;
  const std::int64_t sample_every = ctx.sc().output.sample_period / ctx.sc().sim.step;
  auto publish = [&](std::int64_t k, const controller_output& out) {
    if (k % 100 == 99) fault_log.flush(k);
    armada_TorqueCommand tc{};
    tc.header = ctx.header(k);
    tc.id = id;
    borrow(tc.tau, out.tau);
    tc.diverged = diverged;
    wt.write(tc);
    // Diagnostics at the output sample period (and the last step): they are for plots.
    // The logger's statistics recompute sigma_min(J) from the joint state.
    if (k % sample_every != 0 && k != K) return;
    armada_ControllerDiagnostics d{};
    d.header = ctx.header(k);
    d.id = id;
    borrow(d.theta_hat, ctrl.theta_hat());
    d.s_norm = out.s.norm();
    borrow(d.e, out.e);
    d.sigma_min_J = out.sigma_min;
    d.subtask_error_norm = out.subtask_error;
    d.singular = out.singular;
    wd.write(d);
  };
  // In lockstep an input without its sample of step k is waited for, unless it counts as
  // lost or its sender is already past step k (it restarted there: one writer per
  // stream, reliable and in order, so step k will never come).
  auto may_skip = [&](std::size_t input, const auto& q, std::uint64_t uk) {
    return inputs.lost(input) || (q.newest_step() && *q.newest_step() > uk);
  };
  // One exchange step with inputs for step k; returns false if it waits for an input.
  auto step = [&](std::int64_t k, bool exact) -> bool {
    const auto uk = static_cast<std::uint64_t>(k);
    const joint_payload* js = exact ? own.at(uk) : own.latest();
    if (!js) return false;
    const list_version* lv = list_at(uk);
    if (!lv) return false;
    // The leader: always, or with the observer only where b_i > 0 (for its update).
    const leader_sample* L = leaders ? (exact ? leader_q.at(uk) : leader_q.latest()) : nullptr;
    if (!L && (!obs || lv->b > 0) && !(exact && may_skip(leader_in, leader_q, uk))) return false;
    if (obs) {
      est_inbox.clear();
      for (const neighbour& nb : lv->nbs) {
        const auto j = static_cast<std::size_t>(nb.index + 1);
        auto& q = est_from[j - 1];
        const leader_sample* e = exact ? q.at(uk) : q.latest();
        if (!e && !(exact && may_skip(est_in[j], q, uk))) return false;
        if (e) last_est[j] = e->v;
        if (last_est[j]) est_inbox.push_back({nb.weight, *last_est[j]});
      }
    }
    // The observer's end of step k: v_i(k + 1), published for step k + 1.
    const auto observe = [&] {
      if (!obs || k >= K) return;
      obs->advance(est_inbox, L && lv->b > 0 ? &L->v : nullptr, L ? lv->b : 0.0);
      publish_estimate(k + 1);
    };
    if (diverged || js->diverged) {
      diverged = true;
      publish(k, ctrl.last());  // frozen: the last output, as in-process
      observe();                // the observer goes on serving the neighbours
      return true;
    }
    inbox_states.clear();
    nb_present.clear();
    for (const neighbour& nb : lv->nbs) {
      auto& q = from[static_cast<std::size_t>(nb.index)];
      const ee_payload* e = exact ? q.at(uk) : q.latest();
      if (!e && !(exact && may_skip(nb_in[static_cast<std::size_t>(nb.index + 1)], q, uk))) return false;
      inbox_states.push_back(e ? neighbour_state{nb.weight, e->x, e->xd} : neighbour_state{nb.weight, {}, {}});
      nb_present.push_back(e != nullptr);
    }
    leader_sample L_used = L ? *L : leader_sample{};
    double b = lv->b;
    if (links) {
      // Offer each link's new sample (every step's in lockstep), then take what arrived.
      const auto offer_step = [&](std::size_t link, std::optional<std::uint64_t> s) -> std::optional<std::int64_t> {
        const auto st = static_cast<std::int64_t>(exact ? uk : s.value_or(0));
        if (st <= offered[link]) return std::nullopt;
        offered[link] = st;
        return st;
      };
      if (L)
        if (auto s = offer_step(0, leader_q.newest_step())) fault_log.note(*s, 0, links->offer_leader(*s, *L));
      for (std::size_t m = 0; m < lv->nbs.size(); ++m) {
        if (!nb_present[m]) continue;
        const int j = lv->nbs[m].index + 1;
        if (auto s = offer_step(static_cast<std::size_t>(j), from[static_cast<std::size_t>(j - 1)].newest_step()))
          fault_log.note(*s, static_cast<std::uint32_t>(j), links->offer_neighbour(j, *s, inbox_states[m].x, inbox_states[m].xd));
      }
      const auto in = links->inputs(k, lv->nbs, inbox_states);
      L_used = in.sample;
      if (!in.present) b = 0.0;
    }
    // With the observer the law gets the follower's own estimate, never the leader's.
    if (obs) L_used = obs->estimate();
    const controller_output& out = ctrl.compute({js->q, js->qd, inbox_states, L_used, b});
    if (!out.tau.allFinite() || !out.theta_hat_dot.allFinite()) {
      diverged = true;
      ctx.event(armada_EVENT_ERROR, fmt::format("follower {} diverged at t = {} s", id, sim_time::at_step(k, ctx.sc().sim.step).seconds()),
                id, sim_time::at_step(k, ctx.sc().sim.step).seconds(), uk);
      publish(k, out);
      observe();
      return true;
    }
    publish(k, out);
    ctrl.adapt(ctx.sc().sim.step);
    observe();
    return true;
  };

  // The neighbour list comes from the topology service (durable), never from the scenario.
  {
    waiter wl(ctx);
    wl.add(lists.reader());
    auto since = clock_type::now();
    auto have_all = [&] { return list_at(0) && versions.size() >= version_count; };
    while (!ctx.stopping() && !have_all()) {
      drain();
      if (have_all()) break;
      if (clock_type::now() - since > 5s) {
        spdlog::info("waiting for the neighbour list from the topology service");
        since = clock_type::now();
      }
      wl.wait(100ms);
    }
  }
  std::optional<run_progress> progress;
  if (ctx.lockstep()) progress.emplace(ctx);
  constexpr std::int64_t window = 64;
  // Lockstep inputs that may stop coming: the own plant, the leader, the neighbours of
  // the current list.
  auto for_each_input = [&](std::int64_t k, auto&& fn) {
    const auto uk = static_cast<std::uint64_t>(k);
    fn(own_in, own, uk);
    const list_version* lv = list_at(uk);
    if (leaders && (!obs || (lv && lv->b > 0))) fn(leader_in, leader_q, uk);
    if (lv)
      for (const neighbour& nb : lv->nbs) {
        fn(nb_in[static_cast<std::size_t>(nb.index + 1)], from[static_cast<std::size_t>(nb.index)], uk);
        if (obs) fn(est_in[static_cast<std::size_t>(nb.index + 1)], est_from[static_cast<std::size_t>(nb.index)], uk);
      }
  };
  inline_lockstep lockstep(
      ctx,
      [&](std::int64_t k) {
        drain();
        while (k <= K) {
          for_each_input(k, [&](std::size_t i, const auto& q, std::uint64_t) { inputs.seen(i, q.newest_step(), k); });
          if (!own.at(static_cast<std::uint64_t>(k)) && own.oldest_step() && static_cast<std::int64_t>(*own.oldest_step()) > k) {
            // The plant went on without this controller (or restarted): join it there.
            const auto to = static_cast<std::int64_t>(*own.oldest_step());
            ctx.event(armada_EVENT_INFO, fmt::format("follower {}: its plant is at step {}; going on from there (was at {})", id, to, k),
                      id, static_cast<double>(to - k), static_cast<std::uint64_t>(to), "plant-" + std::to_string(id));
            k = to;
            continue;
          }
          // An input is lost: nothing holds this follower back any more, so it stays
          // within `window` steps of what the logger recorded (the run's pace).
          if (inputs.any_lost() && k > progress->recorded() + window) break;
          if (!step(k, true)) break;
          ++k;
        }
        return k;
      },
      [&](std::int64_t k, clock_type::duration stalled) {
        std::vector<bool> missing(N + 2, false);
        for_each_input(k, [&](std::size_t i, auto& q, std::uint64_t uk) {
          missing[i] = q.at(uk) == nullptr && !(q.newest_step() && *q.newest_step() > uk);
        });
        const bool gave_up = inputs.give_up(k, stalled, [&](std::size_t i) { return missing[i]; });
        return gave_up || inputs.any_lost();
      });
  const auto trigger = ctx.lockstep() ? lockstep.trigger() : dds::status_listener::data_handler{};
  ctx.watch(joints.reader(), "joint state of plant " + std::to_string(id), trigger, "plant-" + std::to_string(id));
  if (leaders) ctx.watch(leaders->reader(), "leader state", trigger, "leader");
  for (auto& [j, in] : ees) ctx.watch(in->reader(), "end effector of " + std::to_string(j), trigger, "plant-" + std::to_string(j));
  for (auto& [j, in] : ests)
    ctx.watch(in->reader(), "leader estimate of " + std::to_string(j), trigger, "follower-" + std::to_string(j));
  ctx.watch(lists.reader(), "neighbour lists", {}, "topology");
  // Readers: the plant and the logger.
  if (!wait_matched(ctx, wt, 2, "TorqueCommand") || !wait_matched(ctx, wd, 1, "ControllerDiagnostics")) return 0;
  if (fault_log.w && !wait_matched(ctx, *fault_log.w, 1, "LinkFaultLog")) return 0;
  if (west && !wait_matched(ctx, *west, est_readers, "LeaderEstimate")) return 0;
  ctx.event(armada_EVENT_STARTED, fmt::format("follower {} started ({} neighbours, b = {})", id, list_at(0)->nbs.size(), list_at(0)->b), id);
  if (ctx.lockstep()) {
    std::int64_t first = 0;
    if (o.restart) {
      // Join where the run is: the first step at which every input has data. Old steps
      // of the leader and the neighbours went by before this process subscribed.
      first = first_step_with_data(
          ctx, std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(ctx.sc().lockstep_timeout)), first,
          drain, [&](auto&& fn) { for_each_input(0, [&](std::size_t, const auto& q, std::uint64_t) { fn(q); }); });
      ctx.event(armada_EVENT_INFO, fmt::format("follower {} restarted: resuming from step {} with its initial estimate", id, first), id,
                0.0, static_cast<std::uint64_t>(first));
    }
    if (obs) publish_estimate(first);  // v_i(first): the initial estimate
    lockstep.run(first, K, [&] { return fmt::format("inputs of follower {}", id); });
  } else {
    pacer pc(ctx, announced_start(ctx), 0.5);
    std::int64_t missed = 0;
    if (obs) publish_estimate(0);
    for (std::int64_t k = o.restart ? pc.next_tick() : 0; k <= K && !ctx.stopping(); ++k) {
      pc.wait(k);
      drain();
      if (!step(k, false)) ++missed;
    }
    pc.report(ctx, fmt::format("follower-{}", id), id, static_cast<std::uint64_t>(missed), "steps without inputs");
  }
  fault_log.flush(K);
  std::optional<dds::writer<armada_LinkStats>> link_writer;
  if (links && faulty) {
    // What the fault model did on each incoming link, for the run's summary (durable: the
    // logger may read it after its last step).
    link_writer.emplace(ctx.pub(), ctx.link_stats_topic, run_context::timing_qos().keep_last(32).durable_depth(32));
    std::uint64_t dropped = 0;
    for (const auto& [name, st] : links->stats()) {
      armada_LinkStats s{};
      s.header = ctx.header(K);
      s.id = id;
      std::snprintf(s.link, sizeof s.link, "%s", name.c_str());
      s.sent = st.sent;
      s.dropped = st.dropped;
      s.cut = st.cut;
      s.delay_steps_total = st.delay_steps_total;
      s.delay_steps_max = st.delay_steps_max;
      s.missing_steps = st.missing_steps;
      link_writer->write(s);
      dropped += st.dropped;
    }
    ctx.event(armada_EVENT_FAULT_INJECTED, fmt::format("follower {}: the fault model dropped {} samples on its links", id, dropped),
              id, static_cast<double>(dropped), static_cast<std::uint64_t>(K));
  }
  const std::uint64_t from_leader = leaders ? leaders->received() : 0;
  ctx.event(armada_EVENT_STOPPED,
            fmt::format("follower {} finished; it received {} leader samples{}", id, from_leader,
                        leaders ? "" : " (no leader subscription: it estimates the leader from its neighbours)"),
            id, static_cast<double>(from_leader), static_cast<std::uint64_t>(K));
  serve_until_stopped(ctx, drain);  // (also keeps the durable link-stats writer alive)
  return 0;
}

// ---------------------------------------------------------------------------------------
int run_logger(const service_options& o) {
  run_context ctx(o, logger_sender, "logger");
  if (o.out_dir.empty()) throw input_error("the logger needs --out DIR");
  std::filesystem::create_directories(o.out_dir);
  const std::filesystem::path dir(o.out_dir);
  const scenario& sc = ctx.sc();
  const std::int64_t K = ctx.steps();
  const std::size_t N = follower_count(ctx);
  std::vector<int> dof;
  for (const auto& f : sc.sim.followers) dof.push_back(static_cast<int>(f.arm.links.size()));

  // Per robot: its four streams. Queues hold samples until their step is complete.
  struct robot {
    std::unique_ptr<inbox<armada_JointState>> joint;
    std::unique_ptr<inbox<armada_EndEffectorState>> ee;
    std::unique_ptr<inbox<armada_TorqueCommand>> torque;
    std::unique_ptr<inbox<armada_ControllerDiagnostics>> diag;
    std::unique_ptr<inbox<armada_LeaderState>> estimate;  // with the leader observer
    step_queue<joint_payload> jq;
    step_queue<ee_payload> eq;
    step_queue<torque_payload> tq;
    std::optional<sim_time> diverged;
    std::unique_ptr<planar_arm> model;  // for sigma_min(J) of the recorded joint states
    std::unique_ptr<arm_workspace> ws;
    Eigen::MatrixXd J;
  };
  constexpr std::size_t batch = 512;
  // The logger keeps every sample in both modes (history is not part of QoS matching).
  const dds::qos all = dds::qos(ctx.state_qos()).keep_all();
  inbox<armada_LeaderState> leaders(ctx, ctx.leader_topic, all, "leader", batch);
  inbox<armada_ServiceEvent> events(ctx, ctx.events_topic, dds::qos().reliable().keep_all().transient_local(), "events", 64,
                                    false);
  step_queue<leader_sample> lq;
  // Paced services report their loop timing once, at their end (realtime).
  inbox<armada_LoopTiming> timings(ctx, ctx.timing_topic, run_context::timing_qos().keep_all(), "timing", 64, false);
  std::map<std::string, loop_timing> timing_by_service;  // plant i and follower i share sender id i
  auto drain_timing = [&] {
    timings.drain([&](const armada_LoopTiming& t) -> std::optional<reject> {
      if (t.id != t.header.sender_id) return reject::unknown_sender;
      timing_by_service[t.service] = {t.service, t.ticks, t.lateness_p50_us, t.lateness_p99_us, t.lateness_max_us, t.late_inputs,
                                t.deadline_missed};
      return std::nullopt;
    });
  };
  inbox<armada_LinkStats> link_inbox(ctx, ctx.link_stats_topic, run_context::timing_qos().keep_all(), "link stats", 64, false);
  inbox<armada_LinkFaultLog> fault_logs(ctx, ctx.fault_log_topic, run_context::fault_log_qos(), "fault log", 16, false);
  std::map<std::string, link_stats> link_by_name;
  std::set<std::uint32_t> link_reporters;  // followers whose link stats arrived
  auto drain_links = [&] {
    link_inbox.drain([&](const armada_LinkStats& s) -> std::optional<reject> {
      link_stats st;
      st.sent = s.sent;
      st.dropped = s.dropped;
      st.cut = s.cut;
      st.delay_steps_total = s.delay_steps_total;
      st.delay_steps_max = s.delay_steps_max;
      st.missing_steps = s.missing_steps;
      link_by_name[s.link] = st;
      link_reporters.insert(s.id);
      return std::nullopt;
    });
  };
  std::vector<robot> robots(N);
  for (std::size_t i = 0; i < N; ++i) {
    const int id = static_cast<int>(i + 1);
    robots[i].joint = std::make_unique<inbox<armada_JointState>>(ctx, ctx.joint_topic(id), all, "joint", batch);
    robots[i].ee = std::make_unique<inbox<armada_EndEffectorState>>(ctx, ctx.ee_topic(id), all, "end_effector", batch);
    robots[i].torque = std::make_unique<inbox<armada_TorqueCommand>>(ctx, ctx.torque_topic(id), all, "torque", batch);
    robots[i].diag = std::make_unique<inbox<armada_ControllerDiagnostics>>(ctx, ctx.diagnostics_topic(id), all, "diagnostics", batch);
    if (ctx.observer())
      robots[i].estimate = std::make_unique<inbox<armada_LeaderState>>(ctx, ctx.estimate_topic(id), all, "leader estimate", batch);
    robots[i].model = std::make_unique<planar_arm>(link_lengths(sc.sim.followers[i].arm), sc.sim.gravity);
    robots[i].ws = std::make_unique<arm_workspace>(*robots[i].model);
    robots[i].J.setZero(2, dof[i]);
  }
  // Everything of the run goes into run.mcap, as it travelled: the state streams, the
  // neighbour lists, the events and the loop timing.
  // A restarted logger keeps what its previous run recorded: the files move aside
  // (run.mcap -> run.before-restart-1.mcap, ...) and stay readable (a killed logger's
  // MCAP file is readable up to its last chunk).
  std::vector<std::string> previous_files;
  if (o.restart) {
    for (const char* name : {"run.mcap", "trajectory.csv", "summary.json"}) {
      const std::filesystem::path from = dir / name;
      if (!std::filesystem::exists(from)) continue;
      for (int n = 1;; ++n) {
        const std::filesystem::path to = dir / (from.stem().string() + ".before-restart-" + std::to_string(n) + from.extension().string());
        if (std::filesystem::exists(to)) continue;
        std::filesystem::rename(from, to);
        previous_files.push_back(to.filename().string());
        break;
      }
    }
  }
  std::optional<run_recording> mcap;
  if (o.record) mcap.emplace(dir / "run.mcap", ctx);
  inbox<armada_NeighbourList> lists(ctx, ctx.neighbours_topic, ctx.durable_qos(), "neighbours", 64, false);
  auto tap = [&mcap]<class T>(inbox<T>& in, const std::string& topic, bool stepped) {
    if (!mcap) return;
    const std::uint16_t ch = mcap->channel<T>(topic, stepped);
    in.record_to([&mcap, ch](const T& s, std::span<const std::byte> cdr) { mcap->record(ch, s.header, cdr); });
  };
  tap(leaders, "LeaderState", true);
  tap(lists, "NeighbourList", false);
  tap(events, "ServiceEvent", false);
  tap(timings, "LoopTiming", false);
  tap(link_inbox, "LinkStats", false);
  tap(fault_logs, "LinkFaultLog", false);
  for (std::size_t i = 0; i < N; ++i) {
    const std::string n = "_" + std::to_string(i + 1);
    tap(*robots[i].joint, "JointState" + n, true);
    tap(*robots[i].ee, "EndEffectorState" + n, true);
    tap(*robots[i].torque, "TorqueCommand" + n, true);
    tap(*robots[i].diag, "ControllerDiagnostics" + n, false);
    if (robots[i].estimate) tap(*robots[i].estimate, "LeaderEstimate" + n, true);
  }
  struct logged_event {
    armada_ServiceEventKind kind;
    std::string service, peer;
    double wall, value;
    std::string text;
  };
  std::vector<logged_event> crash_log;  // every event, for the crashes section
  auto drain = [&] {
    lists.drain([](const armada_NeighbourList&) -> std::optional<reject> { return std::nullopt; });
    drain_timing();
    drain_links();
    fault_logs.drain([](const armada_LinkFaultLog&) -> std::optional<reject> { return std::nullopt; });
    leaders.drain(queue_leader(lq));
    for (std::size_t i = 0; i < N; ++i) {
      robot& r = robots[i];
      const auto id = static_cast<std::uint32_t>(i + 1);
      r.joint->drain(queue_joint(r.jq, id, dof[i]));
      r.ee->drain(queue_ee(r.eq, id));
      r.torque->drain(queue_torque(r.tq, id, dof[i]));
      if (r.estimate) r.estimate->drain([&](const armada_LeaderState& s) { return check_leader(s, id); });
      // Checked and counted; the statistics recompute sigma_min from the joint state.
      r.diag->drain([&](const armada_ControllerDiagnostics& s) -> std::optional<reject> {
        return s.id != id || s.header.sender_id != id ? std::optional<reject>(reject::unknown_sender) : std::nullopt;
      });
    }
    events.drain([&](const armada_ServiceEvent& s) -> std::optional<reject> {
      if (s.header.sender_id != logger_sender) spdlog::info("event from {}: {}", s.header.sender_id, s.text);
      crash_log.push_back({s.kind, s.service, s.peer, s.wall_time, s.value, s.text});
      return std::nullopt;
    });
  };

  ctx.watch(leaders.reader(), "leader state", {}, "leader");
  ctx.watch(lists.reader(), "neighbour lists", {}, "topology");
  // Lockstep inputs of the logger (see lockstep_inputs): 0 the leader, then per robot its
  // joint state, end effector and torque.
  lockstep_inputs inputs(ctx);
  inputs.add("the leader state", "leader");
  for (std::size_t i = 0; i < N; ++i) {
    const std::string n = std::to_string(i + 1);
    ctx.watch(robots[i].joint->reader(), "joint state " + n, {}, "plant-" + n);
    ctx.watch(robots[i].ee->reader(), "end effector " + n, {}, "plant-" + n);
    ctx.watch(robots[i].torque->reader(), "torque " + n, {}, "follower-" + n);
    inputs.add("the joint state of plant " + n, "plant-" + n);
    inputs.add("the end effector of plant " + n, "plant-" + n);
    inputs.add("the torque of follower " + n, "follower-" + n, "plant-" + n);
  }
  run_recorder rec(sc, (dir / "trajectory.csv").string());
  std::vector<step_record> records(N);
  const bool lockstep = ctx.lockstep();
  std::vector<torque_payload> no_torque;
  for (int n : dof) no_torque.push_back({small_vector::Zero(n), false});
  ctx.event(armada_EVENT_STARTED, fmt::format("logger started, writing to {}", dir.string()));
  stall_reporter stall(ctx);
  std::optional<clock_type::time_point> t0;
  auto last_progress = clock_type::now();
  std::int64_t k = 0;
  // Records every step once all its samples are in, in step order. The logger is off
  // the critical path, so it polls in batches rather than waking for every sample.
  // Lockstep: step k is recorded once every stream delivered its sample of step k.
  // Realtime: streams are sampled, not lossless (KEEP_LAST writers; an overloaded host
  // drops packets that are then never repaired), so once step k has waited `patience`,
  // it is recorded with the newest samples up to step k and counted as incomplete.
  const auto patience = std::chrono::duration_cast<clock_type::duration>(
      std::chrono::duration<double>(std::max(0.2, 100 * sc.sim.step.seconds() / sc.realtime_factor)));
  std::optional<clock_type::time_point> waiting_since;
  std::int64_t incomplete = 0;
  // The value recorded for a stream at a step: its sample of the step, or the newest
  // before it (realtime after `patience`; lockstep when the stream counts as lost).
  std::optional<leader_sample> last_leader;
  std::vector<std::optional<joint_payload>> last_joint(N);
  std::vector<std::optional<ee_payload>> last_ee(N);
  std::vector<std::optional<torque_payload>> last_torque(N);
  // Calls fn(input index, queue, last value) for every stream.
  auto for_each_stream = [&](auto&& fn) {
    fn(std::size_t{0}, lq, last_leader);
    for (std::size_t i = 0; i < N; ++i) {
      fn(1 + 3 * i, robots[i].jq, last_joint[i]);
      fn(2 + 3 * i, robots[i].eq, last_ee[i]);
      fn(3 + 3 * i, robots[i].tq, last_torque[i]);
    }
  };
  auto record_ready_steps = [&] {
    bool any = false;
    for (; k <= K; ++k) {
      const auto uk = static_cast<std::uint64_t>(k);
      bool complete = true, present = true;
      // Realtime: a stream whose writer DDS reports dead is not waited for (else every
      // step of a crashed service's downtime would wait `patience`).
      if (!lockstep) inputs.give_up(k, clock_type::duration::zero(), [](std::size_t) { return true; });
      for_each_stream([&](std::size_t in, auto& q, auto& last) {
        inputs.seen(in, q.newest_step(), k);
        const auto* v = q.at_or_before(uk);
        const bool exact = v && q.oldest_step() == uk;
        if (exact || (!lockstep && v && !inputs.lost(in))) {
          if (!exact) complete = false;
        } else if (inputs.lost(in) || (lockstep && q.newest_step() && *q.newest_step() > uk)) {
          // counts as lost, or its sender restarted past this step: recorded as held
        } else {
          complete = false;
        }
        // A follower without inputs at a step published nothing; its plant held the
        // last torque (or none), which is what is recorded.
        if (!v && !last && (in == 0 || in % 3 != 0)) present = false;  // torques (in % 3 == 0) may be missing
      });
      if (!complete) {
        if (lockstep || !present) return any;
        if (!waiting_since) waiting_since = clock_type::now();
        if (clock_type::now() - *waiting_since < patience) return any;
        ++incomplete;
      }
      if (!present) return any;
      waiting_since.reset();
      for_each_stream([&](std::size_t, auto& q, auto& last) {
        if (const auto* v = q.at_or_before(uk)) last = *v;
      });
      const sim_time tk = sim_time::at_step(k, sc.sim.step);
      for (std::size_t i = 0; i < N; ++i) {
        robot& r = robots[i];
        const joint_payload* j = &*last_joint[i];
        const ee_payload* e = &*last_ee[i];
        const torque_payload* t = last_torque[i] ? &*last_torque[i] : &no_torque[i];
        if (!r.diverged && (j->diverged || t->diverged)) r.diverged = tk;
        step_record& rr = records[i];
        rr.id = static_cast<int>(i + 1);
        rr.x = e->x;
        rr.n = dof[i];
        rr.q = j->q.data();
        rr.qd = j->qd.data();
        rr.tau = t->tau.data();
        // sigma_min(J(q_k)) with the controller's own functions: the same bits it used.
        r.ws->set_angles(j->q);
        jacobian(*r.ws, r.J);
        rr.sigma_min = sigma_min_2xn(r.J);
        rr.singular = rr.sigma_min < sc.sim.followers[i].controller.singular_threshold;
        rr.diverged = r.diverged;
      }
      if (!t0) t0 = clock_type::now();
      rec.add(k, tk, last_leader->x, records);
      any = true;
    }
    return any;
  };
  // A restart joins where the run is: the first step at which every stream has data.
  if (o.restart) {
    k = first_step_with_data(ctx, 2s, k, drain,
                             [&](auto&& fn) { for_each_stream([&](std::size_t, const auto& q, auto&) { fn(q); }); });
    ctx.event(armada_EVENT_INFO, fmt::format("logger restarted: recording from step {}", k), 0, 0.0, static_cast<std::uint64_t>(k));
  }
  const std::int64_t first_step = k;
  auto stalled_since = clock_type::now();
  auto last_csv_flush = clock_type::now();
  while (k <= K && !ctx.stopping()) {
    drain();
    const std::int64_t before = k;
    if (record_ready_steps()) {
      stall.progressed();
      stalled_since = clock_type::now();
      // Progress (steps recorded so far) paces the leader and feeds armada run's display.
      if (k / 32 != before / 32 || clock_type::now() - last_progress > 500ms) {
        last_progress = clock_type::now();
        ctx.progress(k, sim_time::at_step(k, sc.sim.step).seconds());
      }
      continue;
    }
    stall.waiting(k, [&] { return std::string("samples of every service"); });
    if (lockstep) {
      const auto uk = static_cast<std::uint64_t>(k);
      std::vector<bool> missing(1 + 3 * N, false);
      for_each_stream([&](std::size_t in, auto& q, auto&) {
        const auto* v = q.at_or_before(uk);
        missing[in] = !(v && q.oldest_step() == uk) && !(q.newest_step() && *q.newest_step() > uk);
      });
      if (inputs.give_up(k, clock_type::now() - stalled_since, [&](std::size_t in) { return missing[in]; })) continue;
    }
    if (mcap) mcap->flush_if_due();
    if (clock_type::now() - last_csv_flush > 250ms) {  // as often as run.mcap's chunks
      rec.flush();
      last_csv_flush = clock_type::now();
    }
    std::this_thread::sleep_for(2ms);
  }
  if (k <= K) spdlog::warn("stopped at step {} of {}: outputs cover the steps recorded so far", k, K);
  if (incomplete > 0)
    ctx.event(armada_EVENT_WARNING, fmt::format("{} steps recorded with samples missing (realtime)", incomplete), 0,
              static_cast<double>(incomplete));
  ctx.streams_ended();
  rec.finish();
  const double wall = t0 ? std::chrono::duration<double>(clock_type::now() - *t0).count() : 0.0;
  run_info info;
  info.steps = std::min<std::int64_t>(k, K + 1) - first_step;
  info.wall_seconds = wall;
  info.mode = std::string("dds-") + to_string(sc.mode);
  // End-of-run reports come once each, right after the senders' last step: in realtime the
  // loop timing of the leader, every plant and every follower; with faults every
  // follower's link statistics. Wait a little for them.
  const std::size_t paced = lockstep ? 0 : 1 + 2 * N;
  const std::size_t faulty = sc.sim.faults.any() ? N : 0;
  // Every follower's stop event too (it says what the follower received), so that the
  // recording holds it.
  auto followers_stopped = [&] {
    std::set<std::string> done;
    for (const logged_event& e : crash_log)
      if (e.kind == armada_EVENT_STOPPED && e.service.rfind("follower-", 0) == 0) done.insert(e.service);
    return done.size();
  };
  // A follower whose writers DDS reports dead sends nothing more: the others are waited
  // for as long as a lockstep input would be (a loaded host may take seconds).
  auto live_followers = [&] {
    std::size_t n = 0;
    for (std::size_t i = 1; i <= N; ++i) n += ctx.peer_lost("follower-" + std::to_string(i)) ? 0 : 1;
    return n;
  };
  {
    const auto until = clock_type::now() + std::chrono::duration_cast<clock_type::duration>(
                                               std::chrono::duration<double>(std::max(2.0, sc.lockstep_timeout)));
    for (drain(); (timing_by_service.size() < paced || link_reporters.size() < std::min(faulty, live_followers()) ||
                   followers_stopped() < live_followers()) &&
                  clock_type::now() < until && !ctx.stopping();
         drain())
      std::this_thread::sleep_for(10ms);
  }
  if (timing_by_service.size() < paced)
    spdlog::warn("loop timing from {} of {} paced services", timing_by_service.size(), paced);
  if (link_reporters.size() < faulty) spdlog::warn("link statistics from {} of {} followers", link_reporters.size(), faulty);
  if (!lockstep) {
    std::uint64_t missed = ctx.deadline_missed();
    for (auto& [service, t] : timing_by_service) {
      missed += t.deadline_missed;
      info.timing.push_back(t);
    }
    info.deadline_missed = missed;
  }
  if (o.restart) {
    info.resumed_at_step = first_step;
    info.previous_files = previous_files;
  }
  // Incidents per (service, peer), from every service's events.
  for (const logged_event& e : crash_log) {
    if (e.peer.empty() || e.service.empty() || e.kind == armada_EVENT_CRASH_INJECTED || e.kind == armada_EVENT_RESTARTED) continue;
    auto it = std::find_if(info.incidents.begin(), info.incidents.end(),
                           [&](const link_incidents& i) { return i.service == e.service && i.peer == e.peer; });
    if (it == info.incidents.end()) it = info.incidents.insert(info.incidents.end(), link_incidents{e.service, e.peer});
    switch (e.kind) {
      case armada_EVENT_DEADLINE_MISSED: it->deadline_missed += static_cast<std::uint64_t>(e.value); break;
      case armada_EVENT_LIVELINESS_CHANGED: ++it->liveliness_lost; break;
      case armada_EVENT_INPUT_LOST: ++it->inputs_lost; break;
      case armada_EVENT_INPUT_RESUMED: ++it->inputs_resumed; break;
      default: break;
    }
  }
  std::sort(info.incidents.begin(), info.incidents.end(), [](const link_incidents& a, const link_incidents& b) {
    return std::tie(a.service, a.peer) < std::tie(b.service, b.peer);
  });
  // Crashes: what the orchestrator injected (durable events) and who noticed, when.
  for (const logged_event& kill : crash_log) {
    if (kill.kind != armada_EVENT_CRASH_INJECTED) continue;
    crash_report c;
    c.service = kill.peer;
    c.at_s = kill.value;
    c.limit_s = 2 * o.lease;
    std::optional<double> restart_wall;
    for (const logged_event& e : crash_log) {
      if (e.wall < kill.wall) continue;
      if (e.kind == armada_EVENT_RESTARTED && e.peer == c.service && !restart_wall) {
        restart_wall = e.wall;
        c.down_s = e.value;
      }
      const bool noticed = e.peer == c.service && (e.kind == armada_EVENT_LIVELINESS_CHANGED || e.kind == armada_EVENT_INPUT_LOST);
      if (noticed && e.service != c.service && (!restart_wall || e.wall < *restart_wall)) {
        const std::string how = e.kind == armada_EVENT_LIVELINESS_CHANGED ? "liveliness" : "input_lost";
        const bool known = std::any_of(c.detections.begin(), c.detections.end(),
                                       [&](const crash_report::detection& d) { return d.by == e.service && d.how == how; });
        if (!known) c.detections.push_back({e.service, how, e.wall - kill.wall});
      }
      if ((e.kind == armada_EVENT_RESET && e.service == c.service) || (e.kind == armada_EVENT_INPUT_RESUMED && e.peer == c.service) ||
          (restart_wall && e.service == c.service && e.kind == armada_EVENT_INFO && e.text.find("restarted") != std::string::npos))
        c.notes.push_back(fmt::format("{} (+{:.3f} s)", e.text, e.wall - kill.wall));
    }
    info.crashes.push_back(std::move(c));
  }
  // In the order simulate lists them: per follower, the leader link, then by neighbour.
  for (std::size_t i = 1; i <= N; ++i) {
    const std::string suffix = "->" + std::to_string(i);
    if (auto it = link_by_name.find("leader" + suffix); it != link_by_name.end()) info.links.push_back(*it);
    for (std::size_t j = 1; j <= N; ++j)
      if (auto it = link_by_name.find(std::to_string(j) + suffix); it != link_by_name.end()) info.links.push_back(*it);
  }
  drain();  // what came in after the last step (stop events, timing)
  if (mcap) {
    mcap->finish();
    info.recording = mcap->info();
  }
  write_summary((dir / "summary.json").string(), sc, rec.statistics(), info);
  ctx.event(armada_EVENT_STOPPED, fmt::format("logger wrote {} steps in {:.3f} s", k, wall), 0, wall, static_cast<std::uint64_t>(k));
  return k > K ? 0 : 3;
}

}  // namespace armada::svc
