#include "armada/simulator.hpp"

#include <cmath>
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

struct simulator::follower {
  follower(const follower_setup& s, const Eigen::Vector2d& gravity, const plant_factory& make_plant)
      : id(s.id), model(link_lengths(s.arm), gravity), plant_ptr(make_plant ? make_plant(s, model) : make_builtin_plant(s, model)),
        plant_(*plant_ptr), ctrl(model, s.controller, s.theta_hat0), ws(model), J(2, model.dof()) {
    if (plant_.dof() != model.dof())
      throw input_error("follower " + std::to_string(id) + ": the plant has " + std::to_string(plant_.dof()) + " joints, the arm " +
                        std::to_string(model.dof()));
  }
  int id;
  planar_arm model;
  std::unique_ptr<plant_engine> plant_ptr;
  plant_engine& plant_;
  adaptive_controller ctrl;
  arm_workspace ws;
  Eigen::MatrixXd J;
  Eigen::Vector2d x = Eigen::Vector2d::Zero(), xdot = Eigen::Vector2d::Zero();
  std::vector<neighbour> neighbours;
  std::vector<neighbour_state> inbox;
  std::optional<sim_time> diverged;
  std::optional<follower_links> links;  // with faults only
  // With the leader observer only:
  std::optional<leader_observer> obs;
  exo_vector published;                       // v_i(k), as sent at step k
  leader_sample estimate;                     // from v_i(k), used by the law at step k
  std::vector<neighbour_estimate> est_inbox;  // the v_j(k) of the neighbours
};

simulator::simulator(const simulation_config& cfg)
    : cfg_(cfg), graph_(cfg.adjacency, cfg.leader_weights), leader_(make_leader(cfg.leader)) {
  validate_timing(cfg.step, cfg.substep, cfg.duration);
  if (static_cast<int>(cfg.followers.size()) != graph_.size())
    throw input_error("the graph has " + std::to_string(graph_.size()) + " followers but " +
                      std::to_string(cfg.followers.size()) + " are configured");
  steps_ = cfg.duration / cfg.step;
  sim_duration last = sim_duration::from_ns(0);
  for (const graph_change& c : cfg.graph_changes) {
    if (c.at <= last || c.at % cfg.step != 0 || c.at >= cfg.duration)
      throw input_error("graph changes must come in increasing time, after 0, before the end, on exchange steps");
    last = c.at;
    const network_graph g(c.adjacency, c.leader_weights);
    if (g.size() != graph_.size()) throw input_error("a graph change must keep the number of followers");
  }
  for (std::size_t i = 0; i < cfg.followers.size(); ++i) {
    f_.push_back(std::make_unique<follower>(cfg.followers[i], cfg.gravity, cfg.make_plant));
    if (cfg.faults.any()) f_.back()->links.emplace(cfg.followers[i].id, cfg_.faults, cfg.followers[i].missing, cfg.step);
  }
  setup_observers();
  apply_graph(graph_);
  for (const auto& f : f_)
    views_.push_back({f->id, &f->model, &f->plant_.q(), &f->plant_.qd(), &f->x, &f->xdot, &f->ctrl.last(), &f->ctrl.theta_hat(), {},
                      f->obs ? &f->estimate : nullptr});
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
  if (cfg.faults.any()) throw input_error("not available with faults (the estimates would need faulty links of their own)");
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
  if (cfg_.followers.empty() || !cfg_.followers.front().observer) return;
  const exosystem exo = *leader_->exosystem();
  for (std::size_t i = 0; i < f_.size(); ++i) {
    follower& f = *f_[i];
    observer_gains g = *cfg_.followers[i].observer;
    if (g.start_at_own_position) {
      end_effector_state(f.ws, f.J, f.plant_.q(), f.plant_.qd(), f.x, f.xdot);
      g.initial = least_norm_state(exo, f.x);
    }
    f.obs.emplace(exo, g, cfg_.step);
  }
}

simulator::~simulator() = default;

void simulator::apply_graph(const network_graph& g) {
  for (std::size_t i = 0; i < f_.size(); ++i) {
    f_[i]->neighbours = g.neighbours(static_cast<int>(i));
    f_[i]->inbox.resize(f_[i]->neighbours.size());
    if (f_[i]->obs) f_[i]->est_inbox.resize(f_[i]->neighbours.size());
  }
  leader_weights_ = g.leader_weights();
}

