#include "armada/controller.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "armada/error.hpp"

namespace armada {

double sigma_min_2xn(const Eigen::Ref<const Eigen::MatrixXd>& J) {
  Eigen::Matrix2d A;
  A.noalias() = J * J.transpose();
  const double half_tr = 0.5 * (A(0, 0) + A(1, 1));
  const double half_diff = 0.5 * (A(0, 0) - A(1, 1));
  const double lam_min = half_tr - std::sqrt(half_diff * half_diff + A(0, 1) * A(0, 1));
  return std::sqrt(std::max(lam_min, 0.0));
}

void pseudo_inverse_and_rate(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::MatrixXd>& Jd,
                             double lambda2, Eigen::Ref<Eigen::MatrixXd> Jp, Eigen::Ref<Eigen::MatrixXd> Jpd,
                             Eigen::Ref<Eigen::MatrixXd> scratch) {
  Eigen::Matrix2d A;
  A.noalias() = J * J.transpose();
  A(0, 0) += lambda2;
  A(1, 1) += lambda2;
  const Eigen::Matrix2d Ainv = A.inverse();
  Jp.noalias() = J.transpose() * Ainv;
  Eigen::Matrix2d Adot;
  Adot.noalias() = Jd * J.transpose();
  Adot += Adot.transpose().eval();
  scratch = Jd.transpose();
  scratch.noalias() -= Jp * Adot;
  Jpd.noalias() = scratch * Ainv;
}

void controller_output::set_zero(int n, int np) {
  tau.setZero(n);
  theta_hat_dot.setZero(np);
  s.setZero(n);
  p.setZero(n);
  pd.setZero(n);
  x.setZero();
  xdot.setZero();
  e.setZero();
  eps.setZero();
}

Eigen::Vector2d neighbourhood_error(const controller_input& in, controller_output& o) {
  const leader_sample& L = in.leader;
  o.e = o.x - L.x;
  o.eps = in.leader_weight * o.e;
  Eigen::Vector2d epsd = in.leader_weight * (o.xdot - L.xd);
  for (const neighbour_state& nb : in.neighbours) {
    o.eps += nb.weight * (o.x - nb.x);
    epsd += nb.weight * (o.xdot - nb.xd);
  }
  return epsd;
}

bool clamp_torque(Eigen::Ref<Eigen::VectorXd> tau, double limit) {
  bool clamped = false;
  for (Eigen::Index k = 0; k < tau.size(); ++k) {
    const double c = std::clamp(tau[k], -limit, limit);
    clamped = clamped || c != tau[k];
    tau[k] = c;
  }
  return clamped;
}

adaptive_controller::adaptive_controller(const planar_arm& model, controller_config config, Eigen::VectorXd theta_hat0)
    : model_(&model), cfg_(std::move(config)), theta_hat_(std::move(theta_hat0)), ws_(model) {
  const int n = model.dof();
  const int np = model.num_params();
  if (theta_hat_.size() != np)
    throw input_error("controller: theta_hat has " + std::to_string(theta_hat_.size()) + " entries, expected " + std::to_string(np));
  if (!theta_hat_.allFinite()) throw input_error("controller: theta_hat must be finite");
  if (cfg_.adaptation_gain.size() == 0) cfg_.adaptation_gain = Eigen::VectorXd::Constant(np, 1.0 / 8.5);
  if (cfg_.adaptation_gain.size() != np)
    throw input_error("controller: adaptation_gain has " + std::to_string(cfg_.adaptation_gain.size()) +
                      " entries, expected " + std::to_string(np));
  if (!cfg_.adaptation_gain.allFinite() || (cfg_.adaptation_gain.array() < 0.0).any())
    throw input_error("controller: adaptation_gain must be finite and >= 0");
  auto nonneg = [](double v, const char* what) {
    if (!std::isfinite(v) || v < 0.0) throw input_error(std::string("controller: ") + what + " must be finite and >= 0, got " + std::to_string(v));
  };
  nonneg(cfg_.kp, "kp");
  nonneg(cfg_.ks, "ks");
  nonneg(cfg_.damping, "damping");
  nonneg(cfg_.singular_threshold, "singular_threshold");
  if (std::isnan(cfg_.torque_limit) || cfg_.torque_limit <= 0.0) throw input_error("controller: torque_limit must be > 0");
  gamma_inv_ = cfg_.adaptation_gain;
  subtask_ = make_subtask(cfg_.subtask, n);

  out_.set_zero(n, np);
  J_.setZero(2, n);
  Jd_.setZero(2, n);
  Jp_.setZero(n, 2);
  Jpd_.setZero(n, 2);
  tmp_n2_.setZero(n, 2);
  N_.setZero(n, n);
  Y_.setZero(n, np);
  phi_.setZero(n);
  phid_.setZero(n);
  tmp_n_.setZero(n);
}

const controller_output& adaptive_controller::compute(const controller_input& in) {
  const int n = model_->dof();
  ARMADA_INVARIANT(in.q.size() == n && in.qd.size() == n);
  controller_output& o = out_;

  ws_.set_angles(in.q);
  forward_kinematics(ws_, o.x);
  jacobian(ws_, J_);
  jacobian_dot(ws_, in.qd, Jd_);
  o.xdot = J_.lazyProduct(in.qd);  // small products: coefficient-based, not gemv

  // Neighbourhood error and its rate (eq. 6).
  const leader_sample& L = in.leader;
  const Eigen::Vector2d epsd = neighbourhood_error(in, o);
  const Eigen::Vector2d v = L.xd - o.eps;
  const Eigen::Vector2d vd = L.xdd - epsd;

  // Pseudo-inverse with optional damping.
  o.sigma_min = sigma_min_2xn(J_);
  double lambda2 = cfg_.damping * cfg_.damping;
  o.singular = o.sigma_min < cfg_.singular_threshold;
  if (o.singular) lambda2 = std::max(lambda2, cfg_.singular_threshold * cfg_.singular_threshold);
  pseudo_inverse_and_rate(J_, Jd_, lambda2, Jp_, Jpd_, tmp_n2_);

  // Sub-task and reference velocity p, pdot (eq. 6).
  subtask_->evaluate(in.q, in.qd, phi_, phid_);
  N_.setIdentity();
  N_.noalias() -= Jp_ * J_;
  o.p = Jp_.lazyProduct(v);
  o.p += N_.lazyProduct(phi_);
  Eigen::Vector2d Jphi, Jdphi, Jphid;
  Jphi.noalias() = J_ * phi_;
  Jdphi.noalias() = Jd_ * phi_;
  Jphid.noalias() = J_ * phid_;
  o.pd = phid_;
  o.pd.noalias() += Jp_ * vd;
  o.pd.noalias() += Jpd_ * v;
  o.pd.noalias() -= Jpd_ * Jphi;
  o.pd.noalias() -= Jp_ * Jdphi;
  o.pd.noalias() -= Jp_ * Jphid;
  o.s = in.qd - o.p;

  // Torque (eq. 9) and adaptive law (eq. 10).
  regressor(ws_, in.qd, o.p, o.pd, Y_);
  o.tau = Y_.lazyProduct(theta_hat_);
  switch (cfg_.term) {
    case torque_term::paper: o.tau -= cfg_.kp * J_.transpose().lazyProduct(o.e); break;
    case torque_term::local: o.tau -= cfg_.kp * J_.transpose().lazyProduct(o.eps); break;
    case torque_term::none: break;
  }
  if (cfg_.ks != 0.0) o.tau -= cfg_.ks * o.s;
  o.saturated = clamp_torque(o.tau, cfg_.torque_limit);
  if (cfg_.adapt) {
    o.theta_hat_dot = Y_.transpose().lazyProduct(o.s);
    o.theta_hat_dot = -(gamma_inv_.array() * o.theta_hat_dot.array()).matrix();
  } else {
    o.theta_hat_dot.setZero();
  }
  tmp_n_ = in.qd - phi_;
  o.subtask_error = N_.lazyProduct(tmp_n_).norm();
  return o;
}

void adaptive_controller::adapt(sim_duration dt) {
  if (cfg_.adapt) theta_hat_ += dt.seconds() * out_.theta_hat_dot;
}

}  // namespace armada
