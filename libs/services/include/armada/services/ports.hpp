#pragma once
/// The run's protocol as data: every topic (its name, IDL type, QoS profile, whether it is
/// sent every step), and every service kind's ports (which topics it reads and writes, for
/// which robots, in which runs, which of them a lockstep step waits for). This is the one
/// place a topic's name, type or QoS is written: the catalog (catalog.hpp) is built from
/// these declarations and the scenario, and a service's run_context creates readers and
/// writers only from them, refusing one the catalog does not list for it.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "armada/dds/types.hpp"
#include "armada/service_kind.hpp"

namespace armada::svc {

/// How a topic's samples are kept: its QoS family (what catalog JSON calls `kind`).
enum class topic_kind {
  state,     ///< per-step state: reliable, KEEP_ALL in lockstep / KEEP_LAST 1 in realtime, liveliness
  durable,   ///< late joiners get the history: reliable, TRANSIENT_LOCAL
  report,    ///< once per service at the end (durable, one per writer)
  log,       ///< batches, reliable KEEP_ALL
};

/// The QoS of a topic: one profile per row of run_env::qos (the one table of QoS).
enum class qos_profile : std::uint8_t {
  state,       ///< per-step state (topic_kind::state)
  lists,       ///< the neighbour lists: every topology version, durable
  events,      ///< the events: durable, the run's history for late joiners
  progress,    ///< the logger's progress: durable, the newest only, liveliness by the lease
  report,      ///< one report per writer, durable
  link_stats,  ///< a report per link of the writer (protocol::link_stats_depth), durable
  fault_log,   ///< batches, reliable KEEP_ALL, no deadline
};
/// The family of a profile (state; lists, events, progress: durable; reports; log).
topic_kind family(qos_profile p);
/// "state", "durable", "report", "log".
const char* to_string(topic_kind k);
/// "state", "lists", "events", "progress", "report", "link_stats", "fault_log".
const char* to_string(qos_profile p);

/// One topic of the protocol. A per-robot topic has one DDS topic per robot, named
/// STEM_i ("JointState_3"), so that a sample travels only to the services that need it.
struct topic_info {
  std::string_view stem;
  std::string_view type;   ///< the IDL type (without the module: "JointState")
  bool per_robot = false;
  qos_profile qos = qos_profile::state;
  bool stepped = false;    ///< every writer sends one sample per exchange step
  int written_ahead = 0;   ///< a writer at its step k writes the sample of step k + this
  /// The DDS topic name: the stem, or STEM_robot for a per-robot topic.
  std::string name(int robot = 0) const;
  topic_kind kind() const { return family(qos); }
};

/// A topic of IDL type T (what typed ports are made from).
template <dds::topic_type T>
struct topic_def : topic_info {
  using type = T;
  constexpr topic_def(std::string_view stem_, bool per_robot_, qos_profile q, bool stepped_, int ahead = 0)
      : topic_info{stem_, dds::topic_traits<T>::name, per_robot_, q, stepped_, ahead} {}
};

/// The run's topics.
namespace topics {
inline constexpr topic_def<armada_LeaderState> leader{"LeaderState", false, qos_profile::state, true};
inline constexpr topic_def<armada_NeighbourList> neighbour_lists{"NeighbourList", false, qos_profile::lists, false};
inline constexpr topic_def<armada_ServiceEvent> events{"ServiceEvent", false, qos_profile::events, false};
/// The logger's progress (a ServiceEvent: EVENT_INFO "progress", step = recorded steps).
inline constexpr topic_def<armada_ServiceEvent> progress{"RunProgress", false, qos_profile::progress, false};
inline constexpr topic_def<armada_LoopTiming> loop_timing{"LoopTiming", false, qos_profile::report, false};
inline constexpr topic_def<armada_ServiceReport> service_report{"ServiceReport", false, qos_profile::report, false};
inline constexpr topic_def<armada_LinkStats> link_stats{"LinkStats", false, qos_profile::link_stats, false};
inline constexpr topic_def<armada_LinkFaultLog> fault_log{"LinkFaultLog", false, qos_profile::fault_log, false};
inline constexpr topic_def<armada_JointState> joint_state{"JointState", true, qos_profile::state, true};
inline constexpr topic_def<armada_EndEffectorState> end_effector{"EndEffectorState", true, qos_profile::state, true};
inline constexpr topic_def<armada_TorqueCommand> torque{"TorqueCommand", true, qos_profile::state, true};
inline constexpr topic_def<armada_ControllerDiagnostics> diagnostics{"ControllerDiagnostics", true, qos_profile::state, false};
/// Follower i's estimate of the leader (a LeaderState), for its neighbours' next step.
inline constexpr topic_def<armada_LeaderState> leader_estimate{"LeaderEstimate", true, qos_profile::state, true, 1};
}  // namespace topics

/// Every topic, in the catalog's order (the global ones, then robot by robot).
inline constexpr std::array<const topic_info*, 13> all_topics{
    &topics::leader,      &topics::neighbour_lists, &topics::events,       &topics::progress,   &topics::loop_timing,
    &topics::service_report, &topics::link_stats,   &topics::fault_log,    &topics::joint_state, &topics::end_effector,
    &topics::torque,      &topics::diagnostics,     &topics::leader_estimate};

/// Which robots' topics a port of a per-robot topic covers, for the service of robot i
/// (for a service without a robot, only `every` makes sense).
enum class robots : std::uint8_t {
  own,    ///< robot i's
  heard,  ///< every j != i with a_ij > 0 in some topology version (its neighbours)
  every,  ///< every robot's
};
/// In which runs a port exists.
enum class when : std::uint8_t {
  always,
  lockstep,       ///< lockstep runs
  realtime,       ///< realtime runs
  observer,       ///< the followers run the leader observer
  faults,         ///< the scenario has faults
  torque_faults,  ///< robot i's torque link has a fault
  reads_leader,   ///< follower i hears the leader (always, or b_i > 0 somewhere with the observer)
};

/// One port of a service kind.
struct port_decl {
  std::string_view port;  ///< the component's name for it ("torque")
  const topic_info* topic;
  bool output;
  robots of = robots::own;
  when cond = when::always;
  bool waits = false;     ///< an input whose sample of step k a lockstep step k waits for
  bool records = false;   ///< an input kept whole (the logger's: KEEP_ALL in both modes)
  int lag = 0;            ///< an input whose sample of step s is used at step s + lag (a plant's torque: 1)
};

/// The ports of a kind of service.
std::span<const port_decl> ports_of(service_kind k);
/// The orchestrator's (armada run / launch): it writes and reads events, reads progress.
std::span<const port_decl> orchestrator_ports();
/// The port of `ports` on `topic` in direction `output`; null if there is none.
const port_decl* find_port(std::span<const port_decl> ports, const topic_info& topic, bool output);

/// The topic of a DDS topic name ("JointState_3" -> {joint_state, 3}); null if none.
struct named_topic {
  const topic_info* topic = nullptr;
  int robot = 0;
};
named_topic parse_topic_name(std::string_view name);

}  // namespace armada::svc
