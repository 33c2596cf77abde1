#pragma once
// Internal to armada_scenario: the deployment keys' parser, called by parse_scenario.
#include <yaml-cpp/yaml.h>

#include <string>

#include "armada/hosts.hpp"
#include "armada/scenario.hpp"

namespace armada {

/// Reads the top-level keys `hosts`, `dds` and `security` of `root` (each optional).
/// Relative paths are taken from the scenario file's folder. Throws scenario_error.
deployment parse_deployment(const YAML::Node& root, const std::string& file, int n_followers);

}  // namespace armada
