// The laws behind controller_law (law.hpp): the paper's adaptive law and a PD baseline.
#include "armada/law.hpp"

#include <algorithm>
#include <cmath>

#include "armada/error.hpp"
#include "armada/limits.hpp"
#include "armada/simulator.hpp"

namespace armada {

const char* to_string(law_kind k) {
  switch (k) {
    case law_kind::paper: return "paper";
    case law_kind::pd: return "pd";
    case law_kind::composite: return "composite";
    case law_kind::plugin: return "plugin";
  }
  return "?";
}

void dynamics_regressors(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> YM,
                         Eigen::Ref<Eigen::MatrixXd> YR, Eigen::Ref<Eigen::MatrixXd> scratch) {
  const planar_arm& m = *ws.model;
  const int n = m.dof();
  // Vectors of the arm's dimension on the stack (at most max_joints): no allocation.
  using small = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, limits::max_joints, 1>;
  const small zero = small::Zero(n);
  small e = zero;
  regressor(ws, zero, zero, zero, YM);  // G (YM holds it until the end)
  YR = YM;
  for (int a = 0; a < n; ++a) {
    YR(a, m.index_friction(a)) += qd[a];  // + F qd
    // - C^T qd: its row a is qd^T (C e_a); C e_a's regressor is Y(q, qd, e_a, 0) - G - F e_a.
    e.setZero();
    e[a] = 1.0;
    regressor(ws, qd, e, zero, scratch);
    scratch -= YM;
    scratch(a, m.index_friction(a)) -= 1.0;
    YR.row(a).noalias() -= qd.transpose() * scratch;
  }
  regressor(ws, zero, zero, qd, scratch);  // M qd + G
  YM = scratch - YM;
}

Eigen::Vector2d task_space_terms(arm_workspace& ws, const controller_input& in, controller_output& o, Eigen::Ref<Eigen::MatrixXd> J) {
  ws.set_angles(in.q);
  forward_kinematics(ws, o.x);
  jacobian(ws, J);
  o.xdot = J.lazyProduct(in.qd);
  const Eigen::Vector2d epsd = neighbourhood_error(in, o);
  o.sigma_min = sigma_min_2xn(J);
  return epsd;
}

namespace {

/// "theta_hat[0]" .. "theta_hat[np-1]": the names of Theta_hat's entries.
std::vector<std::string> theta_hat_names(const planar_arm& model) {
  std::vector<std::string> names;
  for (int k = 0; k < model.num_params(); ++k) names.push_back("theta_hat[" + std::to_string(k) + "]");
  return names;
}

/// The paper's law: adaptive_controller (eqs. 6, 9, 10) and its Theta_hat.
class paper_law final : public controller_law {
public:
  paper_law(const planar_arm& model, const controller_config& c, const Eigen::VectorXd& theta_hat0)
      : ctrl_(model, c, theta_hat0), theta_hat0_(theta_hat0), names_(theta_hat_names(model)) {}
  law_kind kind() const override { return law_kind::paper; }
  const controller_output& compute(const controller_input& in) override { return ctrl_.compute(in); }
  void advance(sim_duration dt) override { ctrl_.adapt(dt); }
  void reset() override { ctrl_.set_theta_hat(theta_hat0_); }
  const std::vector<std::string>& parameter_names() const override { return names_; }
  const Eigen::VectorXd& parameters() const override { return ctrl_.theta_hat(); }
  const controller_output& last() const override { return ctrl_.last(); }

private:
  adaptive_controller ctrl_;
  Eigen::VectorXd theta_hat0_;
  std::vector<std::string> names_;
};

/// The paper's law plus the prediction error of the integrated dynamics (law.hpp,
/// composite_config; derivation in docs/laws.md).
class composite_law final : public controller_law {
public:
  composite_law(const planar_arm& model, const controller_config& c, const composite_config& cc, const Eigen::VectorXd& theta_hat0)
      : ctrl_(model, c, theta_hat0), cc_(cc), theta_hat0_(theta_hat0), names_(theta_hat_names(model)), ws_(model) {
    if (!std::isfinite(cc_.gain) || cc_.gain < 0.0) throw input_error("controller.composite: gain must be finite and >= 0");
    if (!std::isfinite(cc_.filter) || cc_.filter <= 0.0) throw input_error("controller.composite: filter must be finite and > 0");
    if (!std::isfinite(cc_.start_after) || cc_.start_after < 0.0) throw input_error("controller.composite: start_after must be finite and >= 0");
    const int n = model.dof(), np = model.num_params();
    for (Eigen::MatrixXd* m : {&YM_, &YR_, &YM_prev_, &YR_prev_, &W_, &Wf_, &scratch_}) m->setZero(n, np);
    tau_prev_.setZero(n);
    tauf_.setZero(n);
    err_.setZero(n);
    dtheta_.setZero(np);
  }
  law_kind kind() const override { return law_kind::composite; }

  const controller_output& compute(const controller_input& in) override {
    const controller_output& o = ctrl_.compute(in);
    ws_.set_angles(in.q);
    dynamics_regressors(ws_, in.qd, YM_, YR_, scratch_);  // for advance()
    computed_ = true;
    return o;
  }

