#pragma once
/// The plant engines a program knows, as data: each engine's scenario name, the
/// integrators it offers, whether it takes a model file, how a follower's plant is checked
/// without running and how it is built. The scenario parser is given a registry and knows
/// no engine itself (so `validate` needs no physics engine it is not given); libs/plants'
/// `plant_engines()` holds every engine armada has (builtin RK4, MuJoCo). Adding an engine
/// is one entry there (docs/architecture.md, "Adding things").
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "armada/law.hpp"
#include "armada/plant.hpp"

namespace armada {

struct plant_engine_entry {
  plant_engine_kind kind = plant_engine_kind::builtin;
  std::string name;                            ///< its scenario spelling (`plant.engine`)
  std::vector<plant_integrator> integrators;   ///< what `plant.integrator` may name (RK4 is the default)
  bool takes_model = false;                    ///< `plant.model: FILE.xml` is allowed
  /// Checks, without running, that follower `s`'s plant can be built for `model` (a model
  /// file that loads and is this arm). Throws input_error. Empty: nothing to check.
  std::function<void(const follower_setup& s, const planar_arm& model)> check;
  plant_factory make;                          ///< builds it (throws input_error)
};

/// How `law: plugin` laws are checked without running and built (libs/laws' dlopen loader,
/// which libs/plants' plant_engines() holds). Unset: a scenario naming one is refused.
struct law_plugin_loader {
  std::function<void(const follower_setup& s, const planar_arm& model)> check;  ///< throws input_error
  law_factory make;
};

class plant_registry {
public:
  /// The plugin loader this program has (the registry holds what the program can build).
  plant_registry& set_law_plugins(law_plugin_loader l) {
    plugins_ = std::move(l);
    return *this;
  }
  const law_plugin_loader& law_plugins() const { return plugins_; }
  /// A factory for simulation_config::make_law: make_law, and plugins by the loader.
  law_factory laws() const;
  /// Adds an engine (a second entry of the same kind or name replaces the first).
  plant_registry& add(plant_engine_entry e);
  const plant_engine_entry* find(std::string_view name) const;
  const plant_engine_entry* find(plant_engine_kind kind) const;
  const std::vector<plant_engine_entry>& entries() const { return entries_; }
  /// "builtin, mujoco".
  std::string names() const;
  /// A factory for simulation_config::make_plant that builds each follower's plant with
  /// its engine's entry (it holds a copy of the registry). Throws input_error naming the
  /// follower for an engine this registry lacks.
  plant_factory factory() const;

private:
  std::vector<plant_engine_entry> entries_;
  law_plugin_loader plugins_;
};

/// The engines of libs/core alone: builtin (RK4, no model file).
const plant_registry& builtin_plant_registry();

}  // namespace armada
