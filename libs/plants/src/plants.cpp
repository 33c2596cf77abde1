#include "armada/plants.hpp"

#include "armada/error.hpp"
#include "armada/mujoco/model.hpp"
#include "armada/mujoco/plant.hpp"
#include "armada/plugin_law.hpp"

namespace armada {

namespace {

std::string generated_name(const follower_setup& s) { return "armada-follower-" + std::to_string(s.id); }

/// The follower's MuJoCo model: its file, or the one generated from its links.
mujoco::model mujoco_model(const follower_setup& s, const planar_arm& model) {
  if (!s.plant.model.empty()) return mujoco::model::from_file(s.plant.model);
  mujoco::mjcf_options o;
  o.name = generated_name(s);
  o.integrator = s.plant.integrator;
  return mujoco::model::from_text(mujoco::generate_mjcf(s.arm, model.gravity(), o), "the model generated for follower " + std::to_string(s.id));
}

}  // namespace

std::unique_ptr<plant_engine> make_plant(const follower_setup& s, const planar_arm& model) {
  if (s.plant.engine == plant_engine_kind::builtin) {
    if (!s.plant.model.empty())
      throw input_error("follower " + std::to_string(s.id) + ": a model file is used by engine mujoco only");
    return make_builtin_plant(s, model);
  }
  try {
    return std::make_unique<mujoco::mujoco_plant>(mujoco_model(s, model), model, s.plant.integrator, s.q0, s.qd0);
  } catch (const input_error& e) {
    throw input_error("follower " + std::to_string(s.id) + ": " + e.what());
  }
}

void check_plant(const follower_setup& s, const planar_arm& model) {
  if (s.plant.engine == plant_engine_kind::builtin) {
    if (!s.plant.model.empty()) throw input_error("a model file is used by engine mujoco only");
    if (s.plant.integrator != plant_integrator::rk4)
      throw input_error(std::string("the builtin engine integrates with RK4 only, not ") + to_string(s.plant.integrator));
    return;
  }
  const mujoco::model m = mujoco_model(s, model);
  mujoco::check_chain(m, model);
}

const plant_registry& plant_engines() {
  static const plant_registry r = [] {
    plant_registry x = builtin_plant_registry();
    plant_engine_entry mj;
    mj.kind = plant_engine_kind::mujoco;
    mj.name = "mujoco";
    mj.integrators = {plant_integrator::rk4, plant_integrator::euler, plant_integrator::implicit};
    mj.takes_model = true;
    mj.check = check_plant;
    mj.make = make_plant;
    x.add(std::move(mj));
    x.set_law_plugins(plugin_law_loader());  // law: plugin (libs/laws, dlopen)
    return x;
  }();
  return r;
}

std::string generated_mjcf(const follower_setup& s, const planar_arm& model, sim_duration substep) {
  mujoco::mjcf_options o;
  o.name = generated_name(s);
  o.timestep = substep.seconds();
  o.integrator = s.plant.integrator;
  const std::string xml = mujoco::generate_mjcf(s.arm, model.gravity(), o);
  const mujoco::model m = mujoco::model::from_text(xml, "the model generated for follower " + std::to_string(s.id));
  mujoco::check_chain(m, model);  // what MuJoCo compiled is the arm
  return xml;
}

}  // namespace armada
