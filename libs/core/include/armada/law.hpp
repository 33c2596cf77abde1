#pragma once
/// The controller law of one follower behind one interface: built from the arm's geometry
/// and its config, per step it computes the torque from the same inputs (its own joint
/// state, the neighbourhood terms, the leader sample, b_i), integrates its own internal
/// state over the step, resets on a restart, and exposes its internal parameters by name.
/// `follower_node` holds a law through this interface; the simulator and the follower
/// service never know which law it is. The paper's adaptive law (controller.hpp) is one
/// (`law: paper`, the default); `law: pd` is a non-adaptive task-space PD baseline.
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "armada/controller.hpp"

namespace armada {

struct follower_setup;  // simulator.hpp

enum class law_kind { paper, pd };
/// "paper", "pd" (the scenario's spelling).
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

class controller_law {
public:
  virtual ~controller_law() = default;
  virtual law_kind kind() const = 0;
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
/// Throws input_error if its config does not fit the model.
std::unique_ptr<controller_law> make_law(const planar_arm& model, const follower_setup& s);

}  // namespace armada
