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
        timeout_(std::chrono::duration_cast<steady_clock::duration>(std::chrono::duration<double>(h.env.sc().lockstep_timeout))),
        paced_period_(std::chrono::duration_cast<steady_clock::duration>(
            std::chrono::duration<double>(h.env.sc().sim.step.seconds() / protocol::pace_without_logger))) {}

  input_set::policy policy() const override { return {timeout_, true, true}; }

  void poll(slot& s) override {
    s.c->drain();
    if (s.st == slot::state::finishing) return finish(s);
    if (!lifecycle(s, [&] { return where(s); })) return;
    run_steps(s);
  }

  void idle(slot& s) override {
    poll(s);
    s.c->housekeeping();
    if (s.st == slot::state::running) report_stall(s, steady_clock::now());
  }

private:
  /// A restart joins at the steps the logger recorded last (waiting a little for news).
  join_point where(slot& s) {
    join_point at;
    if (!s.restart || !s.progress) return at;
    const std::int64_t recorded = s.progress->recorded();
    const bool waited_enough = steady_clock::now() - s.since >= protocol::restart_patience;
    at.step = recorded >= 0 ? recorded : waited_enough ? 0 : -1;
    return at;
  }

  bool may_step(slot& s, std::int64_t k) override {
    if (!s.progress) return true;  // the logger itself: it makes the progress
    if (k <= s.progress->last() + protocol::progress_window) return true;
    if (k <= s.progress->recorded() + protocol::progress_window) return true;
    // Beyond the window only while the logger is gone, at pace_without_logger x real time.
    if (s.progress->since_news() < timeout_ && !s.ctx->peer_lost("logger")) return false;
    const auto now = steady_clock::now();
    if (now - s.paced_at >= paced_period_) {
      s.paced_at = now;
      return true;
    }
    poll_at(s, s.paced_at + paced_period_);
    return false;
  }

  steady_clock::duration timeout_, paced_period_;
};

}  // namespace

std::unique_ptr<driver> make_lockstep_driver(host_view h) { return std::make_unique<lockstep_driver>(h); }

}  // namespace armada::svc
