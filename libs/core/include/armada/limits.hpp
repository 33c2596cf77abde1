#pragma once
/// Size and range limits of a scenario, in one place. The scenario parser refuses every
/// value past them with an error naming the field (docs/scenario-format.md); code that
/// holds data in fixed storage sizes it from here.
#include <cstdint>

namespace armada::limits {

/// Joints (links) of one arm. The services keep joint vectors in fixed storage of this
/// size (no heap on the per-step path); the wire's bounded sequences (idl/armada.idl:
/// MAX_VECTOR = 64, MAX_PARAMS = 256 >= max_joints (max_joints + 5) / 2) hold it.
inline constexpr int max_joints = 16;

/// Followers of one scenario. Four times the largest network of the DDS scaling
/// benchmark (64 followers); the in-process benchmark's 256-follower network fits.
inline constexpr int max_followers = 256;

/// Followers one follower may receive (a_ij > 0 in one row of the adjacency): the wire's
/// NeighbourList holds at most MAX_NEIGHBOURS = 64 (idl/armada.idl).
inline constexpr int max_neighbours = 64;

/// Topology changes (graph.changes).
inline constexpr int max_graph_changes = 15;

/// Entries of the lists the per-step code walks: sinusoid terms of the leader, fault
/// rules (faults.links) and time windows (each down / leader_silent list).
inline constexpr int max_leader_terms = 64;
inline constexpr int max_fault_rules = 256;
inline constexpr int max_windows = 1024;

/// Physical ranges of an arm (SI). Far beyond any manipulator, and small enough that the
/// model's terms (m l^2, g m l, ...) and their products stay finite.
inline constexpr double max_link_length = 1e3;    ///< [m]
inline constexpr double max_link_mass = 1e6;      ///< [kg]
inline constexpr double max_link_inertia = 1e12;  ///< [kg m^2] about the centre of mass
inline constexpr double max_friction = 1e9;       ///< viscous [N m s / rad]
inline constexpr double max_gravity = 1e3;        ///< |gravity| [m/s^2]

/// The real-time factor of realtime runs (time.realtime_factor, --rtf).
inline constexpr double min_realtime_factor = 1e-3;
inline constexpr double max_realtime_factor = 1e3;
/// Wall-time settings [s] (time.lockstep_timeout and the
/// realtime deadline time.deadline_periods x time.step / realtime_factor): one day.
inline constexpr double max_wall_seconds = 86'400.0;
/// Simulated times [s] (time.duration and every other duration): what integer
/// nanoseconds hold (sim_duration).
inline constexpr double max_sim_seconds = 9.2e9;

/// Samples the fault model may hold in flight at once, summed over every faulty link of
/// the run (each link buffers up to its largest delay in steps, and a leader sample is
/// about 200 bytes): bounds its memory to about 1 GB.
inline constexpr std::int64_t max_samples_in_flight = 5'000'000;

/// YAML alias expansion: a document may expand (aliases followed, follower_defaults
/// merged under every follower) to at most this many nodes plus four per byte of text.
/// A document without aliases has fewer nodes than bytes.
inline constexpr std::int64_t yaml_node_budget_floor = 100'000;
inline constexpr std::int64_t yaml_nodes_per_byte = 4;

}  // namespace armada::limits
