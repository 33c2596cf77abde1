// The follower service: robot i's controller (follower_node) over DDS. Step k takes the
// joint state of its plant, the end-effector states of the neighbours the topology lists
// for step k, the leader's state (or, with the distributed observer, its neighbours'
// leader estimates), and publishes the torque of step k.
#include <map>

#include "fault_log.hpp"
#include "follower/neighbour_lists.hpp"
#include "runtime/step_input.hpp"
#include "services.hpp"

namespace armada::svc {

namespace {

class follower final : public component {
  run_context& ctx_;  // its DDS side
public:
  follower(run_context& ctx, int id)
      : component(ctx), ctx_(ctx),
        id_(static_cast<std::uint32_t>(id)),
        N_(ctx.sc().sim.followers.size()),
        node_(follower_of(ctx, id), ctx.sc().sim.gravity, ctx.sc().sim.faults, ctx.sc().sim.step, true,
              armada::make_leader(ctx.sc().sim.leader)->exosystem(), ctx.sc().sim.make_law),
        lists_(ctx, id_),
        joints_(ctx, topics::joint_state, id, "joint"),
        own_(inputs_, "the joint state of plant " + std::to_string(id), service_name(service_kind::plant, id)),
        wt_(ctx, topics::torque, id),
        wd_(ctx, topics::diagnostics, id),
        faults_(ctx, id_, ctx.sc().sim.faults.any()),
        sample_every_(ctx.sc().output.sample_period / ctx.sc().sim.step) {
    joints_.watch("joint state of plant " + std::to_string(id), service_name(service_kind::plant, id));
    copy_name(law_name_, node_.law().name());
    param_names_ = dds::join_parameter_names(node_.law().parameter_names());
    // With the distributed leader observer a follower with b_i = 0 (in every topology
    // version) never subscribes to the leader: it estimates it from its neighbours.
    if (ctx.cat().reads(ctx.name(), topics::leader.name())) {
      leaders_.emplace(ctx, topics::leader, 0, service_name(service_kind::leader), 256);
      leaders_->watch("leader state", service_name(service_kind::leader));
      leader_.emplace(inputs_, "the leader state", service_name(service_kind::leader), "", [this](std::int64_t k) { return uses_leader(k); });
    }
    if (node_.observes()) west_.emplace(ctx, topics::leader_estimate, id);
  }

  std::optional<double> phase() const override { return 0.5; }
  std::int64_t last_step() const override { return ctx_.steps(); }
  std::string waiting_for(std::int64_t) const override { return fmt::format("inputs of follower {}", id_); }

  /// The neighbour lists come from the topology service (durable), never from the
  /// scenario; every neighbour it will ever need gets its readers now.
  bool prepare() override {
    if (!lists_.complete()) return false;
    return all_readers_matched(ctx_, wt_) && all_readers_matched(ctx_, wd_) &&
           (!faults_.writer() || all_readers_matched(ctx_, *faults_.writer())) && (!west_ || all_readers_matched(ctx_, *west_));
  }

  std::optional<std::int64_t> join(const join_point& at) override {
    std::int64_t first = 0;
    if (at.scheduled) {
      first = at.step;  // the crash schedule says where: nothing to wait for
      ctx_.event(armada_EVENT_RESTARTED, fmt::format("follower {} restarted: resuming from step {} with its initial estimate", id_, first),
                 id_, 0.0, static_cast<std::uint64_t>(first));
    } else if (at.restart) {
      // Join where the run is: the first step at which every input has data (old steps of
      // the leader and the neighbours went by before this service subscribed).
      const auto patience = std::chrono::duration_cast<steady_clock::duration>(std::chrono::duration<double>(ctx_.sc().lockstep_timeout));
      const auto f = first_step_with_data(at, patience, std::max<std::int64_t>(0, at.step),
                                          [&](auto&& fn) { for_each_input(std::max<std::int64_t>(0, at.step), fn); });
      if (!f) return std::nullopt;
      first = *f;
      ctx_.event(armada_EVENT_RESTARTED, fmt::format("follower {} restarted: resuming from step {} with its initial estimate", id_, first),
                 id_, 0.0, static_cast<std::uint64_t>(first));
    }
    const neighbour_lists::version* v0 = lists_.at(0);
    ctx_.event(armada_EVENT_STARTED, fmt::format("follower {} started ({} neighbours, b = {})", id_, v0->nbs.size(), v0->b), id_);
    if (west_) publish_estimate(first);  // v_i(first): the initial estimate
    return first;
  }

  void drain() override {
    lists_.drain([this](std::uint32_t j) { subscribe(j); });
    joints_.drain(queue_joint(own_.queue(), id_, node_.dof()));
    if (leaders_) leaders_->drain(queue_leader(leader_->queue()));
    for (auto& [j, nb] : nbs_) {
      nb->ees.drain(queue_ee(nb->ee.queue(), j));
      if (nb->ests) nb->ests->drain(queue_leader(nb->est->queue(), j));
    }
  }

