#pragma once
/// MuJoCo as a plant engine: MuJoCo integrates the arm with its own integrator (mj_step),
/// the torque held over the exchange step as generalized forces (qfrc_applied).
#include <Eigen/Core>
#include <cstdint>

#include "armada/mujoco/model.hpp"
#include "armada/plant.hpp"

struct mjData_;

namespace armada::mujoco {

/// One arm integrated by MuJoCo. Deterministic: the same model, state and torques give the
/// same bits on every run. The model's own <option> is overridden: timestep = the
/// sub-step of each step() call, integrator = `integrator`, gravity = the arm's gravity
/// (g1, g2, 0); the constraint solver (contacts, joint limits, equality constraints, dry
/// friction), actuators and sensors are disabled: torques reach the joints as given, and
/// what remains is the multibody dynamics with passive forces (damping, springs).
class mujoco_plant final : public plant_engine {
public:
  /// Takes the model (checked against `arm` with check_chain: throws input_error) and
  /// starts at (q0, qd0) (throws input_error on wrong sizes or non-finite values).
  mujoco_plant(model m, const planar_arm& arm, plant_integrator integrator, const Eigen::VectorXd& q0,
               const Eigen::VectorXd& qd0);
  mujoco_plant(const mujoco_plant&) = delete;
  mujoco_plant& operator=(const mujoco_plant&) = delete;
  ~mujoco_plant() override;

  /// mj_step `dt / substep` times with timestep = substep and qfrc_applied = tau. Returns
  /// false, leaving the state at the last good sub-step, if MuJoCo finds a bad qpos, qvel or
  /// qacc (it would reset the state), the state is not finite or |qd| > plant::max_speed.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) override;
  const Eigen::VectorXd& q() const override { return q_; }
  const Eigen::VectorXd& qd() const override { return qd_; }
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) override;
  int dof() const override { return static_cast<int>(q_.size()); }

  const chain& joints() const { return chain_; }
  /// The raw MuJoCo model and data (for tests and tools; the state is in d->qpos/qvel).
  const mjModel_* raw_model() const { return model_.get(); }
  mjData_* raw_data() { return d_; }

private:
  model model_;
  chain chain_;
  mjData_* d_ = nullptr;
  Eigen::VectorXd q_, qd_;
  Eigen::VectorXd saved_qpos_, saved_qvel_, saved_act_;  // the last good sub-step
};

}  // namespace armada::mujoco
