#pragma once
/// Plant engines by name: builds the plant a follower's `plant_spec` asks for (builtin RK4
/// or MuJoCo) behind the core's `plant_engine` interface. `make_plant` has the signature of
/// `plant_factory` (simulator.hpp): set `simulation_config::make_plant = make_plant`.
#include <memory>
#include <string>

#include "armada/plant.hpp"
#include "armada/plant_registry.hpp"
#include "armada/simulator.hpp"

namespace armada {

/// Every plant engine armada has (builtin RK4; MuJoCo with RK4, Euler, implicit and model
/// files) and its law-plugin loader (libs/laws), for the scenario parser,
/// simulation_config::make_plant and simulation_config::make_law.
const plant_registry& plant_engines();

/// The plant of follower `s` (engine, model, integrator from s.plant; true parameters from
/// s.arm; start at s.q0, s.qd0) for `model` (its lengths and gravity; must outlive the
/// plant). Throws input_error naming the follower for a spec that cannot be built (a model
/// file that is missing, broken or not this arm: see check_plant).
std::unique_ptr<plant_engine> make_plant(const follower_setup& s, const planar_arm& model);

/// What the scenario checks without running: builtin engine with RK4 only and no model;
/// MuJoCo: the generated model compiles, or the user's MJCF loads and is the arm's chain
/// (mujoco::check_chain: hinge joints only, no free bodies, `links` count and lengths).
/// Throws input_error with the model file's name, the joint and the values.
void check_plant(const follower_setup& s, const planar_arm& model);

/// The MJCF generated for follower `s` (what a MuJoCo plant without `plant.model` runs):
/// timestep `substep`, the follower's integrator and `model`'s gravity. Throws input_error.
std::string generated_mjcf(const follower_setup& s, const planar_arm& model, sim_duration substep);

}  // namespace armada
