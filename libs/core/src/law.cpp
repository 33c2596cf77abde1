// The laws behind controller_law (law.hpp): the paper's adaptive law and a PD baseline.
#include "armada/law.hpp"

#include <algorithm>
#include <cmath>

#include "armada/error.hpp"
#include "armada/simulator.hpp"

namespace armada {

const char* to_string(law_kind k) { return k == law_kind::paper ? "paper" : "pd"; }

namespace {

/// The paper's law: adaptive_controller (eqs. 6, 9, 10) and its Theta_hat.
class paper_law final : public controller_law {
public:
  paper_law(const planar_arm& model, const controller_config& c, const Eigen::VectorXd& theta_hat0)
      : ctrl_(model, c, theta_hat0), theta_hat0_(theta_hat0) {
    for (int k = 0; k < model.num_params(); ++k) names_.push_back("theta_hat[" + std::to_string(k) + "]");
  }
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
    out_.tau.setZero(n);
    out_.theta_hat_dot.resize(0);
    out_.s.setZero(n);
    out_.p.setZero(n);
    out_.pd.setZero(n);
    out_.x.setZero();
    out_.xdot.setZero();
    out_.e.setZero();
    out_.eps.setZero();
    J_.setZero(2, n);
    g_.setZero(n);
  }
  law_kind kind() const override { return law_kind::pd; }

  const controller_output& compute(const controller_input& in) override {
    controller_output& o = out_;
    ws_.set_angles(in.q);
    forward_kinematics(ws_, o.x);
    jacobian(ws_, J_);
    o.xdot = J_.lazyProduct(in.qd);
    const leader_sample& L = in.leader;
    o.e = o.x - L.x;
    o.eps = in.leader_weight * o.e;
    Eigen::Vector2d epsd = in.leader_weight * (o.xdot - L.xd);
    for (const neighbour_state& nb : in.neighbours) {
      o.eps += nb.weight * (o.x - nb.x);
      epsd += nb.weight * (o.xdot - nb.xd);
    }
    o.sigma_min = sigma_min_2xn(J_);
    o.singular = false;
    const Eigen::Vector2d f = -(cfg_.kp * o.eps + cfg_.kd * epsd);
    o.tau = J_.transpose().lazyProduct(f);
    o.tau -= cfg_.joint_damping * in.qd;
    if (cfg_.gravity_compensation) {  // G(q) of the nominal parameters
      gravity_vector(ws_, nominal_, g_);
      o.tau += g_;
    }
    o.saturated = false;
    for (Eigen::Index k = 0; k < o.tau.size(); ++k) {
      const double c = std::clamp(o.tau[k], -cfg_.torque_limit, cfg_.torque_limit);
      o.saturated = o.saturated || c != o.tau[k];
      o.tau[k] = c;
    }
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
  }
  throw input_error("unknown controller law");
}

}  // namespace armada
