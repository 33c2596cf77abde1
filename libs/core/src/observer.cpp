#include "armada/observer.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <string>

#include "armada/error.hpp"

namespace armada {

leader_observer::leader_observer(const exosystem& exo, observer_gains gains, sim_duration dt)
    : exo_(exo), mu_(gains.mu), dt_(dt.seconds()) {
  if (!std::isfinite(mu_) || !(mu_ > 0.0)) throw input_error("the leader observer's gain must be finite and > 0, got " + std::to_string(mu_));
  if (!(dt_ > 0.0)) throw input_error("the leader observer's step must be > 0");
  const int q = exo_.dim();
  if (q < 1 || q > max_exo_states)
    throw input_error("the leader's exosystem has " + std::to_string(q) + " states, the observer takes 1.." + std::to_string(max_exo_states));
  if (exo_.C.cols() != q) throw input_error("the exosystem's C has " + std::to_string(exo_.C.cols()) + " columns, expected " + std::to_string(q));
  if (gains.initial.size() == 0) {
    v_ = exo_vector::Zero(q);
  } else {
    if (gains.initial.size() != q)
      throw input_error("the initial estimate has " + std::to_string(gains.initial.size()) + " entries, the leader's exosystem has " +
                        std::to_string(q) + (q == 1 ? " state" : " states"));
    if (!gains.initial.allFinite()) throw input_error("the initial estimate must be finite");
    v_ = gains.initial;
  }
  phi_ = exo_.transition(dt_);
  u_ = exo_vector::Zero(q);
}

void leader_observer::advance(std::span<const neighbour_estimate> neighbours, const exo_vector* leader, double b) {
  u_.setZero();
  for (const neighbour_estimate& nb : neighbours) {
    ARMADA_INVARIANT(nb.v.size() == v_.size());
    u_ += nb.weight * (nb.v - v_);
  }
  if (leader && b > 0.0) {
    ARMADA_INVARIANT(leader->size() == v_.size());
    u_ += b * (*leader - v_);
  }
  u_ = v_ + (dt_ * mu_) * u_;
  v_.noalias() = phi_ * u_;
}

exo_vector least_norm_state(const exosystem& exo, const Eigen::Vector2d& x) {
  // C^+ x: exact when C has rank 2, the least-squares point otherwise (a constant leader's
  // C is 2 x 1). Runs once, at construction, so the decomposition may allocate.
  const Eigen::MatrixXd C = exo.C;
  const Eigen::VectorXd v = C.completeOrthogonalDecomposition().solve(x);
  return v;
}

double observer_spectral_radius(const Eigen::MatrixXd& H, const Eigen::VectorXd& mu, double dt) {
  ARMADA_INVARIANT(H.rows() == H.cols() && H.rows() == mu.size());
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(H.rows(), H.cols()) - dt * (mu.asDiagonal() * H);
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace armada
