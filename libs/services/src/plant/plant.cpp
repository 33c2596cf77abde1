// The plant service: robot i's dynamics (plant_node). Its step k integrates [t_k-1, t_k)
// with the torque of step k - 1 held (none at its first step) and publishes its joint
// state and end-effector state of step k.
#include "armada/plants.hpp"
#include "fault_log.hpp"
#include "runtime/step_input.hpp"
#include "services.hpp"

namespace armada::svc {

namespace {

class plant final : public component {
  run_context& ctx_;  // its DDS side
public:
  plant(run_context& ctx, int id)
      : component(ctx), ctx_(ctx),
        id_(static_cast<std::uint32_t>(id)),
        // Its engine (builtin RK4 or MuJoCo) and, with faults, its torque link.
        node_(follower_of(ctx, id), ctx.sc().sim.gravity, make_plant, &ctx.sc().sim.faults, ctx.sc().sim.step),
        torques_(ctx, topics::torque, id, "torque"),
        // If the controller is gone (its torque given up), the drive switches the torque
        // off (zero torque, like a drive's safe torque off: holding the last torque for
        // seconds would fling the arm) and the plant keeps stepping.
        torque_(inputs_, "the torque of follower " + std::to_string(id), service_name(service_kind::follower, id), {}, {}, 1),
        wj_(ctx, topics::joint_state, id),
        we_(ctx, topics::end_effector, id),
        faults_(ctx, id_, node_.has_links()) {
    torques_.watch("torque of follower " + std::to_string(id), service_name(service_kind::follower, id));
  }

  std::optional<double> phase() const override { return 0.0; }
  std::int64_t last_step() const override { return ctx_.steps(); }
  std::string waiting_for(std::int64_t k) const override { return fmt::format("the torque of follower {} of step {}", id_, k - 1); }

  bool prepare() override {
    return all_readers_matched(ctx_, wj_) && all_readers_matched(ctx_, we_) &&
           (!faults_.writer() || all_readers_matched(ctx_, *faults_.writer()));
  }

  std::optional<std::int64_t> join(const join_point& at) override {
    // A restart begins again from the initial state (a reset), at the step the run is at.
    const std::int64_t first = at.restart ? std::min<std::int64_t>(last_step(), std::max<std::int64_t>(0, at.step)) : 0;
    if (at.restart) {
      node_.reset();
      ctx_.event(armada_EVENT_RESET, fmt::format("plant {} restarted: reset to its initial state at step {}", id_, first), id_,
                 sim_time::at_step(first, ctx_.sc().sim.step).seconds(), static_cast<std::uint64_t>(first));
    }
    const plant_spec& spec = follower_of(ctx_, static_cast<int>(id_)).plant;
    ctx_.event(armada_EVENT_STARTED,
               fmt::format("plant {} started ({} joints, engine {}, {})", id_, node_.dof(), to_string(spec.engine), to_string(spec.integrator)),
               id_);
    first_ = first;
    return first;
  }

  void drain() override { torques_.drain(queue_torque(torque_.queue(), id_, node_.dof())); }
  bool ready(std::int64_t k) override { return k == first_ || torque_.settled(k); }

  void step(std::int64_t k) override {
    if (k > first_) {
      // No torque was sent by the crash schedule (its controller is down): torque off. The
      // node applies what its torque link delivers (with faults).
      const bool sent = torque_.expected(k);
      const torque_payload* tau = sent ? torque_.get(k) : nullptr;
      if (sent && (!tau || !torque_.fresh(k))) ++late_;
      if (!tau && (!sent || torque_.lost(k))) ++off_steps_;
      const std::int64_t sent_step = tau ? static_cast<std::int64_t>(*torque_.front_step()) : k - 1;
      const sim_time t = sim_time::at_step(k, ctx_.sc().sim.step);
      const auto outcome = node_.advance(k, tau, sent_step, !sent, ctx_.sc().sim.step, ctx_.sc().sim.substep);
      faults_.note(node_.offers(), k);
      if (k % protocol::fault_log_period_steps == protocol::fault_log_period_steps - 1) faults_.flush(k);
      if (outcome == plant_node::outcome::diverged)
        ctx_.event(armada_EVENT_ERROR, fmt::format("plant {} diverged at t = {} s", id_, t.seconds()), id_, t.seconds(),
                   static_cast<std::uint64_t>(k));
    }
    publish(k);
  }

  bool finish(steady_clock::duration) override {
    faults_.flush(ctx_.steps());
    faults_.publish_stats(node_.link_statistics());
    if (off_steps_ > 0)
      ctx_.event(armada_EVENT_WARNING, fmt::format("plant {} ran {} steps with the torque off (no controller)", id_, off_steps_),
                 id_, static_cast<double>(off_steps_));
    ctx_.event(armada_EVENT_STOPPED, fmt::format("plant {} finished", id_), id_, 0.0, static_cast<std::uint64_t>(ctx_.steps()));
    return true;
  }
  std::uint64_t late_steps() const override { return late_; }

private:
  void publish(std::int64_t k) {
    node_.end_effector(x_, xdot_);
    armada_JointState js{};
    js.header = ctx_.header(k);
    js.id = id_;
    borrow(js.q, node_.q());
    borrow(js.q_dot, node_.qd());
    js.diverged = node_.diverged();
    wj_.write(js);
    armada_EndEffectorState es{};
    es.header = ctx_.header(k);
    es.id = id_;
    borrow(es.x, x_);
    borrow(es.x_dot, xdot_);
    we_.write(es);
  }

  std::uint32_t id_;
  plant_node node_;
  inbox<armada_TorqueCommand> torques_;
  step_input<torque_payload> torque_;
  out_port<armada_JointState> wj_;
  out_port<armada_EndEffectorState> we_;
  fault_log faults_;
  Eigen::Vector2d x_, xdot_;
  std::int64_t first_ = 0;
  std::uint64_t late_ = 0, off_steps_ = 0;
};

}  // namespace

std::unique_ptr<component> make_plant_service(run_context& ctx, int id) { return std::make_unique<plant>(ctx, id); }

}  // namespace armada::svc
