#pragma once
/// The integration error a run accepts at its sub-step (issue #28): the run integrated at
/// sub-step h and again at h / 4, side by side, and per follower the largest deviation of
/// the end effector (|x_h - x_{h/4}|, Euclidean) and of the joints (max_j |q_h - q_{h/4}|)
/// over the steps both computed. For RK4 the error at h is about 256/255 of this deviation
/// (the one at h/4 is 256 times smaller), so it estimates the error of the run at h.
#include <cstdint>
#include <optional>
#include <vector>

#include "armada/simulator.hpp"

namespace armada {

struct substep_deviation {
  int id = 0;
  double max_dx = 0.0;  ///< [m]
  double max_dq = 0.0;  ///< [rad]
  /// Where either run diverged (from there on nothing is compared); none if neither did.
  std::optional<sim_time> diverged;
};

struct substep_check {
  sim_duration substep, reference;  ///< h and h / 4
  sim_duration horizon;             ///< simulated time compared
  std::vector<substep_deviation> followers;
  /// The largest deviation of any follower [m] (the one compared with a tolerance).
  [[nodiscard]] double max_dx() const;
};

/// Runs `cfg` for `horizon` (at most its duration; default the whole run) at its sub-step and
/// at a quarter of it. Throws input_error when the sub-step is not a multiple of 4 ns or the
/// configuration is refused by the simulator.
substep_check check_substep(const simulation_config& cfg, std::optional<sim_duration> horizon = std::nullopt);

/// The same comparison against a run at any `reference` sub-step (a divisor of the step),
/// e.g. the 0.1 ms the presets used before (bench/, docs/performance.md).
substep_check compare_substeps(const simulation_config& cfg, sim_duration reference, std::optional<sim_duration> horizon = std::nullopt);

/// The sub-steps `time.substep: auto` tries, largest first: step / m for m = 1, 2, 4, 5, 8,
/// 10, 16, 20, ... (the divisors of the step whose quarter is a whole number of ns), down
/// to `smallest`.
std::vector<sim_duration> substep_candidates(sim_duration step, sim_duration smallest);

struct substep_choice {
  sim_duration substep;
  std::vector<substep_check> tried;  ///< every check made, in order (the last is the chosen one's)
};

/// The largest candidate whose check over `horizon` stays below `tolerance` [m]. Throws
/// input_error naming the tolerance and the smallest sub-step tried if none does.
substep_choice choose_substep(const simulation_config& cfg, double tolerance, sim_duration horizon, sim_duration smallest);

}  // namespace armada
