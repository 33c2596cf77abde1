// The realtime driver: every paced service runs step k at its tick, start + (k + phase) *
// step / rtf on the wall clock, with whatever inputs have arrived by then; the leader
// announces the start a second ahead so that every service is waiting, warm, when step 0
// comes. A service that runs on its data (the logger) records a step once it is complete
// or has waited a few periods (then with the newest samples up to that step). Same host,
// or hosts with synchronised clocks.
#include <sys/prctl.h>

#include <algorithm>
#include <deque>
#include <mutex>

#include "runtime/driver.hpp"
#include "runtime/protocol.hpp"

namespace armada::svc {

namespace {

using sys_clock = std::chrono::system_clock;

double epoch_of(sys_clock::time_point t) { return std::chrono::duration<double>(t.time_since_epoch()).count(); }

class realtime_driver final : public driver {
public:
  explicit realtime_driver(host_view h)
      : driver(h),
        period_(std::chrono::duration_cast<steady_clock::duration>(
            std::chrono::duration<double>(h.cfg.step.seconds() / h.cfg.realtime_factor))),
        patience_(std::chrono::duration_cast<steady_clock::duration>(
            std::chrono::duration<double>(std::max(0.2, 100 * h.cfg.step.seconds() / h.cfg.realtime_factor)))) {
    if (h.cfg.start_epoch) h.start_epoch = *h.cfg.start_epoch;
  }

  input_set::policy policy() const override { return {patience_, false, false}; }

  void poll(slot& s) override {
    s.c->drain();
    if (s.st == slot::state::finishing) return finish(s);
    const bool started = s.st == slot::state::running;
    if (!lifecycle(s, [&] { return where(s); })) return;
    if (!s.c->phase()) return run_steps(s);  // runs on its data
    if (!started) schedule(s);
  }

  void idle(slot& s) override {
    poll(s);
    if (s.st == slot::state::dead) return;
    s.c->housekeeping();
    if (s.st == slot::state::running && !s.c->phase()) report_stall(s, h_.clock.now());
    // A service without steps (the topology) dies by its schedule at the tick of its step.
    if (s.c->last_step() < 0 && s.st != slot::state::preparing && s.crash && !s.restart && h_.start_epoch &&
        h_.clock.now() >= steady_start() + period_ * s.crash->from)
      h_.crash(s);
  }

private:
  bool may_step(slot&, std::int64_t) override { return true; }

  /// The start: the restart's --start-epoch, else the leader announces it (a fresh run
  /// where the leader runs here), else it comes on the events topic.
  std::optional<double> start(slot& s) {
    std::lock_guard lock(start_m_);  // (the logger may ask from a thread of its own)
    if (h_.start_epoch) return h_.start_epoch;
    if (s.id.kind == service_kind::leader && !s.restart) {
      h_.start_epoch = epoch_of(h_.clock.wall_now() + protocol::realtime_start_delay);
      return h_.start_epoch;
    }
    if (const std::optional<double> at = s.start_events->announced_start()) h_.start_epoch = at;
    return h_.start_epoch;
  }

  /// The start on the steady clock (converted once: every tick is scheduled from it).
  steady_clock::time_point steady_start() {
    std::lock_guard lock(start_m_);
    if (!t0_) {
      const auto at =
          sys_clock::time_point(std::chrono::duration_cast<sys_clock::duration>(std::chrono::duration<double>(*h_.start_epoch)));
      t0_ = h_.clock.now() + std::chrono::duration_cast<steady_clock::duration>(at - h_.clock.wall_now());
    }
    return *t0_;
  }

  join_point where(slot& s) {
    join_point at;
    at.start_epoch = start(s);
    if (!at.start_epoch) {
      at.step = -1;
      return at;
    }
    if (!s.restart) return at;
    // A restart joins at the first tick that is not yet due; a scheduled one not before
    // the tick of its step (restart_after at the run's real-time factor).
    const auto t0 = steady_start(), now = h_.clock.now();
    at.step = now <= t0 ? 0 : (now - t0) / period_ + 1;
    if (const auto j = scheduled_join(s)) {
      at.step = s.c->last_step() >= 0 ? std::max(at.step, j->step) : std::max(at.step, s.crash->from);  // (without steps: at once)
      at.scheduled = true;
    }
    return at;
  }

  steady_clock::time_point tick_time(double phase, std::int64_t k) {
    return steady_start() + std::chrono::duration_cast<steady_clock::duration>(period_ * (static_cast<double>(k) + phase));
  }

  /// One timer per phase for every paced service of this host: at each tick that phase's
  /// services run one after another, in a fixed order, each measured against the phase's
  /// due time, instead of a timer each firing one after another on the one executor thread
  /// (which made the last of a period wait for the others' wake-ups too).
  struct phase_group {
    double phase = 0;
    std::unique_ptr<driver_clock::timer> timer;
    std::vector<slot*> members;          // by name: the same order in every run
    std::optional<std::int64_t> armed;   // the tick the timer waits for
  };

