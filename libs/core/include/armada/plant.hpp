#pragma once
/// Robot dynamics integrator (eq. 1): holds (q, qd) and the true Theta, integrates with
/// fixed-step RK4 under a torque held constant over the exchange step (zero-order hold).
/// The plant knows nothing of any controller.
#include <Eigen/Core>

#include "armada/planar_arm.hpp"
#include "armada/sim_time.hpp"

namespace armada {

class plant {
public:
  /// Throws input_error on wrong sizes or non-finite values.
  plant(const planar_arm& model, Eigen::VectorXd theta, Eigen::VectorXd q0, Eigen::VectorXd qd0);

  /// Integrates over `dt` in sub-steps of `substep` (dt must be a multiple) with `tau`
  /// held. Returns false, leaving the state at the last good sub-step, if the state
  /// stops being finite, |qd| exceeds `max_speed` or M is not positive definite.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep);

  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  const Eigen::VectorXd& theta() const { return theta_; }
  const planar_arm& model() const { return *model_; }
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd);

  /// Joint speed regarded as divergence [rad/s].
  static constexpr double max_speed = 1e4;

private:
  const planar_arm* model_;
  Eigen::VectorXd theta_, q_, qd_;
  arm_workspace ws_;
  Eigen::VectorXd a1_, a2_, a3_, a4_, qs_, vs_, vsum_;
};

}  // namespace armada
