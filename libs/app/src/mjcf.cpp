#include <fstream>
#include <ostream>

#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/plants.hpp"
#include "armada/scenario.hpp"

namespace armada {

int mjcf_command(const mjcf_command_options& o, std::ostream& out) {
  const scenario sc = load_scenario(o.scenario_path, std::nullopt, plant_engines());
  const auto count = static_cast<int>(sc.sim.followers.size());
  if (o.follower < 1 || o.follower > count)
    throw input_error("--follower: the scenario has followers 1.." + std::to_string(count) + ", got " + std::to_string(o.follower));
  const follower_setup& f = sc.sim.followers[static_cast<std::size_t>(o.follower - 1)];
  const planar_arm model(link_lengths(f.arm), sc.sim.gravity);
  const std::string xml = generated_mjcf(f, model, sc.sim.substep);
  {
    std::ofstream file(o.out_file, std::ios::binary);
    if (!file) throw std::runtime_error(o.out_file + ": cannot open for writing");
    file << xml;
    if (!file.flush()) throw std::runtime_error(o.out_file + ": cannot write");
  }
  out << "wrote " << o.out_file << ": follower " << f.id << " of " << sc.name << " (" << f.arm.links.size()
      << " links, timestep " << sc.sim.substep.seconds() << " s, integrator " << to_string(f.plant.integrator) << ")\n";
  if (f.plant.engine == plant_engine_kind::mujoco && !f.plant.model.empty())
    out << "note: this follower's plant runs " << f.plant.model << ", not the generated model\n";
  return 0;
}

}  // namespace armada
