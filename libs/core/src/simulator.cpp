#include "armada/simulator.hpp"

#include <cmath>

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

struct simulator::follower {
  follower(const follower_setup& s, const Eigen::Vector2d& gravity)
      : id(s.id), model(link_lengths(s.arm), gravity), plant_(model, model.theta(s.arm), s.q0, s.qd0),
        ctrl(model, s.controller, s.theta_hat0), ws(model), J(2, model.dof()) {}
  int id;
  planar_arm model;
  plant plant_;
  adaptive_controller ctrl;
  arm_workspace ws;
  Eigen::MatrixXd J;
  Eigen::Vector2d x = Eigen::Vector2d::Zero(), xdot = Eigen::Vector2d::Zero();
  std::vector<neighbour> neighbours;
  std::vector<neighbour_state> inbox;
  std::optional<sim_time> diverged;
  std::optional<follower_links> links;  // with faults only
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
    f_.push_back(std::make_unique<follower>(cfg.followers[i], cfg.gravity));
    if (cfg.faults.any()) f_.back()->links.emplace(cfg.followers[i].id, cfg_.faults, cfg.followers[i].missing, cfg.step);
  }
  apply_graph(graph_);
  for (const auto& f : f_)
    views_.push_back({f->id, &f->model, &f->plant_.q(), &f->plant_.qd(), &f->x, &f->xdot, &f->ctrl.last(), &f->ctrl.theta_hat(), {}});
}

simulator::~simulator() = default;

void simulator::apply_graph(const network_graph& g) {
  for (std::size_t i = 0; i < f_.size(); ++i) {
    f_[i]->neighbours = g.neighbours(static_cast<int>(i));
    f_[i]->inbox.resize(f_[i]->neighbours.size());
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
