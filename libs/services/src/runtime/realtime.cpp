// The realtime driver: every paced service runs step k at its tick, start + (k + phase) *
// step / rtf on the wall clock, with whatever inputs have arrived by then; the leader
// announces the start a second ahead so that every service is waiting, warm, when step 0
// comes. A service that runs on its data (the logger) records a step once it is complete
// or has waited a few periods (then with the newest samples up to that step). Same host,
// or hosts with synchronised clocks.
#include <sys/prctl.h>

#include <algorithm>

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
            std::chrono::duration<double>(h.env.sc().sim.step.seconds() / h.env.sc().realtime_factor))),
        patience_(std::chrono::duration_cast<steady_clock::duration>(std::chrono::duration<double>(
            std::max(0.2, 100 * h.env.sc().sim.step.seconds() / h.env.sc().realtime_factor)))) {
    if (h.env.options().start_epoch) h.start_epoch = *h.env.options().start_epoch;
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
    if (s.st == slot::state::running && !s.c->phase()) report_stall(s, steady_clock::now());
    // A service without steps (the topology) dies by its schedule at the tick of its step.
    if (s.c->last_step() < 0 && s.st != slot::state::preparing && s.crash && !s.restart && h_.start_epoch &&
        steady_clock::now() >= steady_start() + period_ * s.crash->from)
      h_.crash(s);
  }

private:
  bool may_step(slot&, std::int64_t) override { return true; }

  /// The start: the restart's --start-epoch, else the leader announces it (a fresh run
  /// where the leader runs here), else it comes on the events topic.
  std::optional<double> start(slot& s) {
    if (h_.start_epoch) return h_.start_epoch;
    if (s.name == "leader" && !s.restart) {
      h_.start_epoch = epoch_of(sys_clock::now() + protocol::realtime_start_delay);
      return h_.start_epoch;
    }
    s.start_events->drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == leader_sender && e.kind == armada_EVENT_STARTED && e.value > 0) h_.start_epoch = e.value;
      return std::nullopt;
    });
    return h_.start_epoch;
  }

  /// The start on the steady clock (converted once: every tick is scheduled from it).
  steady_clock::time_point steady_start() {
    if (!t0_) {
      const auto at =
          sys_clock::time_point(std::chrono::duration_cast<sys_clock::duration>(std::chrono::duration<double>(*h_.start_epoch)));
      t0_ = steady_clock::now() + std::chrono::duration_cast<steady_clock::duration>(at - sys_clock::now());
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
    const auto t0 = steady_start(), now = steady_clock::now();
    at.step = now <= t0 ? 0 : (now - t0) / period_ + 1;
    if (const auto j = scheduled_join(s)) {
      at.step = s.c->last_step() >= 0 ? std::max(at.step, j->step) : std::max(at.step, s.crash->from);  // (without steps: at once)
      at.scheduled = true;
    }
    return at;
  }

  steady_clock::time_point tick_time(const slot& s, std::int64_t k) {
    return steady_start() + std::chrono::duration_cast<steady_clock::duration>(period_ * (static_cast<double>(k) + *s.c->phase()));
  }

  void schedule(slot& s) {
    if (!s.timer) s.timer = std::make_unique<boost::asio::steady_timer>(h_.io);
    const auto at = tick_time(s, s.next);
    s.timer->expires_at(at);
    s.timer->async_wait([this, &s, at](const boost::system::error_code& ec) {
      if (!ec) h_.guarded(s, [this, &s, at] { tick(s, at); });
    });
  }

  void tick(slot& s, steady_clock::time_point due) {
    if (s.st != slot::state::running) return;
    s.lateness_us.push_back(std::chrono::duration<double, std::micro>(steady_clock::now() - due).count());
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
    ++s.next;
    if (s.next > s.c->last_step()) return begin_finish(s);
    schedule(s);
  }

  void begin_finish(slot& s) override {
    if (s.c->phase()) {
      std::vector<double> l = s.lateness_us;
      std::sort(l.begin(), l.end());
      auto pct = [&](double p) { return l.empty() ? 0.0 : l[static_cast<std::size_t>(p * static_cast<double>(l.size() - 1))]; };
      const std::uint64_t late = s.missed + s.c->late_steps();
      s.ctx->event(armada_EVENT_INFO,
                   fmt::format("{} wake-up lateness p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over {} ticks; {} steps on late or "
                               "missing inputs",
                               s.name, pct(0.5), pct(0.99), l.empty() ? 0.0 : l.back(), l.size(), late),
                   0, static_cast<double>(late));
      s.ctx->streams_ended();
      if (!l.empty()) s.ctx->publish_timing(l.size(), pct(0.5), pct(0.99), l.back(), late);
    }
    driver::begin_finish(s);
  }

  steady_clock::duration period_, patience_;
  std::optional<steady_clock::time_point> t0_;
};

}  // namespace

std::unique_ptr<driver> make_realtime_driver(host_view h) { return std::make_unique<realtime_driver>(h); }

}  // namespace armada::svc
