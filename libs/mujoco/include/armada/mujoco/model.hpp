#pragma once
/// MuJoCo models of a planar arm: the MJCF generated from a follower's links, a user's MJCF
/// file, and the check that a model is the arm the controller assumes (its kinematics).
///
/// Conventions (planar_arm.hpp, eq. 19): the task plane is MuJoCo's world x-y plane
/// (x1 = x, x2 = y), every hinge axis is +z, at q = 0 the arm lies straight along +y
/// (angles are measured from the +x2 axis), and the tip carries a site `end_effector`.
/// The scenario's gravity (g1, g2) becomes MuJoCo's gravity (g1, g2, 0).
/// MuJoCo's headers are not included here: the raw mjModel is exposed as `mjModel_`.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "armada/planar_arm.hpp"
#include "armada/plant.hpp"

struct mjModel_;

namespace armada::mujoco {

/// What the generated MJCF carries besides the arm.
struct mjcf_options {
  std::string name = "armada-arm";  ///< the model's name
  double timestep = 1e-4;           ///< <option timestep> [s]: the plant's sub-step
  plant_integrator integrator = plant_integrator::rk4;
};

/// The MJCF of arm `p` (n >= 2 links) under `gravity` [m/s^2, task plane]: body `link<a>`
/// with hinge `joint<a>` (axis +z, damping = the viscous friction f_a [N m s/rad]), an
/// explicit <inertial> (mass, com on the link axis, inertia about the centre of mass as
/// I_zz), a capsule for the eye (no contacts: every collision is off), the next body at
/// the link's length along +y, and the site `end_effector` at the tip. Numbers are written
/// in the shortest form that reads back to the same double.
/// Throws input_error for an arm MuJoCo cannot represent (naming the link): MuJoCo refuses
/// a moving body whose inertia about its centre of mass is 0.
std::string generate_mjcf(const arm_params& p, const Eigen::Vector2d& gravity, const mjcf_options& o = {});

/// One compiled MuJoCo model (owns the mjModel). Move-only.
class model {
public:
  /// Loads an MJCF file. Throws input_error "PATH: MuJoCo cannot load the model: <MuJoCo's
  /// message>" if it is missing, not XML or not a valid model.
  static model from_file(const std::string& path);
  /// Compiles MJCF text; `name` stands for the file in errors. Throws input_error.
  static model from_text(const std::string& xml, const std::string& name);

  model(model&& o) noexcept;
  model& operator=(model&& o) noexcept;
  model(const model&) = delete;
  model& operator=(const model&) = delete;
  ~model();

  const mjModel_* get() const { return m_; }
  mjModel_* get() { return m_; }
  /// The file (or the name given to from_text) the model came from.
  const std::string& source() const { return source_; }

private:
  model(mjModel_* m, std::string source) : m_(m), source_(std::move(source)) {}
  mjModel_* m_ = nullptr;
  std::string source_;
};

/// Largest difference [m] between a link length measured from a model and the length in
/// the scenario's `links` that is accepted (the law assumes the kinematics are known).
inline constexpr double length_tolerance = 1e-6;

/// A model's hinge chain, base to tip, as check_chain found it.
struct chain {
  std::vector<int> joints;      ///< MuJoCo joint ids
  std::vector<int> qpos, dofs;  ///< their qpos and qvel addresses
  std::vector<double> lengths;  ///< joint-to-joint (the last: joint to end_effector) at q = 0 [m]
};

/// Checks that `m` is the planar arm `arm` assumes: only hinge joints (a slide, ball or
/// free joint is refused by name; a free joint means a free body), one joint per body,
/// the jointed bodies form one chain with as many joints as `arm` has links, every axis is
/// +z at q = 0, a site `end_effector` exists, and at q = 0 every link points along +y and
/// is as long as arm.lengths() (within `tolerance`). Masses, inertias, damping, armature and
/// welded extra bodies (payloads) may be anything. Throws input_error naming the model's
/// source, the joint and both values.
chain check_chain(const model& m, const planar_arm& arm, double tolerance = length_tolerance);

}  // namespace armada::mujoco
