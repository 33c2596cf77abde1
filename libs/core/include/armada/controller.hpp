#pragma once
/// The paper's distributed adaptive task-space law for follower i.
///
/// Redundant arms (n > m), eqs. (6), (9), (10):
///   eps   = sum_j a_ij (x_i - x_j) + b_i (x_i - x_d)          neighbourhood error
///   v     = xd_d - eps,  vdot = xdd_d - epsdot
///   p     = J+ v + (I - J+ J) phi
///   pdot  = J+ vdot + dJ+ v + phidot - dJ+ J phi - J+ Jdot phi - J+ J phidot
///   s     = qd - p
///   tau   = Y(q, qd, p, pdot) Theta_hat - kp J^T e_term - Ks s
///   dTheta_hat/dt = -Gamma^-1 Y^T s
/// with J+ = J^T (J J^T + lambda^2 I)^-1 and, from docs/paper-errata.md E3,
/// dJ+/dt = [Jdot^T - J+ (Jdot J^T + J Jdot^T)] (J J^T + lambda^2 I)^-1.
/// For non-redundant arms (n = m = 2, eqs. (16), (17)) J+ = J^-1 and I - J+ J = 0, so the
/// same code is the non-redundant law.
///
/// e_term is x_i - x_d for `paper` (eq. 9 as printed, P = kp I), eps for `local`, 0 for
/// `none`. The controller knows the arm's geometry (planar_arm) but never the plant.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <span>

#include "armada/leader.hpp"
#include "armada/planar_arm.hpp"
#include "armada/sim_time.hpp"
#include "armada/subtask.hpp"

namespace armada {

enum class torque_term { paper, local, none };

/// J+ = J^T A^-1 and dJ+/dt = [Jdot^T - J+ Adot] A^-1, with A = J J^T + lambda2 I and
/// Adot = Jdot J^T + J Jdot^T (docs/paper-errata.md E3). J, Jdot: 2 x n; Jp, Jpd, scratch: n x 2.
/// No allocation.
void pseudo_inverse_and_rate(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::MatrixXd>& Jdot,
                             double lambda2, Eigen::Ref<Eigen::MatrixXd> Jp, Eigen::Ref<Eigen::MatrixXd> Jpd,
                             Eigen::Ref<Eigen::MatrixXd> scratch);

/// Smallest singular value of a 2 x n matrix, from the closed-form eigenvalues of J J^T.
double sigma_min_2xn(const Eigen::Ref<const Eigen::MatrixXd>& J);

struct controller_config {
  torque_term term = torque_term::paper;
  double kp = 9.5;                  ///< P_ii: gain of the task-space term [N/m]
  bool adapt = true;                ///< integrate the adaptive law
  Eigen::VectorXd adaptation_gain;  ///< diagonal of Gamma^-1 (size num_params); empty = 1/8.5
  double ks = 0.0;                  ///< extra feedback -Ks s [N m s/rad]
  double damping = 0.0;             ///< damped least squares lambda [m]; 0 = plain pseudo-inverse
  double singular_threshold = 1e-6; ///< sigma_min(J) below this: lambda raised to it, reported
  double torque_limit = std::numeric_limits<double>::infinity();  ///< |tau_k| clamp [N m]
  subtask_config subtask;
};

/// What follower i knows of one neighbour j at this step.
struct neighbour_state {
  double weight = 0.0;  ///< a_ij
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Vector2d xd = Eigen::Vector2d::Zero();
};

struct controller_input {
  Eigen::Ref<const Eigen::VectorXd> q;
  Eigen::Ref<const Eigen::VectorXd> qd;
  std::span<const neighbour_state> neighbours;
  leader_sample leader;       ///< x_d, xd_d, xdd_d as used by the law
  double leader_weight = 0.0; ///< b_i
};

struct controller_output {
  Eigen::VectorXd tau;            ///< n
  Eigen::VectorXd theta_hat_dot;  ///< num_params
  Eigen::VectorXd s;              ///< n
  Eigen::VectorXd p, pd;          ///< n
  Eigen::Vector2d x, xdot;        ///< own end effector
  Eigen::Vector2d e;              ///< x - x_d
  Eigen::Vector2d eps;            ///< neighbourhood error
  double sigma_min = 0.0;         ///< smallest singular value of J
  double subtask_error = 0.0;     ///< |(I - J+ J)(qd - phi)|
  bool singular = false;          ///< sigma_min < singular_threshold at this step
  bool saturated = false;         ///< a torque was clamped

  /// Everything zero, for an arm of n joints and a law of np parameters (its Theta_hat_dot).
  void set_zero(int n, int np);
};

/// The neighbourhood error of eq. (6) at the own end-effector state o.x, o.xdot:
/// o.e = x - x_d, o.eps = sum_j a_ij (x - x_j) + b_i (x - x_d); returns its rate epsdot.
Eigen::Vector2d neighbourhood_error(const controller_input& in, controller_output& o);

/// Clamps each entry of tau to [-limit, limit]; true if one was clamped.
bool clamp_torque(Eigen::Ref<Eigen::VectorXd> tau, double limit);

class adaptive_controller {
public:
  /// Throws input_error if the config or theta_hat0 does not fit the model.
  adaptive_controller(const planar_arm& model, controller_config config, Eigen::VectorXd theta_hat0);

  /// Evaluates the law at the inputs. Does not change Theta_hat. No allocation.
  const controller_output& compute(const controller_input& in);
  /// Theta_hat += dt * dTheta_hat/dt from the last compute() (explicit Euler at the exchange step).
  void adapt(sim_duration dt);

  const Eigen::VectorXd& theta_hat() const { return theta_hat_; }
  void set_theta_hat(const Eigen::Ref<const Eigen::VectorXd>& th) { theta_hat_ = th; }
  const controller_output& last() const { return out_; }
  const controller_config& config() const { return cfg_; }
  const planar_arm& model() const { return *model_; }

private:
  const planar_arm* model_;
  controller_config cfg_;
  std::unique_ptr<subtask> subtask_;
  Eigen::VectorXd theta_hat_;
  Eigen::VectorXd gamma_inv_;
  arm_workspace ws_;
  controller_output out_;
  // scratch
  Eigen::MatrixXd J_, Jd_, Jp_, Jpd_, tmp_n2_, N_, Y_;
  Eigen::VectorXd phi_, phid_, tmp_n_;
};

}  // namespace armada
