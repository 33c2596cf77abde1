// The leader service: publishes the leader's trajectory (x_d, its derivatives and, for the
// distributed observer, the exosystem state v) at every exchange step.
#include "services.hpp"

namespace armada::svc {

namespace {

class leader final : public component {
  run_context& ctx_;  // its DDS side
public:
  explicit leader(run_context& ctx)
      : component(ctx), ctx_(ctx), traj_(armada::make_leader(ctx.sc().sim.leader)), w_(ctx, topics::leader) {}

  std::optional<double> phase() const override { return 0.0; }
  std::int64_t last_step() const override { return ctx_.steps(); }
  bool prepare() override { return all_readers_matched(ctx_, w_); }

  std::optional<std::int64_t> join(const join_point& at) override {
    // A restart joins where the run is (what the logger recorded last, or the next tick).
    const std::int64_t first = at.restart ? std::max<std::int64_t>(0, at.step) : 0;
    if (at.restart)
      ctx_.event(armada_EVENT_RESTARTED, fmt::format("leader restarted: publishing from step {}", first), 0, 0.0,
                 static_cast<std::uint64_t>(first));
    else  // in realtime its value announces the run's start to every service
      ctx_.event(armada_EVENT_STARTED, fmt::format("leader started ({} steps)", ctx_.steps()), 0, at.start_epoch.value_or(0.0));
    return first;
  }

  void drain() override {}
  bool ready(std::int64_t) override { return true; }  // it needs no input

  void step(std::int64_t k) override {
    const leader_sample L = traj_->at(sim_time::at_step(k, ctx_.sc().sim.step));
    armada_LeaderState s{};
    s.header = ctx_.header(k);
    borrow(s.x_d, L.x);
    borrow(s.xd_dot, L.xd);
    borrow(s.xd_ddot, L.xdd);
    borrow(s.v, L.v);
    w_.write(s);
  }

  bool finish(steady_clock::duration) override {
    ctx_.event(armada_EVENT_STOPPED, "leader finished its trajectory", 0, 0.0, static_cast<std::uint64_t>(ctx_.steps()));
    return true;
  }

private:
  std::unique_ptr<leader_trajectory> traj_;
  out_port<armada_LeaderState> w_;
};

}  // namespace

std::unique_ptr<component> make_leader_service(run_context& ctx) { return std::make_unique<leader>(ctx); }

}  // namespace armada::svc