  /// The plant went on without this controller (or restarted): join it there.
  std::optional<std::int64_t> resync(std::int64_t k) override {
    if (!own_.expected(k)) return std::nullopt;  // its plant is down by the schedule: step on (the observer runs)
    if (own_.queue().has(static_cast<std::uint64_t>(k)) || !own_.skipped(k) || !own_.queue().oldest_step()) return std::nullopt;
    const auto to = static_cast<std::int64_t>(*own_.queue().oldest_step());
    if (to <= k) return std::nullopt;
    ctx_.event(armada_EVENT_INFO, fmt::format("follower {}: its plant is at step {}; going on from there (was at {})", id_, to, k), id_,
               static_cast<double>(to - k), static_cast<std::uint64_t>(to), service_name(service_kind::plant, static_cast<int>(id_)));
    return to;
  }

  /// Step k runs the law when its plant sends the state of step k (by the crash
  /// schedule); else only the leader observer, which needs the estimates and the leader.
  bool ready(std::int64_t k) override {
    if (!lists_.at(static_cast<std::uint64_t>(k))) return false;
    const bool law = own_.expected(k);
    if (law && !own_.get(k)) return false;
    bool ok = (!law && !node_.observes()) || !uses_leader(k) || leader_->settled(k);
    for_each_neighbour(k, [&](neighbour_in& nb, const neighbour&) {
      ok = ok && (!law || nb.ee.settled(k)) && (!nb.est || nb.est->settled(k));
    });
    return ok;
  }

  void step(std::int64_t k) override;

  bool finish(steady_clock::duration) override {
    faults_.flush(ctx_.steps());
    faults_.publish_stats(node_.link_statistics());
    const std::uint64_t from_leader = leaders_ ? leaders_->received() : 0;
    ctx_.event(armada_EVENT_STOPPED,
               fmt::format("follower {} finished; it received {} leader samples{}", id_, from_leader,
                           leaders_ ? "" : " (no leader subscription: it estimates the leader from its neighbours)"),
               id_, static_cast<double>(from_leader), static_cast<std::uint64_t>(ctx_.steps()));
    return true;
  }

private:
  /// One neighbour j: its end effector and, with the observer, its leader estimate.
  struct neighbour_in {
    neighbour_in(follower& f, std::uint32_t j)
        : ees(f.ctx_, topics::end_effector, static_cast<int>(j), "end_effector", 256),
          ee(f.inputs_, "the end effector of plant " + std::to_string(j), service_name(service_kind::plant, static_cast<int>(j)), "",
             [&f, j](std::int64_t k) { return f.lists_.lists(static_cast<std::uint64_t>(k), j); }) {
      ees.watch("end effector of " + std::to_string(j), service_name(service_kind::plant, static_cast<int>(j)));
      if (!f.node_.observes()) return;
      ests.emplace(f.ctx_, topics::leader_estimate, static_cast<int>(j), "leader estimate", 256);
      ests->watch("leader estimate of " + std::to_string(j), service_name(service_kind::follower, static_cast<int>(j)));
      est.emplace(f.inputs_, "the leader estimate of follower " + std::to_string(j), service_name(service_kind::follower, static_cast<int>(j)),
                  "", [&f, j](std::int64_t k) { return f.lists_.lists(static_cast<std::uint64_t>(k), j); }, 0, written::ahead);
    }
    inbox<armada_EndEffectorState> ees;
    step_input<ee_payload> ee;
    std::optional<inbox<armada_LeaderState>> ests;
    std::optional<step_input<leader_sample>> est;
  };

  void subscribe(std::uint32_t j) {
    if (!nbs_.count(j)) nbs_.emplace(j, std::make_unique<neighbour_in>(*this, j));
  }
  /// The leader is an input of step k: always, or with the observer only where b_i > 0.
  bool uses_leader(std::int64_t k) const {
    if (!leader_) return false;
    const neighbour_lists::version* v = lists_.at(static_cast<std::uint64_t>(k));
    return !node_.observes() || (v && v->b > 0);
  }
  template <class F>
  void for_each_neighbour(std::int64_t k, F&& fn) {
    if (const neighbour_lists::version* v = lists_.at(static_cast<std::uint64_t>(k)))
      for (const neighbour& nb : v->nbs) fn(*nbs_.at(static_cast<std::uint32_t>(nb.index + 1)), nb);
  }
  /// Every input queue of step k (for a restart's join).
  template <class F>
  void for_each_input(std::int64_t k, F&& fn) {
    fn(own_.queue());
    if (uses_leader(k)) fn(leader_->queue());
    for_each_neighbour(k, [&](neighbour_in& nb, const neighbour&) {
      fn(nb.ee.queue());
      if (nb.est) fn(nb.est->queue());
    });
  }
  void publish(std::int64_t k, const controller_output& out);
  void publish_estimate(std::int64_t k);

