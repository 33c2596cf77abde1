#include "armada/plant.hpp"

#include "armada/error.hpp"

namespace armada {

plant::plant(const planar_arm& model, Eigen::VectorXd theta, Eigen::VectorXd q0, Eigen::VectorXd qd0)
    : model_(&model), theta_(std::move(theta)), ws_(model) {
  const int n = model.dof();
  if (theta_.size() != model.num_params()) throw input_error("plant: theta has the wrong size");
  reset(q0, qd0);
  for (auto* v : {&a1_, &a2_, &a3_, &a4_, &qs_, &vs_, &vsum_}) v->setZero(n);
}

void plant::reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const int n = model_->dof();
  if (q.size() != n || qd.size() != n)
    throw input_error("plant: q and qd need " + std::to_string(n) + " entries, got " + std::to_string(q.size()) +
                      " and " + std::to_string(qd.size()));
  if (!q.allFinite() || !qd.allFinite()) throw input_error("plant: initial state must be finite");
  q_ = q;
  qd_ = qd;
}

bool plant::derivative(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::Ref<const Eigen::VectorXd>& tau,
                       Eigen::VectorXd& qdd) {
  ws_.set_angles(q);
  return forward_dynamics(ws_, qd, tau, theta_, qdd);
}

bool plant::step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) {
  ARMADA_INVARIANT(substep.ns() > 0 && dt % substep == 0);
  const std::int64_t count = dt / substep;
  const double h = substep.seconds();
  // Classic RK4 on y = (q, v), y' = (v, a(q, v)); vsum collects the stage velocities.
  for (std::int64_t k = 0; k < count; ++k) {
    bool ok = derivative(q_, qd_, tau, a1_);
    vs_ = qd_ + (0.5 * h) * a1_;
    qs_ = q_ + (0.5 * h) * qd_;
    vsum_ = qd_ + 2.0 * vs_;
    ok = ok && derivative(qs_, vs_, tau, a2_);
    qs_ = q_ + (0.5 * h) * vs_;
    vs_ = qd_ + (0.5 * h) * a2_;
    vsum_ += 2.0 * vs_;
    ok = ok && derivative(qs_, vs_, tau, a3_);
    qs_ = q_ + h * vs_;
    vs_ = qd_ + h * a3_;
    vsum_ += vs_;
    ok = ok && derivative(qs_, vs_, tau, a4_);
    if (!ok) return false;
    qs_ = q_ + (h / 6.0) * vsum_;
    vs_ = qd_ + (h / 6.0) * (a1_ + 2.0 * a2_ + 2.0 * a3_ + a4_);
    if (!qs_.allFinite() || !vs_.allFinite() || vs_.lpNorm<Eigen::Infinity>() > max_speed) return false;
    q_.swap(qs_);
    qd_.swap(vs_);
  }
  return true;
}

}  // namespace armada