bool simulator::advance(step_observer* obs) {
  if (k_ > steps_) return false;
  const sim_time t = sim_time::at_step(k_, cfg_.step);
  if (next_change_ < cfg_.graph_changes.size() && cfg_.graph_changes[next_change_].at / cfg_.step == k_) {
    const graph_change& c = cfg_.graph_changes[next_change_++];
    apply_graph(network_graph(c.adjacency, c.leader_weights));
  }
  const leader_sample L = leader_->at(t);
  for (auto& f : f_) end_effector_state(f->ws, f->J, f->plant_.q(), f->plant_.qd(), f->x, f->xdot);
  // Observer, step k: every follower publishes v_i(k) and the law uses its estimate.
  for (auto& f : f_)
    if (f->obs) {
      f->published = f->obs->state();
      f->estimate = f->obs->estimate();
    }
  for (std::size_t i = 0; i < f_.size(); ++i) {
    follower& f = *f_[i];
    if (f.diverged) continue;
    double b = leader_weights_[static_cast<Eigen::Index>(i)];
    leader_sample Li = L;
    if (f.links) {
      // Through the faulty links: every sample is offered as it is sent, the controller
      // gets what arrived (README, "Faults").
      f.links->offer_leader(k_, L);
      for (const neighbour& nb : f.neighbours) {
        const follower& src = *f_[static_cast<std::size_t>(nb.index)];
        f.links->offer_neighbour(nb.index + 1, k_, src.x, src.xdot);
      }
      const auto in = f.links->inputs(k_, f.neighbours, f.inbox);
      Li = in.sample;
      if (!in.present) b = 0.0;
    } else {
      for (std::size_t m = 0; m < f.neighbours.size(); ++m) {
        const follower& src = *f_[static_cast<std::size_t>(f.neighbours[m].index)];
        f.inbox[m] = {f.neighbours[m].weight, src.x, src.xdot};
      }
    }
    // With the observer (never together with faults) the law gets the follower's own
    // estimate, never L: followers with b_i = 0 do not read the leader.
    if (f.obs) Li = f.estimate;
    const controller_output& o = f.ctrl.compute({f.plant_.q(), f.plant_.qd(), f.inbox, Li, b});
    if (!o.tau.allFinite() || !o.theta_hat_dot.allFinite()) f.diverged = t;
  }
  for (std::size_t i = 0; i < f_.size(); ++i) views_[i].diverged = f_[i]->diverged;
  if (obs) obs->on_step(k_, t, L, views_);
  if (k_ == steps_) {
    ++k_;
    return false;
  }
  for (auto& f : f_) {
    if (f->diverged) continue;
    if (!f->plant_.step(f->ctrl.last().tau, cfg_.step, cfg_.substep)) f->diverged = t + cfg_.step;
    f->ctrl.adapt(cfg_.step);
  }
  // Observer, end of step k: v_i(k+1) from v_i(k), the v_j(k) published at step k and,
  // only where b_i > 0, the leader's v(k). The observer does not depend on the arm, so it
  // runs on after its arm diverged (it keeps serving its neighbours).
  for (std::size_t i = 0; i < f_.size(); ++i) {
    follower& f = *f_[i];
    if (!f.obs) continue;
    for (std::size_t m = 0; m < f.neighbours.size(); ++m)
      f.est_inbox[m] = {f.neighbours[m].weight, f_[static_cast<std::size_t>(f.neighbours[m].index)]->published};
    const double b = leader_weights_[static_cast<Eigen::Index>(i)];
    f.obs->advance(f.est_inbox, b > 0.0 ? &L.v : nullptr, b);
  }
  ++k_;
  return true;
}

std::vector<std::pair<std::string, link_stats>> simulator::link_statistics() const {
  std::vector<std::pair<std::string, link_stats>> all;
  for (const auto& f : f_)
    if (f->links)
      for (auto& s : f->links->stats()) all.push_back(std::move(s));
  return all;
}

void simulator::run(step_observer* obs) {
  while (advance(obs)) {
  }
}

}  // namespace armada
