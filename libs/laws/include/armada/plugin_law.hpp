#pragma once
/// `law: plugin`: a controller law from a shared library with the C ABI of
/// include/armada/law_plugin.h, loaded with dlopen, behind the core's controller_law.
#include <memory>

#include "armada/law.hpp"
#include "armada/plant_registry.hpp"

namespace armada {

/// The law of follower `s` (s.law == plugin) from its library, on `model`. Throws
/// input_error naming the library and the follower if the library does not load, lacks
/// the entry symbol, is of another ABI version, has a function missing or refuses its
/// config. The law throws std::runtime_error (naming them too) when the plugin reports an
/// error or a torque that is not finite.
std::unique_ptr<controller_law> make_plugin_law(const planar_arm& model, const follower_setup& s);

/// The loader for plant_registry::set_law_plugins: check builds and drops one instance.
law_plugin_loader plugin_law_loader();

}  // namespace armada