  void advance(sim_duration dt) override {
    if (!computed_) return;
    computed_ = false;
    const double h = dt.seconds();
    dtheta_ = ctrl_.last().theta_hat_dot;  // the paper's gradient (zero with adapt: false)
    if (have_prev_ && ctrl_.config().adapt) {
      W_ = (YM_ - YM_prev_) / h;
      W_.noalias() += 0.5 * (YR_ + YR_prev_);
      const double a = std::exp(-cc_.filter * h);
      Wf_ = a * Wf_ + (1.0 - a) * W_;
      tauf_ = a * tauf_ + (1.0 - a) * tau_prev_;
      err_.noalias() = Wf_ * ctrl_.theta_hat();
      err_ -= tauf_;
      // From start_after on: in the start's violent transient the one-step identity's
      // quadrature error is large and the prediction error misleads (tried: from 3 filter
      // time constants, 5 of 60 seeds diverged within 0.5 s; from 1 s, none).
      filtered_for_ += h;
      if (filtered_for_ >= cc_.start_after) {
        const double norm = 1.0 + Wf_.squaredNorm();
        dtheta_.noalias() -= (cc_.gain / norm) * (Wf_.transpose() * err_);
      }
    }
    ctrl_.set_theta_hat(ctrl_.theta_hat() + h * dtheta_);
    YM_prev_.swap(YM_);
    YR_prev_.swap(YR_);
    tau_prev_ = ctrl_.last().tau;  // what the plant holds over the next step
    have_prev_ = true;
  }
  void reset() override {
    ctrl_.set_theta_hat(theta_hat0_);
    have_prev_ = computed_ = false;
    filtered_for_ = 0.0;
    Wf_.setZero();
    tauf_.setZero();
  }
  const std::vector<std::string>& parameter_names() const override { return names_; }
  const Eigen::VectorXd& parameters() const override { return ctrl_.theta_hat(); }
  const controller_output& last() const override { return ctrl_.last(); }

private:
  adaptive_controller ctrl_;
  composite_config cc_;
  Eigen::VectorXd theta_hat0_;
  std::vector<std::string> names_;
  arm_workspace ws_;
  Eigen::MatrixXd YM_, YR_, YM_prev_, YR_prev_, W_, Wf_, scratch_;
  Eigen::VectorXd tau_prev_, tauf_, err_, dtheta_;
  bool have_prev_ = false, computed_ = false;
  double filtered_for_ = 0.0;  // [s] since the filters began
};

/// A task-space PD on the neighbourhood error with joint damping and, optionally, gravity
/// compensation from the nominal parameters: a floor for comparisons (it has no model of
/// the arm's inertia and tracks a moving leader with a lag).
class pd_law final : public controller_law {
public:
  pd_law(const planar_arm& model, const pd_config& c, const Eigen::VectorXd& nominal)
      : cfg_(c), nominal_(nominal), ws_(model) {
    auto nonneg = [](double v, const char* what) {
      if (!std::isfinite(v) || v < 0.0) throw input_error(std::string("controller.pd: ") + what + " must be finite and >= 0");
    };
    nonneg(cfg_.kp, "kp");
    nonneg(cfg_.kd, "kd");
    nonneg(cfg_.joint_damping, "joint_damping");
    if (std::isnan(cfg_.torque_limit) || cfg_.torque_limit <= 0.0) throw input_error("controller.pd: torque_limit must be > 0");
    if (cfg_.gravity_compensation && (nominal_.size() != model.num_params() || !nominal_.allFinite()))
      throw input_error("controller.pd: gravity compensation needs finite nominal parameters (initial.theta_hat)");
    const int n = model.dof();
    out_.set_zero(n, 0);  // (no parameters: no Theta_hat_dot)
    J_.setZero(2, n);
    g_.setZero(n);
  }
  law_kind kind() const override { return law_kind::pd; }

  const controller_output& compute(const controller_input& in) override {
    controller_output& o = out_;
    const Eigen::Vector2d epsd = task_space_terms(ws_, in, o, J_);
    o.singular = false;
    const Eigen::Vector2d f = -(cfg_.kp * o.eps + cfg_.kd * epsd);
    o.tau = J_.transpose().lazyProduct(f);
    o.tau -= cfg_.joint_damping * in.qd;
    if (cfg_.gravity_compensation) {  // G(q) of the nominal parameters
      gravity_vector(ws_, nominal_, g_);
      o.tau += g_;
    }
    o.saturated = clamp_torque(o.tau, cfg_.torque_limit);
    o.s = in.qd;  // (no reference velocity: s is the joint velocity)
    o.subtask_error = 0.0;
    return o;
  }
  void advance(sim_duration) override {}
  void reset() override {}
  const std::vector<std::string>& parameter_names() const override { return names_; }
  const Eigen::VectorXd& parameters() const override { return none_; }
  const controller_output& last() const override { return out_; }

private:
  pd_config cfg_;
  Eigen::VectorXd nominal_;
  arm_workspace ws_;
  controller_output out_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd g_, none_;
  std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<controller_law> make_law(const planar_arm& model, const follower_setup& s) {
  switch (s.law) {
    case law_kind::paper: return std::make_unique<paper_law>(model, s.controller, s.theta_hat0);
    case law_kind::pd: return std::make_unique<pd_law>(model, s.pd, s.theta_hat0);
    case law_kind::composite: return std::make_unique<composite_law>(model, s.controller, s.composite, s.theta_hat0);
    case law_kind::plugin:
      throw input_error("follower " + std::to_string(s.id) + ": law plugin (" + s.plugin.library +
                        ") needs a program that loads plugins (libs/laws)");
  }
  throw input_error("unknown controller law");
}

}  // namespace armada
