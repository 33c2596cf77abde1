#include "armada/mujoco/plant.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

#include "armada/error.hpp"
#include "detail.hpp"

namespace armada::mujoco {

namespace {

int mj_integrator(plant_integrator i) {
  switch (i) {
    case plant_integrator::rk4: return mjINT_RK4;
    case plant_integrator::euler: return mjINT_EULER;
    case plant_integrator::implicit: return mjINT_IMPLICIT;
  }
  return mjINT_RK4;
}

}  // namespace

mujoco_plant::mujoco_plant(model m, const planar_arm& arm, plant_integrator integrator, const Eigen::VectorXd& q0,
                           const Eigen::VectorXd& qd0)
    : model_(std::move(m)), chain_(check_chain(model_, arm)) {
  detail::install_handlers();
  mjModel* mm = model_.get();
  mm->opt.integrator = mj_integrator(integrator);
  mm->opt.gravity[0] = arm.gravity()[0];
  mm->opt.gravity[1] = arm.gravity()[1];
  mm->opt.gravity[2] = 0.0;
  mm->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_ACTUATION | mjDSBL_SENSOR;
  if (mm->nu > 0 || mm->neq > 0)
    detail::logger().info("{}: its {} actuators and {} equality constraints are not used (torques come from the controller)",
                          model_.source(), mm->nu, mm->neq);
  d_ = mj_makeData(mm);
  if (!d_) throw input_error(model_.source() + ": MuJoCo could not allocate the model's data");
  const int n = arm.dof();
  q_.setZero(n);
  qd_.setZero(n);
  saved_qpos_.setZero(mm->nq);
  saved_qvel_.setZero(mm->nv);
  saved_act_.setZero(mm->na);
  try {
    reset(q0, qd0);
  } catch (...) {
    mj_deleteData(d_);
    throw;
  }
}

mujoco_plant::~mujoco_plant() {
  if (d_) mj_deleteData(d_);
}

void mujoco_plant::reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const Eigen::Index n = q_.size();
  if (q.size() != n || qd.size() != n)
    throw input_error("plant: q and qd need " + std::to_string(n) + " entries, got " + std::to_string(q.size()) + " and " +
                      std::to_string(qd.size()));
  if (!q.allFinite() || !qd.allFinite()) throw input_error("plant: initial state must be finite");
  const mjModel* m = model_.get();
  mj_resetData(m, d_);
  for (Eigen::Index a = 0; a < n; ++a) {
    d_->qpos[chain_.qpos[static_cast<std::size_t>(a)]] = q[a];
    d_->qvel[chain_.dofs[static_cast<std::size_t>(a)]] = qd[a];
  }
  q_ = q;
  qd_ = qd;
}

bool mujoco_plant::step(const Eigen::Ref<const Eigen::VectorXd>& tau, sim_duration dt, sim_duration substep) {
  ARMADA_INVARIANT(substep.ns() > 0 && dt % substep == 0);
  ARMADA_INVARIANT(tau.size() == q_.size());
  mjModel* m = model_.get();
  m->opt.timestep = substep.seconds();
  const Eigen::Index n = q_.size();
  const auto* qa = chain_.qpos.data();
  const auto* va = chain_.dofs.data();
  for (Eigen::Index a = 0; a < n; ++a) d_->qfrc_applied[va[a]] = tau[a];
  const std::int64_t count = dt / substep;
  for (std::int64_t k = 0; k < count; ++k) {
    for (int i = 0; i < m->nq; ++i) saved_qpos_[i] = d_->qpos[i];
    for (int i = 0; i < m->nv; ++i) saved_qvel_[i] = d_->qvel[i];
    for (int i = 0; i < m->na; ++i) saved_act_[i] = d_->act[i];
    const mjtNum saved_time = d_->time;
    // MuJoCo resets the whole state when it meets a bad qpos, qvel or qacc (and warns).
    for (int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC}) d_->warning[w].number = 0;
    mj_step(m, d_);
    bool ok = d_->warning[mjWARN_BADQPOS].number == 0 && d_->warning[mjWARN_BADQVEL].number == 0 &&
              d_->warning[mjWARN_BADQACC].number == 0;
    for (Eigen::Index a = 0; ok && a < n; ++a)
      ok = std::isfinite(d_->qpos[qa[a]]) && std::abs(d_->qvel[va[a]]) <= plant::max_speed;  // NaN fails too
    if (!ok) {
      for (int i = 0; i < m->nq; ++i) d_->qpos[i] = saved_qpos_[i];
      for (int i = 0; i < m->nv; ++i) d_->qvel[i] = saved_qvel_[i];
      for (int i = 0; i < m->na; ++i) d_->act[i] = saved_act_[i];
      d_->time = saved_time;
      for (Eigen::Index a = 0; a < n; ++a) {
        q_[a] = d_->qpos[qa[a]];
        qd_[a] = d_->qvel[va[a]];
      }
      return false;
    }
  }
  for (Eigen::Index a = 0; a < n; ++a) {
    q_[a] = d_->qpos[qa[a]];
    qd_[a] = d_->qvel[va[a]];
  }
  return true;
}

}  // namespace armada::mujoco
