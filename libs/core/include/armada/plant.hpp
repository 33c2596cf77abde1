#pragma once
/// Robot dynamics integrators (eq. 1). A plant engine holds one arm's (q, qd) and
/// integrates it under a torque held constant over the exchange step (zero-order hold).
/// `plant` is armada's own engine (fixed-step RK4 on the planar-arm model); others (MuJoCo,
/// libs/mujoco) implement `plant_engine` elsewhere and are chosen per follower by a
/// `plant_spec`. A plant knows nothing of any controller.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>

#include "armada/planar_arm.hpp"
#include "armada/sim_time.hpp"

namespace armada {

/// Which engine integrates a follower's arm (scenario key `plant.engine`).
enum class plant_engine_kind { builtin, mujoco };
/// The integration scheme (scenario key `plant.integrator`). The builtin engine has RK4
/// only; MuJoCo has all three (its mjINT_RK4, mjINT_EULER, mjINT_IMPLICIT).
enum class plant_integrator { rk4, euler, implicit };

/// One follower's plant: engine, optional model file and integrator. Plain data; the
/// scenario parser validates it and libs/plants builds the engine from it.
struct plant_spec {
  plant_engine_kind engine = plant_engine_kind::builtin;
  /// MJCF file of the arm (engine mujoco only; a path as given or resolved by the
  /// scenario parser). Empty: the model is generated from the follower's `links`.
  std::string model;
  plant_integrator integrator = plant_integrator::rk4;
};

/// "builtin" / "mujoco"; "RK4" / "Euler" / "implicit" (the scenario's spelling).
const char* to_string(plant_engine_kind e);
const char* to_string(plant_integrator i);

/// What integrates one arm. Call order: construct (in a valid state), then step / reset
/// in any order. The per-step path must not allocate.
class plant_engine {
public:
  virtual ~plant_engine() = default;
  /// Integrates over `dt` in sub-steps of `substep` (dt a multiple of substep) with `tau`
  /// (size dof(), [N m]) held. Returns false, leaving the state at the last good sub-step,
  /// if the state stops being finite or |qd| exceeds `plant::max_speed` (engines may
  /// detect more, e.g. a mass matrix that is not positive definite).
  virtual bool step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) = 0;
  /// Joint angles [rad] and velocities [rad/s], size dof(); stable references.
  virtual const Eigen::VectorXd& q() const = 0;
  virtual const Eigen::VectorXd& qd() const = 0;
  /// Replaces the state. Throws input_error on wrong sizes or non-finite values.
  virtual void reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) = 0;
  virtual int dof() const = 0;

protected:
  plant_engine() = default;
  plant_engine(const plant_engine&) = default;
  plant_engine& operator=(const plant_engine&) = default;
};

/// armada's own engine: the planar-arm model with the true Theta, classic RK4.
class plant final : public plant_engine {
public:
  /// Throws input_error on wrong sizes or non-finite values.
  plant(const planar_arm& model, Eigen::VectorXd theta, Eigen::VectorXd q0, Eigen::VectorXd qd0);

  /// Integrates over `dt` in sub-steps of `substep` (dt must be a multiple) with `tau`
  /// held. Returns false, leaving the state at the last good sub-step, if the state
  /// stops being finite, |qd| exceeds `max_speed` or M is not positive definite.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) override;

  const Eigen::VectorXd& q() const override { return q_; }
  const Eigen::VectorXd& qd() const override { return qd_; }
  int dof() const override { return model_->dof(); }
  const Eigen::VectorXd& theta() const { return theta_; }
  const planar_arm& model() const { return *model_; }
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) override;

  /// Joint speed regarded as divergence [rad/s].
  static constexpr double max_speed = 1e4;

private:
  const planar_arm* model_;
  Eigen::VectorXd theta_, q_, qd_;
  arm_workspace ws_;
  Eigen::VectorXd a1_, a2_, a3_, a4_, qs_, vs_, vsum_;
};

struct follower_setup;  // simulator.hpp

/// Builds the plant of one follower from its setup (arm, plant spec, q0, qd0) and the
/// model made of it (lengths and gravity; it outlives the plant). Throws input_error for
/// a spec it cannot build. libs/plants' `make_plant` is one; `simulation_config::make_plant`
/// and `plant_node` take one.
using plant_factory = std::function<std::unique_ptr<plant_engine>(const follower_setup&, const planar_arm&)>;

/// The builtin engine for a follower whose `plant.engine` is builtin (RK4); throws
/// input_error for any other engine or integrator (naming the follower). Defined with the
/// simulator.
std::unique_ptr<plant_engine> make_builtin_plant(const follower_setup& s, const planar_arm& model);

}  // namespace armada
