#pragma once
/// Scenario files (YAML): one plain struct, parsed and validated in one place.
/// Every error names the file, the line, the field path and the offending value; unknown
/// keys are errors. The schema is documented in docs/scenario-format.md.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "armada/hosts.hpp"
#include "armada/plant_registry.hpp"
#include "armada/simulator.hpp"

namespace armada {

/// A scenario file that cannot be used. what() reads "FILE:LINE:COL: PATH: problem".
class scenario_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
  /// Set when the file was refused because a graph has no directed spanning tree rooted
  /// at the leader: that graph's field path ("graph", "graph.changes[1]", ...) and the
  /// 0-based indices of the followers it cannot reach.
  struct unreachable_followers {
    std::string graph;
    std::vector<int> followers;
  };
  std::optional<unreachable_followers> no_spanning_tree;
};

enum class time_mode { lockstep, realtime };

/// A scheduled crash (`faults.crashes`): the service dies after its step kill_step - 1,
/// before anything of step kill_step is written, and joins again at restart_step (none:
/// it stays dead). Steps, so that a lockstep crash run is as exact as a clean one; in
/// realtime the same steps fall at their wall-clock ticks (docs/faults.md).
struct crash_spec {
  std::string service;                        ///< "leader", "topology", "logger", "plant-<i>", "follower-<i>"
  sim_duration at;                            ///< simulated time of the kill (a whole number of steps)
  std::optional<sim_duration> restart_after;  ///< simulated time from the kill to the restart
  std::int64_t kill_step = 0;                 ///< at / time.step
  std::optional<std::int64_t> restart_step;   ///< kill_step + restart_after / time.step
  /// The steps it is down: [kill_step, restart_step).
  [[nodiscard]] outage down() const { return {kill_step, restart_step}; }
};
/// The crash of `service` in `crashes` (one per service at most), or null.
const crash_spec* crash_of(const std::vector<crash_spec>& crashes, const std::string& service);
/// The outages of the leader, plants and followers of `crashes` (N followers), for the
/// simulator (simulation_config::crashes).
crash_schedule schedule_of(const std::vector<crash_spec>& crashes, std::size_t N);

struct output_config {
  sim_duration sample_period = sim_duration::from_ns(10'000'000);  ///< trajectory.csv period
};

/// `time.substep: auto`: how the sub-step was chosen (armada/substep_check.hpp).
struct auto_substep {
  double tolerance = 1e-9;  ///< time.tolerance [m]: the largest end-effector deviation accepted
  sim_duration horizon;     ///< the trial's simulated time
  double estimate = 0.0;    ///< the chosen sub-step's deviation from a quarter of it over the trial [m]
};

struct scenario {
  std::string file;        ///< where it was read from
  std::string text;        ///< the file's text, verbatim (for recordings); with overrides, the document with them
  std::string name;
  std::string description;
  std::uint64_t seed = 1;  ///< seeds every random draw
  time_mode mode = time_mode::lockstep;
  double realtime_factor = 1.0;
  /// Realtime: deadline QoS of the state topics, in exchange periods (wall time).
  double deadline_periods = 5.0;
  /// Lockstep: wall seconds a service waits for a step's input before that input counts
  /// as lost (the peer is taken for dead until it sends again). Also a peer whose
  /// liveliness DDS reports lost is taken for dead at once.
  double lockstep_timeout = 10.0;
  std::vector<crash_spec> crashes;  ///< faults.crashes, in time order (sim.crashes: their outages that move the arms)
  simulation_config sim;   ///< with every initial value resolved (random draws done)
  Eigen::MatrixXd P;       ///< Lyapunov weight: given in graph.P or computed
  bool P_given = false;
  output_config output;
  deployment deploy;       ///< hosts, dds, security (armada/hosts.hpp); empty: localhost only
  std::vector<std::string> overrides;  ///< the `--set PATH=VALUE` it was read with (in `text` too)
  /// Set when time.substep is `auto`: sim.substep holds the chosen one.
  std::optional<auto_substep> substep_auto;
};

/// Reads and validates a scenario file; `seed`, if given, replaces the file's seed before
/// any value is drawn. `engines`: the plant engines `plant.engine` may name, with their
/// rules and checks (libs/plants' plant_engines() has every engine armada has; the default
/// knows builtin only, and refuses another engine by name). sim.make_plant builds with
/// them, sim.make_law with its law plugins. `overrides`: `--set PATH=VALUE` of the command
/// line, put into the document before it is read (VALUE is YAML; PATH is keys joined by
/// '.', [N] the N-th entry of a list), validated like the file, a refusal naming the
/// override; then `text` is the document with them. Throws scenario_error.
scenario load_scenario(const std::string& path, std::optional<std::uint64_t> seed = std::nullopt,
                       const plant_registry& engines = builtin_plant_registry(), const std::vector<std::string>& overrides = {});
/// Parses scenario text; `file` names it in errors. Throws scenario_error.
scenario parse_scenario(const std::string& text, const std::string& file, std::optional<std::uint64_t> seed = std::nullopt,
                        const plant_registry& engines = builtin_plant_registry(), const std::vector<std::string>& overrides = {});

/// Replaces time.duration (a command-line override) and checks it against the step.
/// Throws input_error.
void override_duration(scenario& sc, double seconds);

/// `time.substep: auto` tries the candidates over this much simulated time (or the whole
/// run, if shorter).
inline constexpr sim_duration auto_substep_trial = sim_duration::from_ns(2'000'000'000);
/// Chooses sc.sim.substep for `time.substep: auto` (choose_substep over auto_substep_trial,
/// candidates down to step / 100) and records how in sc.substep_auto. load_scenario calls
/// it; throws scenario_error naming the file when no candidate meets time.tolerance.
void choose_auto_substep(scenario& sc);

/// Checks what the fault model of `cfg` will hold in memory: every link's delay plus its
/// worst jitter shorter than the run, and at most limits::max_samples_in_flight samples
/// in flight over all links (armada/limits.hpp). The parser runs it on every scenario;
/// code that adds fault rules (armada sweep) runs it again. Throws input_error.
void check_fault_limits(const simulation_config& cfg);

const char* to_string(time_mode m);
const char* to_string(torque_term t);

}  // namespace armada
