// Internal to armada_scenario: the parsers of the scenario's sections, called by
// parse_document (scenario.cpp). Each throws scenario_error at the field it refuses.
#pragma once

#include "armada/plant_registry.hpp"
#include "yaml_field.hpp"

namespace armada::scenario_parse {

/// One entry of `followers` (follower_defaults already merged under it); `kp` is P_ii.
/// `engines`: the plant engines `plant` may name (their rules and checks).
follower_setup parse_follower(const field& f, std::uint64_t seed, const Eigen::Vector2d& gravity, double kp, int expected_id,
                              const plant_registry& engines);

/// `faults` without its crashes; `observer`: the followers run the leader observer.
fault_config parse_faults(const field& f, std::uint64_t seed, int n_followers, const Eigen::MatrixXd& adjacency, sim_duration duration,
                          bool observer);

/// `faults.crashes`: the crash schedule, on whole steps.
std::vector<crash_spec> parse_crashes(const field& f, int n_followers, sim_duration step, sim_duration duration);

/// The largest delay a link_fault can give a sample [s].
double worst_delay_seconds(const link_fault& lf);

/// `graph`: the initial graph, its changes and P (sc.sim.adjacency, leader_weights,
/// graph_changes, sc.P; sc.sim.step and duration already read). Returns N.
Eigen::Index parse_graph_section(const field& g, scenario& sc);

}  // namespace armada::scenario_parse
