#pragma once
/// The controller law of one follower behind one interface: built from the arm's geometry
/// and its config, per step it computes the torque from the same inputs (its own joint
/// state, the neighbourhood terms, the leader sample, b_i), integrates its own internal
/// state over the step, resets on a restart, and exposes its internal parameters by name.
/// `follower_node` holds a law through this interface; the simulator and the follower
/// service never know which law it is. The paper's adaptive law (controller.hpp) is one
/// (`law: paper`, the default); `law: pd` is a non-adaptive task-space PD baseline;
/// `law: composite` adds prediction-error adaptation; `law: plugin` is a user's shared
/// library behind the C ABI of include/armada/law_plugin.h (loaded by libs/laws).
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "armada/controller.hpp"

namespace armada {

struct follower_setup;  // simulator.hpp

enum class law_kind { paper, pd, composite, plugin };
/// "paper", "pd", "composite", "plugin" (the scenario's spelling).
const char* to_string(law_kind k);

/// `law: pd`: tau = -J^T (kp eps + kd epsdot) - joint_damping qd [+ g_hat(q)], with eps the
/// neighbourhood error (eq. 6) and g_hat the gravity torque of the nominal parameters (the
/// follower's initial Theta_hat) when `gravity_compensation`. No adaptation, no Theta_hat.
struct pd_config {
  double kp = 9.5;             ///< task-space stiffness [N/m] (default: the graph's P_ii)
  double kd = 2.0;             ///< task-space damping [N s/m]
  double joint_damping = 0.5;  ///< [N m s/rad]
  bool gravity_compensation = true;
  double torque_limit = std::numeric_limits<double>::infinity();  ///< |tau_k| clamp [N m]
};

/// `law: composite`: the paper's law (its `controller` keys) with a prediction-error term in
/// the adaptation (docs/laws.md). Over each exchange step [t_k-1, t_k] the arm's dynamics
/// integrate to W_k Theta = tau_k-1 (the torque it applied then), with
///   W_k = (Y_M(q_k, qd_k) - Y_M(q_k-1, qd_k-1)) / dt + (Y_R(k) + Y_R(k-1)) / 2,
///   Y_M Theta = M(q) qd,   Y_R Theta = -C(q, qd)^T qd + G(q) + F qd   (M' = C + C^T),
/// so no joint acceleration is needed. W and tau are low-passed alike (bandwidth `filter`),
/// and the law adds the normalised prediction error to the paper's gradient:
///   Theta_hat' = -Gamma^-1 (Y^T s + gain W_f^T (W_f Theta_hat - tau_f) / (1 + |W_f|^2)).
struct composite_config {
  double gain = 1.0;     ///< weight of the prediction-error term
  double filter = 10.0;  ///< low-pass bandwidth lambda [rad/s] of W and tau
  double start_after = 1.0;  ///< [s] of the law's running before the term is added (the start's transient)
};

/// The regressors the composite law integrates the dynamics with, at the workspace's
/// angles (arm_workspace::set_angles done) and joint velocity qd: YM Theta = M(q) qd and
/// YR Theta = -C(q, qd)^T qd + G(q) + F qd (all n x num_params; `scratch` too). No allocation.
void dynamics_regressors(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> YM,
                         Eigen::Ref<Eigen::MatrixXd> YR, Eigen::Ref<Eigen::MatrixXd> scratch);

/// `law: plugin`: a shared library with the C ABI of include/armada/law_plugin.h.
struct plugin_config {
  std::string library;  ///< its path (resolved against the scenario file's folder)
  std::string config;   ///< the scenario's `config` mapping as YAML text ("" if none)
};

/// What a task-space law starts from, at the inputs' joint state: o.x = f(q), J = J(q),
/// o.xdot = J qd, o.e and o.eps (eq. 6), o.sigma_min = sigma_min(J); returns epsdot. `ws`
/// is the arm's workspace, J 2 x n. No allocation (the PD law and plugins use it).
Eigen::Vector2d task_space_terms(arm_workspace& ws, const controller_input& in, controller_output& o, Eigen::Ref<Eigen::MatrixXd> J);

class controller_law {
public:
  virtual ~controller_law() = default;
  virtual law_kind kind() const = 0;
  /// Its name: "paper", "pd", "composite", or a plugin's own.
  virtual std::string_view name() const { return to_string(kind()); }
  /// Evaluates the law at the inputs; does not change its internal state. No allocation.
  virtual const controller_output& compute(const controller_input& in) = 0;
  /// Integrates its internal state over `dt` from the last compute (a no-op for a law without).
  virtual void advance(sim_duration dt) = 0;
  /// Back to its initial state (a restart).
  virtual void reset() = 0;
  /// Its internal parameters by name ("theta_hat[0]", ...) and their values now (the same
  /// length; empty for a law without).
  virtual const std::vector<std::string>& parameter_names() const = 0;
  virtual const Eigen::VectorXd& parameters() const = 0;
  /// The last output.
  virtual const controller_output& last() const = 0;
};

/// The law follower `s` asks for (s.law) on `model` (its geometry; must outlive the law).
/// Throws input_error if its config does not fit the model, and for `law: plugin`, which
/// needs a loader (libs/laws' make_plugin_law, through simulation_config::make_law).
std::unique_ptr<controller_law> make_law(const planar_arm& model, const follower_setup& s);

/// Builds a follower's law (simulation_config::make_law; empty: make_law).
using law_factory = std::function<std::unique_ptr<controller_law>(const planar_arm& model, const follower_setup& s)>;

}  // namespace armada
