#include "armada/plant.hpp"

#include <cmath>

#include "armada/error.hpp"

namespace armada {

const char* to_string(plant_engine_kind e) { return e == plant_engine_kind::builtin ? "builtin" : "mujoco"; }
const char* to_string(plant_integrator i) {
  switch (i) {
    case plant_integrator::rk4: return "RK4";
    case plant_integrator::euler: return "Euler";
    case plant_integrator::implicit: return "implicit";
  }
  return "?";
}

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

bool plant::step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) {
  ARMADA_INVARIANT(substep.ns() > 0 && dt % substep == 0);
  const std::int64_t count = dt / substep;
  const double h = substep.seconds(), h2 = 0.5 * h, h6 = h / 6.0;
  const Eigen::Index n = q_.size();
  // Classic RK4 on y = (q, v), y' = (v, a(q, v)); vsum collects the stage velocities.
  // Plain loops: for n of 2..6 Eigen's dynamic-size expressions cost more than the math.
  double *q = q_.data(), *v = qd_.data(), *qs = qs_.data(), *vs = vs_.data(), *vsum = vsum_.data();
  const double *a1 = a1_.data(), *a2 = a2_.data(), *a3 = a3_.data(), *a4 = a4_.data();
  const double *tq = tau.data(), *th = theta_.data();
  double *b1 = a1_.data(), *b2 = a2_.data(), *b3 = a3_.data(), *b4 = a4_.data();
  for (std::int64_t k = 0; k < count; ++k) {
    bool ok = forward_dynamics_at(ws_, q, v, tq, th, b1);
    for (Eigen::Index i = 0; i < n; ++i) {
      qs[i] = q[i] + h2 * v[i];
      vs[i] = v[i] + h2 * a1[i];
      vsum[i] = v[i] + 2.0 * vs[i];
    }
    ok = ok && forward_dynamics_at(ws_, qs, vs, tq, th, b2);
    for (Eigen::Index i = 0; i < n; ++i) {
      qs[i] = q[i] + h2 * vs[i];
      vs[i] = v[i] + h2 * a2[i];
      vsum[i] += 2.0 * vs[i];
    }
    ok = ok && forward_dynamics_at(ws_, qs, vs, tq, th, b3);
    for (Eigen::Index i = 0; i < n; ++i) {
      qs[i] = q[i] + h * vs[i];
      vs[i] = v[i] + h * a3[i];
      vsum[i] += vs[i];
    }
    ok = ok && forward_dynamics_at(ws_, qs, vs, tq, th, b4);
    if (!ok) return false;
    bool finite = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      qs[i] = q[i] + h6 * vsum[i];
      vs[i] = v[i] + h6 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
      finite = finite && std::isfinite(qs[i]) && std::abs(vs[i]) <= max_speed;  // NaN fails too
    }
    if (!finite) return false;
    for (Eigen::Index i = 0; i < n; ++i) {
      q[i] = qs[i];
      v[i] = vs[i];
    }
  }
  return true;
}

}  // namespace armada
