#include "armada/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <sstream>

#include "armada/error.hpp"

namespace armada {

void end_effector_state(arm_workspace& ws, Eigen::Ref<Eigen::MatrixXd> J, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Vector2d& x, Eigen::Vector2d& xdot) {
  ws.set_angles(q);
  forward_kinematics(ws, x);
  jacobian(ws, J);
  xdot = J.lazyProduct(qd);
}

void validate_timing(sim_duration step, sim_duration substep, sim_duration duration) {
  if (step.ns() <= 0) throw input_error("time.step must be > 0");
  if (substep.ns() <= 0) throw input_error("time.substep must be > 0");
  if (step % substep != 0) throw input_error("time.step must be a whole multiple of time.substep");
  if (duration.ns() <= 0) throw input_error("time.duration must be > 0");
  if (duration % step != 0) throw input_error("time.duration must be a whole multiple of time.step");
}

std::unique_ptr<plant_engine> make_builtin_plant(const follower_setup& s, const planar_arm& model) {
  if (s.plant.engine != plant_engine_kind::builtin)
    throw input_error("follower " + std::to_string(s.id) + ": plant engine " + to_string(s.plant.engine) +
                      " needs a plant factory (simulation_config::make_plant, e.g. armada_plants' make_plant)");
  if (s.plant.integrator != plant_integrator::rk4)
    throw input_error("follower " + std::to_string(s.id) + ": the builtin plant integrates with RK4 only, not " +
                      to_string(s.plant.integrator));
  return std::make_unique<plant>(model, model.theta(s.arm), s.q0, s.qd0);
}

/// One robot: its plant and its controller, and what each of them last sent (what the
/// transport carries and a recorder holds while a sender is down).
struct simulator::follower {
  follower(const follower_setup& s, const simulation_config& cfg, const std::optional<exosystem>& exo)
      : id(s.id),
        setup(&s),
        plant(s, cfg.gravity, cfg.make_plant, &cfg.faults, cfg.step),
        ctrl(std::make_unique<follower_node>(s, cfg.gravity, cfg.faults, cfg.step, cfg.crashes.any(), exo, cfg.make_law)),
        ws(plant.model()),
        J(2, plant.dof()),
        q(plant.q()),
        qd(plant.qd()),
        tau(Eigen::VectorXd::Zero(plant.dof())),
        torque_off(Eigen::VectorXd::Zero(plant.dof())) {}
  int id;
  const follower_setup* setup;
  plant_node plant;
  std::unique_ptr<follower_node> ctrl;  // re-made when the controller restarts
  arm_workspace ws;                     // sigma_min(J) of a held joint state
  Eigen::MatrixXd J;
  // Plant i's newest joint and end-effector state (JointState_i, EndEffectorState_i).
  Eigen::VectorXd q, qd;
  joint_sample sent_state;  // the same, as the transport carries it
  torque_sample sent_torque;
  bool plant_diverged = false;
  Eigen::Vector2d x = Eigen::Vector2d::Zero(), xdot = Eigen::Vector2d::Zero();
  std::int64_t state_step = -1;
  // Follower i's newest torque (TorqueCommand_i); zeros before the first.
  Eigen::VectorXd tau;
  bool tau_diverged = false;
  std::int64_t tau_step = -1;
  const Eigen::VectorXd torque_off;  // what plant i applies when no torque came (safe torque off)
  bool computed = false;  // the law ran at this step (on the state above)
  std::vector<neighbour_sample> inbox;
  std::optional<sim_time> diverged;  // as recorded: from the published flags, once set for good
  // With the leader observer only:
  exo_vector published;                        // v_i for step published_step (LeaderEstimate_i)
  std::int64_t published_step = -1;
  exo_vector next;                             // v_i(k + 1), published after every follower's step k
  bool advanced = false;
  leader_sample estimate;                      // from v_i(k), used by the law at step k
  std::vector<const exo_vector*> ests;         // the v_j sent for step k by each neighbour (null: none)
};

simulator::simulator(const simulation_config& cfg, int threads)
    : cfg_(cfg), graph_(cfg.adjacency, cfg.leader_weights), leader_(make_leader(cfg.leader)), pool_(std::max(threads, 1)) {
  validate_timing(cfg.step, cfg.substep, cfg.duration);
  if (static_cast<int>(cfg.followers.size()) != graph_.size())
    throw input_error("the graph has " + std::to_string(graph_.size()) + " followers but " +
                      std::to_string(cfg.followers.size()) + " are configured");
  steps_ = cfg.duration / cfg.step;
  sim_duration last = sim_duration::from_ns(0);
  graphs_.reserve(cfg.graph_changes.size() + 1);
  graphs_.push_back(graph_);
  for (const graph_change& c : cfg.graph_changes) {
    if (c.at <= last || c.at % cfg.step != 0 || c.at >= cfg.duration)
      throw input_error("graph changes must come in increasing time, after 0, before the end, on exchange steps");
    last = c.at;
    graphs_.emplace_back(c.adjacency, c.leader_weights);
    if (graphs_.back().size() != graph_.size()) throw input_error("a graph change must keep the number of followers");
  }
  setup_observers();
  exo_ = leader_->exosystem();
  for (const follower_setup& s : cfg_.followers) f_.push_back(std::make_unique<follower>(s, cfg_, exo_));
  apply_graph(0);
  views_.resize(f_.size());
  update_views();
}

void simulator::update_views() {
  for (std::size_t i = 0; i < f_.size(); ++i) {
    follower& f = *f_[i];
    follower_view& v = views_[i];
    v.id = f.id;
    v.model = &f.plant.model();
    v.q = &f.q;
    v.qd = &f.qd;
    v.x = &f.x;
    v.xdot = &f.xdot;
    v.tau = &f.tau;
    v.out = &f.ctrl->last();
    v.parameters = &f.ctrl->parameters();
    v.law = &f.ctrl->law();
    v.diverged = f.diverged;
    v.estimate = f.ctrl->observes() ? &f.estimate : nullptr;
  }
}

void validate_leader_observer(const simulation_config& cfg) {
  std::vector<int> with, without;
  for (std::size_t i = 0; i < cfg.followers.size(); ++i) (cfg.followers[i].observer ? with : without).push_back(static_cast<int>(i));
  if (with.empty()) return;
  if (!without.empty())
    throw input_error("leader_observer must be given to every follower or to none (follower" + std::string(with.size() > 1 ? "s " : " ") + format_ids(with) +
                      (with.size() > 1 ? " have" : " has") + " it, " + format_ids(without) + " not)");
  const std::optional<exosystem> exo = make_leader(cfg.leader)->exosystem();
  if (!exo) throw input_error("the leader is not generated by a known linear exosystem");
  Eigen::VectorXd mu(static_cast<Eigen::Index>(cfg.followers.size()));
  for (std::size_t i = 0; i < cfg.followers.size(); ++i) {
    const leader_observer o(*exo, *cfg.followers[i].observer, cfg.step);  // checks gain and initial estimate
    mu[static_cast<Eigen::Index>(i)] = o.mu();
  }
  auto check = [&](const network_graph& g, const std::string& which) {
    const double rho = observer_spectral_radius(g.H(), mu, cfg.step.seconds());
    if (!(rho < 1.0)) {
      std::ostringstream os;
      os << "with time.step " << cfg.step.seconds() << " s the gains are too large for " << which
         << ": the spectral radius of I - step diag(gain) H is " << rho << " (must be < 1)";
      throw input_error(os.str());
    }
  };
  check(network_graph(cfg.adjacency, cfg.leader_weights), "the graph");
  for (const graph_change& c : cfg.graph_changes) check(network_graph(c.adjacency, c.leader_weights), "a graph change");
}

void simulator::setup_observers() {
  try {
    validate_leader_observer(cfg_);
  } catch (const input_error& e) {
    throw input_error(std::string("leader_observer: ") + e.what());
  }
}

simulator::~simulator() = default;

void simulator::apply_graph(std::size_t version) {
  graph_version_ = version;
  const network_graph& g = graphs_[version];
  for (std::size_t i = 0; i < f_.size(); ++i) {
    const std::vector<neighbour> nbs = g.neighbours(static_cast<int>(i));
    f_[i]->ctrl->set_graph(nbs, g.leader_weights()[static_cast<Eigen::Index>(i)]);
    f_[i]->inbox.resize(nbs.size());
    if (f_[i]->ctrl->observes()) f_[i]->ests.resize(nbs.size());
  }
}

void simulator::restart_controller(std::size_t i) {
  follower& f = *f_[i];
  f.ctrl = std::make_unique<follower_node>(*f.setup, cfg_.gravity, cfg_.faults, cfg_.step, true, exo_, cfg_.make_law);
  const network_graph& g = graphs_[graph_version_];
  f.ctrl->set_graph(g.neighbours(static_cast<int>(i)), g.leader_weights()[static_cast<Eigen::Index>(i)]);
}

bool simulator::advance(step_observer* obs) {
  const bool more = step(obs);
  finish_step();
  return more;
}

void simulator::run(step_observer* obs) {
  // Each step's phase C runs in the next step's phase A (one barrier less per step; its
  // parts touch only follower i, as phase A's do, and come first there, as before).
  while (step(obs)) {
  }
  finish_step();
}

void simulator::adapt(std::size_t i) {
  follower& f = *f_[i];
  if (f.computed) f.ctrl->adapt(cfg_.step);  // (no-op where the law did not run)
  if (f.advanced) {
    f.published = f.next;
    f.published_step = k_;  // k + 1: step() counted step k
  }
}

void simulator::finish_step() {
  if (!adapt_pending_) return;
  adapt_pending_ = false;
  pool_.for_each(f_.size(), [&](std::size_t i) { adapt(i); });
}

bool simulator::step(step_observer* obs) {
  if (k_ > steps_) return false;
  const std::int64_t k = k_;
  const sim_time t = sim_time::at_step(k, cfg_.step);
  const crash_schedule& cs = cfg_.crashes;
  if (next_change_ < cfg_.graph_changes.size() && cfg_.graph_changes[next_change_].at / cfg_.step == k)
    apply_graph(++next_change_);
  // The leader's sample of step k (none while it is down; a recorder holds the last).
  const bool leader_up = up_at(cs.leader, k);
  const leader_sample L = leader_up ? leader_->at(t) : leader_sample{};
  if (leader_up) leader_published_ = L;
  // Phase A, follower i's own parts only (so every i may run on its own thread):
  const bool adapt_first = std::exchange(adapt_pending_, false);
  pool_.for_each(f_.size(), [&](std::size_t i) {
    if (adapt_first) adapt(i);  // phase C of step k - 1
    follower& f = *f_[i];
    // 1. Plant i's step k: [t_k-1, t_k) with the torque of step k - 1 (zero if none came),
    // then its state at t_k. A plant that (re)joins at k starts from its initial state.
    if (up_at(cs.plant(i), k)) {
      if (joins_at(cs.plant(i), k)) {
        if (k > 0) f.plant.reset();
      } else {
        const bool sent = f.tau_step == k - 1;
        f.plant.advance(k, sent ? &f.sent_torque : nullptr, k - 1, !up_at(cs.follower(i), k - 1), cfg_.step, cfg_.substep);
      }
      f.plant.end_effector(f.x, f.xdot);
      f.q = f.plant.q();
      f.qd = f.plant.qd();
      f.plant_diverged = f.plant.diverged();
      f.sent_state.q = f.q;
      f.sent_state.qd = f.qd;
      f.sent_state.diverged = f.plant_diverged;
      f.state_step = k;
    }
    // Observer, step k: the estimates published for step k (a controller that (re)joins at
    // k publishes its initial one); the law uses its own estimate from v_i(k).
    if (!up_at(cs.follower(i), k)) return;
    if (k > 0 && joins_at(cs.follower(i), k)) restart_controller(i);
    if (!f.ctrl->observes()) return;
    if (joins_at(cs.follower(i), k)) {
      f.published = f.ctrl->estimate_state();
      f.published_step = k;
    }
    f.estimate = f.ctrl->estimate();
  });
  // Phase B: reads what phase A wrote for every follower, writes follower i's own.
  pool_.for_each(f_.size(), [&](std::size_t i) {
    step_controller(i, k, leader_up ? &L : nullptr);
    update_view(i, t);
  });
  if (obs) obs->on_step(k, t, leader_published_, views_);
  // Phase C, the law's and the observer's updates over the step (after the observer saw
  // k): finish_step(), or the next step's phase A.
  adapt_pending_ = true;
  ++k_;
  return k < steps_;
}

void simulator::step_controller(std::size_t i, std::int64_t k, const leader_sample* L) {
  // 2. Follower i's step k: tau_k from its plant's state, its neighbours' end effectors
  // and the leader of step k (what was not sent is missing: its links' policy decides).
  follower& f = *f_[i];
  f.computed = false;
  f.advanced = false;
  if (!up_at(cfg_.crashes.follower(i), k)) return;
  follower_node& c = *f.ctrl;
  const bool uses_leader = !c.observes() || c.leader_weight() > 0.0;
  const leader_sample* Lk = uses_leader ? L : nullptr;
  const auto& nbs = c.neighbours();
  if (f.state_step == k) {
    for (std::size_t m = 0; m < nbs.size(); ++m) {
      const follower& src = *f_[static_cast<std::size_t>(nbs[m].index)];
      f.inbox[m] = src.state_step == k ? neighbour_sample{&src.x, &src.xdot, k} : neighbour_sample{};
    }
    const controller_output* out = c.compute(k, &f.sent_state, f.inbox, Lk, k);
    f.tau = out->tau;
    f.sent_torque.tau = out->tau;
    f.tau_diverged = f.sent_torque.diverged = c.diverged();
    f.tau_step = k;
    f.computed = c.ran() || c.diverged();  // Theta_hat adapts over the step after the observer has seen step k
  }
  // Observer, end of step k: v_i(k+1) from v_i(k), the v_j(k) published for step k and,
  // only where b_i > 0, the leader's v(k).
  if (c.observes() && k < steps_) {
    for (std::size_t m = 0; m < nbs.size(); ++m) {
      const follower& src = *f_[static_cast<std::size_t>(nbs[m].index)];
      f.ests[m] = src.published_step == k ? &src.published : nullptr;
    }
    c.advance_observer(k, f.ests, Lk, k);
    f.next = c.estimate_state();
    f.advanced = true;
  }
}

void simulator::update_view(std::size_t i, sim_time t) {
  // What a recorder sees at t_k: the newest of each stream, the divergence flags it carried.
  follower& f = *f_[i];
  if (!f.diverged && (f.plant_diverged || f.tau_diverged)) f.diverged = t;
  follower_view& v = views_[i];
  v.out = &f.ctrl->last();
  v.parameters = &f.ctrl->parameters();
  v.law = &f.ctrl->law();
  v.estimate = f.ctrl->observes() ? &f.estimate : nullptr;
  v.diverged = f.diverged;
  if (f.computed && !f.ctrl->has_links()) {  // the law's own, of this very state
    v.sigma_min = v.out->sigma_min;
    v.singular = v.out->singular;
  } else {  // as the logger computes it from the joint state it holds (the law may have seen another)
    f.ws.set_angles(f.q);
    jacobian(f.ws, f.J);
    v.sigma_min = sigma_min_2xn(f.J);
    v.singular = v.sigma_min < f.setup->controller.singular_threshold;
  }
}

std::vector<std::pair<std::string, link_stats>> simulator::link_statistics() const {
  // A controller or plant that the schedule leaves dead at the end reports nothing (as a
  // dead service's LinkStats never come).
  std::vector<std::pair<std::string, link_stats>> all;
  if (!cfg_.faults.any()) return all;  // (links that only a crash schedule made fault nothing)
  for (std::size_t i = 0; i < f_.size(); ++i) {
    if (up_at(cfg_.crashes.follower(i), steps_))
      for (auto& s : f_[i]->ctrl->link_statistics()) all.push_back(std::move(s));
    if (up_at(cfg_.crashes.plant(i), steps_))
      for (auto& s : f_[i]->plant.link_statistics()) all.push_back(std::move(s));
  }
  return all;
}


}  // namespace armada
