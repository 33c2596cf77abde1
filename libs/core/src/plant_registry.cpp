#include "armada/plant_registry.hpp"

#include <algorithm>

#include "armada/error.hpp"
#include "armada/simulator.hpp"

namespace armada {

plant_registry& plant_registry::add(plant_engine_entry e) {
  entries_.erase(std::remove_if(entries_.begin(), entries_.end(),
                                [&](const plant_engine_entry& x) { return x.kind == e.kind || x.name == e.name; }),
                 entries_.end());
  entries_.push_back(std::move(e));
  return *this;
}

const plant_engine_entry* plant_registry::find(std::string_view name) const {
  for (const auto& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

const plant_engine_entry* plant_registry::find(plant_engine_kind kind) const {
  for (const auto& e : entries_)
    if (e.kind == kind) return &e;
  return nullptr;
}

std::string plant_registry::names() const {
  std::string out;
  for (const auto& e : entries_) {
    if (!out.empty()) out.append(", ");
    out.append(e.name);
  }
  return out;
}

plant_factory plant_registry::factory() const {
  return [engines = *this](const follower_setup& s, const planar_arm& model) -> std::unique_ptr<plant_engine> {
    const plant_engine_entry* e = engines.find(s.plant.engine);
    if (!e || !e->make) {
      std::string msg = "follower ";
      msg.append(std::to_string(s.id)).append(": plant engine ").append(to_string(s.plant.engine));
      msg.append(" is not available in this program (it has: ").append(engines.names()).append(")");
      throw input_error(msg);
    }
    return e->make(s, model);
  };
}

law_factory plant_registry::laws() const {
  return [make = plugins_.make](const planar_arm& model, const follower_setup& s) -> std::unique_ptr<controller_law> {
    if (s.law == law_kind::plugin && make) return make(model, s);
    return make_law(model, s);  // (refuses a plugin without a loader, naming it)
  };
}

const plant_registry& builtin_plant_registry() {
  static const plant_registry r = [] {
    plant_registry x;
    x.add({plant_engine_kind::builtin, "builtin", {plant_integrator::rk4}, false, {}, make_builtin_plant});
    return x;
  }();
  return r;
}

}  // namespace armada