  std::uint32_t id_;
  std::size_t N_;
  follower_node node_;
  neighbour_lists lists_;
  const neighbour_lists::version* applied_ = nullptr;  // the list the node has
  inbox<armada_JointState> joints_;
  step_input<joint_payload> own_;
  std::optional<inbox<armada_LeaderState>> leaders_;
  std::optional<step_input<leader_sample>> leader_;
  std::map<std::uint32_t, std::unique_ptr<neighbour_in>> nbs_;  // by 1-based neighbour id
  out_port<armada_TorqueCommand> wt_;
  out_port<armada_ControllerDiagnostics> wd_;
  std::optional<out_port<armada_LeaderState>> west_;
  fault_log faults_;
  std::int64_t sample_every_;
  std::vector<neighbour_sample> samples_;
  std::vector<const exo_vector*> ests_;  // per listed neighbour: its estimate for the step (null: none)
  armada_ParamName law_name_{};                // its law's name and parameter names (ControllerDiagnostics)
  std::string param_names_;
};

void follower::step(std::int64_t k) {
  const joint_payload* js = own_.expected(k) ? own_.get(k) : nullptr;  // null: its plant is down (the schedule)
  const neighbour_lists::version* lv = lists_.at(static_cast<std::uint64_t>(k));
  if (lv != applied_) {
    node_.set_graph(lv->nbs, lv->b);
    applied_ = lv;
  }
  const leader_sample* got = leader_ ? leader_->get(k) : nullptr;  // (also drops what is no longer needed)
  const leader_sample* L = uses_leader(k) ? got : nullptr;
  const std::int64_t leader_sent = L ? static_cast<std::int64_t>(*leader_->front_step()) : 0;
  samples_.clear();
  ests_.clear();
  for_each_neighbour(k, [&](neighbour_in& nb, const neighbour&) {
    const ee_payload* e = nb.ee.get(k);
    samples_.push_back(e ? neighbour_sample{&e->x, &e->xd, static_cast<std::int64_t>(*nb.ee.front_step())} : neighbour_sample{});
    if (!nb.est) return;
    const leader_sample* est = nb.est->get(k);
    ests_.push_back(est ? &est->v : nullptr);
  });
  // Without its plant's state (down by the schedule) it runs no law and sends nothing.
  const bool was_diverged = node_.diverged();
  if (const controller_output* out = node_.compute(k, js, samples_, L, leader_sent)) {
    if (!was_diverged && node_.diverged_at() == k)
      ctx_.event(armada_EVENT_ERROR,
                 fmt::format("follower {} diverged at t = {} s", id_, sim_time::at_step(k, ctx_.sc().sim.step).seconds()), id_,
                 sim_time::at_step(k, ctx_.sc().sim.step).seconds(), static_cast<std::uint64_t>(k));
    publish(k, *out);
    node_.adapt(ctx_.sc().sim.step);
  }
  // The observer's end of step k: v_i(k + 1), published for step k + 1 (it runs on after
  // the arm diverged or while its plant is down: it keeps serving its neighbours).
  if (node_.observes() && k < ctx_.steps()) {
    node_.advance_observer(k, ests_, L, leader_sent);
    publish_estimate(k + 1);
  }
  faults_.note(node_.offers(), k);
  if (k % protocol::fault_log_period_steps == protocol::fault_log_period_steps - 1) faults_.flush(k);
  // A neighbour the topology does not list now (only before, or only later) is read but not
  // used: keep its newest sample only, so that nothing grows with the run's length.
  for (auto& [j, nb] : nbs_)
    if (!lists_.lists(static_cast<std::uint64_t>(k), j)) {
      static_cast<void>(nb->ee.queue().at_or_before(static_cast<std::uint64_t>(k)));
      if (nb->est) static_cast<void>(nb->est->queue().at_or_before(static_cast<std::uint64_t>(k)));
    }
}

void follower::publish(std::int64_t k, const controller_output& out) {
  armada_TorqueCommand tc{};
  tc.header = ctx_.header(k);
  tc.id = id_;
  borrow(tc.tau, out.tau);
  tc.diverged = node_.diverged();
  wt_.write(tc);
  // Diagnostics at the output sample period (and the last step): they are for plots.
  // The logger's statistics recompute sigma_min(J) from the joint state.
  if ((k % sample_every_ != 0 && k != ctx_.steps()) || !(node_.ran() || node_.diverged())) return;  // (none without a state to use)
  armada_ControllerDiagnostics d{};
  d.header = ctx_.header(k);
  d.id = id_;
  borrow(d.theta_hat, node_.parameters());
  std::memcpy(d.law, law_name_, sizeof d.law);
  d.parameter_names = param_names_.data();  // (borrowed: written, not kept)
  d.s_norm = out.s.norm();
  borrow(d.e, out.e);
  d.sigma_min_J = out.sigma_min;
  d.subtask_error_norm = out.subtask_error;
  d.singular = out.singular;
  wd_.write(d);
}

void follower::publish_estimate(std::int64_t k) {
  const leader_sample e = node_.estimate();
  armada_LeaderState s{};
  s.header = ctx_.header(k);
  borrow(s.x_d, e.x);
  borrow(s.xd_dot, e.xd);
  borrow(s.xd_ddot, e.xdd);
  borrow(s.v, node_.estimate_state());
  west_->write(s);
}

}  // namespace

std::unique_ptr<component> make_follower_service(run_context& ctx, int id) { return std::make_unique<follower>(ctx, id); }

}  // namespace armada::svc