  void schedule(slot& s) {
    const double phase = *s.c->phase();
    auto g = std::find_if(groups_.begin(), groups_.end(), [&](const phase_group& x) { return x.phase == phase; });
    if (g == groups_.end()) {
      g = groups_.emplace(groups_.end());
      g->phase = phase;
      g->timer = h_.clock.make_timer();
    }
    if (std::find(g->members.begin(), g->members.end(), &s) == g->members.end()) {
      g->members.push_back(&s);
      std::sort(g->members.begin(), g->members.end(), [](const slot* a, const slot* b) { return a->name < b->name; });
    }
    arm(*g);
  }

  /// Waits for the earliest tick a running member of the group is at.
  void arm(phase_group& g) {
    std::optional<std::int64_t> next;
    for (const slot* m : g.members)
      if (m->st == slot::state::running && (!next || m->next < *next)) next = m->next;
    if (!next || g.armed == next) return;
    g.armed = next;
    const auto due = tick_time(g.phase, *next);
    g.timer->at(due, [this, &g, k = *next, due] {  // (not if re-armed for another tick, or the host stops)
      g.armed.reset();
      for (slot* m : g.members)
        h_.guarded(*m, [this, m, k, due] {
          if (m->st == slot::state::running && m->next == k) tick(*m, due);
        });
      arm(g);
    });
  }

  void tick(slot& s, steady_clock::time_point due) {
    if (s.st != slot::state::running) return;
    const double late_ns = std::chrono::duration<double, std::nano>(h_.clock.now() - due).count();
    s.lateness.add(late_ns);
    s.window_lateness.add(late_ns);
    s.c->drain();
    const std::int64_t k = s.next;
    if (dies_before(s, k)) return;
    s.c->inputs().seen(k);
    if (s.c->ready(k)) {
      s.c->step(k);
      ++s.steps_run;
    } else {
      ++s.missed;
    }
    ++s.next;  // (its group's timer comes back for the next tick)
    if (s.next % window_steps_ == 0) report_window(s);
    if (s.next > s.c->last_step()) return begin_finish(s);
  }

  /// The loop timing of the window that ends at step s.next (protocol::timing_window).
  void report_window(slot& s) {
    const duration_histogram& w = s.window_lateness;
    const std::uint64_t late = s.missed + s.c->late_steps(), missed = s.c->io().deadline_missed();
    const double to = sim_time::at_step(s.next, h_.cfg.step).seconds();
    s.c->io().event(armada_EVENT_INFO,
                    fmt::format("{} timing window {:.0f}-{:.0f} s: wake-up lateness p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over {} "
                                "ticks; {} late inputs, {} deadline misses",
                                s.name, to - std::chrono::duration<double>(protocol::timing_window).count(), to, w.percentile(0.5) / 1e3,
                                w.percentile(0.99) / 1e3, w.max() / 1e3, w.count(), late - s.window_late_base,
                                missed - s.window_missed_base),
                    0, w.percentile(0.99) / 1e3, static_cast<std::uint64_t>(s.next));
    s.window_lateness = {};
    s.window_late_base = late;
    s.window_missed_base = missed;
  }

  void begin_finish(slot& s) override {
    if (s.c->phase()) {
      const duration_histogram& l = s.lateness;  // (0.8 % resolution: armada/histogram.hpp)
      auto pct = [&](double p) { return l.percentile(p) / 1e3; };
      const std::uint64_t late = s.missed + s.c->late_steps();
      s.c->io().event(armada_EVENT_INFO,
                      fmt::format("{} wake-up lateness p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over {} ticks; {} steps on late or "
                                  "missing inputs",
                                  s.name, pct(0.5), pct(0.99), l.max() / 1e3, l.count(), late),
                      0, static_cast<double>(late));
      s.c->io().streams_ended();
      if (l.count() > 0) s.c->io().publish_timing(l.count(), pct(0.5), pct(0.99), l.max() / 1e3, late);
    }
    driver::begin_finish(s);
  }

  steady_clock::duration period_, patience_;
  std::int64_t window_steps_ = std::max<std::int64_t>(
      1, sim_duration::from_seconds(std::chrono::duration<double>(protocol::timing_window).count()) / h_.cfg.step);
  std::optional<steady_clock::time_point> t0_;
  std::recursive_mutex start_m_;  // start() and steady_start(): the start is shared by the host's threads
  std::deque<phase_group> groups_;  // stable addresses: the timers' handlers hold them
};

}  // namespace

std::unique_ptr<driver> make_realtime_driver(host_view h) { return std::make_unique<realtime_driver>(h); }

}  // namespace armada::svc
