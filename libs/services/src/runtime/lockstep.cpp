// The lockstep driver: step k of a service runs as soon as its inputs for step k are in
// or given up (a crashed peer), and no service runs more than protocol::progress_window
// steps ahead of what the logger has recorded.
#include "runtime/driver.hpp"
#include "runtime/protocol.hpp"

namespace armada::svc {

namespace {

class lockstep_driver final : public driver {
public:
  explicit lockstep_driver(host_view h)
      : driver(h),
        timeout_(std::chrono::duration_cast<steady_clock::duration>(std::chrono::duration<double>(h.cfg.lockstep_timeout))),
        paced_period_(std::chrono::duration_cast<steady_clock::duration>(
            std::chrono::duration<double>(h.cfg.step.seconds() / protocol::pace_without_logger))) {}

  input_set::policy policy() const override { return {timeout_, true, true}; }

  void poll(slot& s) override {
    s.c->drain();
    if (s.st == slot::state::finishing) return finish(s);
    if (!lifecycle(s, [&] { return where(s); })) return;
    run_steps(s);
  }

  void idle(slot& s) override {
    poll(s);
    if (s.st == slot::state::dead) return;
    s.c->housekeeping();
    if (s.st == slot::state::running) report_stall(s, h_.clock.now());
    // A service without steps (the topology) dies by its schedule once the run is there.
    if (s.c->last_step() < 0 && s.st != slot::state::preparing && s.progress && s.crash && !s.restart &&
        s.progress->recorded() >= s.crash->from)
      h_.crash(s);
  }

private:
  /// A restart joins at the steps the logger recorded last (waiting a little for news);
  /// a scheduled one exactly where the schedule says. A service without steps (the
  /// topology) rejoins at once: nothing waits for it, and a restarted follower waits for
  /// its lists (waiting for the run to reach its step could wait forever).
  join_point where(slot& s) {
    if (auto j = scheduled_join(s)) {
      if (s.c->last_step() < 0) j->step = std::max(s.crash->from, s.progress ? s.progress->recorded() : 0);  // (the run is past its death)
      return *j;
    }
    join_point at;
    if (!s.restart || !s.progress) return at;
    const std::int64_t recorded = s.progress->recorded();
    const bool waited_enough = h_.clock.now() - s.since >= protocol::restart_patience;
    at.step = recorded >= 0 ? recorded : waited_enough ? 0 : -1;
    return at;
  }

  bool may_step(slot& s, std::int64_t k) override {
    if (!s.progress) return true;  // the logger itself: it makes the progress
    if (k <= window_base(s, s.progress->last()) + protocol::progress_window) return true;
    if (k <= window_base(s, s.progress->recorded()) + protocol::progress_window) return true;
    // Beyond the window only while the logger is gone, at pace_without_logger x real time.
    if (s.progress->since_news() < timeout_ && !s.c->io().peer_lost(service_name(service_kind::logger))) return false;
    const auto now = h_.clock.now();
    if (now - s.paced_at >= paced_period_) {
      s.paced_at = now;
      return true;
    }
    poll_at(s, s.paced_at + paced_period_);
    return false;
  }

  /// The steps recorded, for the progress window: once the logger's scheduled crash
  /// falls within the window, nothing of its down steps will ever be recorded, so the
  /// window counts from its rejoin (where every writer waits for it, see run_steps).
  /// A service that rejoined while the logger is down has no progress to go by (the
  /// killed logger's durable sample died with it), but knows that the logger got there.
  std::int64_t window_base(const slot& s, std::int64_t recorded) const {
    if (!logger_down_ || !logger_down_->until) return recorded;
    if (s.restart && logger_down_->from <= s.joined_at && s.joined_at <= *logger_down_->until)
      recorded = std::max(recorded, logger_down_->from - protocol::progress_window);
    if (recorded + protocol::progress_window >= logger_down_->from && recorded < *logger_down_->until) return *logger_down_->until;
    return recorded;
  }

  steady_clock::duration timeout_, paced_period_;
  std::optional<outage> logger_down_ = h_.cfg.logger_outage;
};

}  // namespace

std::unique_ptr<driver> make_lockstep_driver(host_view h) { return std::make_unique<lockstep_driver>(h); }

}  // namespace armada::svc
