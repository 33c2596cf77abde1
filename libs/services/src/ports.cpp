// Every service kind's ports (armada/services/ports.hpp): the protocol's wiring as data.
#include "armada/services/ports.hpp"

#include <charconv>

namespace armada::svc {

topic_kind family(qos_profile p) {
  switch (p) {
    case qos_profile::state: return topic_kind::state;
    case qos_profile::lists:
    case qos_profile::events:
    case qos_profile::progress: return topic_kind::durable;
    case qos_profile::report:
    case qos_profile::link_stats: return topic_kind::report;
    case qos_profile::fault_log: return topic_kind::log;
  }
  return topic_kind::state;
}

const char* to_string(topic_kind k) {
  switch (k) {
    case topic_kind::state: return "state";
    case topic_kind::durable: return "durable";
    case topic_kind::report: return "report";
    case topic_kind::log: return "log";
  }
  return "?";
}

const char* to_string(qos_profile p) {
  switch (p) {
    case qos_profile::state: return "state";
    case qos_profile::lists: return "lists";
    case qos_profile::events: return "events";
    case qos_profile::progress: return "progress";
    case qos_profile::report: return "report";
    case qos_profile::link_stats: return "link_stats";
    case qos_profile::fault_log: return "fault_log";
  }
  return "?";
}

std::string topic_info::name(int robot) const {
  std::string n(stem);
  if (per_robot) n.append("_").append(std::to_string(robot));
  return n;
}

namespace {

using namespace topics;
constexpr bool in = false, out = true;

// What every service of a run writes and reads about the run itself: its events, its
// end-of-run report; paced services (they have a tick) their loop timing in realtime and,
// in lockstep, the logger's progress (it paces them and tells a restart where the run is).
// In realtime every service reads the events for the leader's announced start.
#define ARMADA_RUN_PORTS                                                                    \
  port_decl{"events", &events, out}, port_decl{"report", &service_report, out},             \
      port_decl{"start", &events, in, robots::own, when::realtime}
#define ARMADA_PACED_PORTS                                                                  \
  port_decl{"timing", &loop_timing, out, robots::own, when::realtime},                      \
      port_decl{"progress", &progress, in, robots::own, when::lockstep}

constexpr port_decl leader_ports[] = {
    {"leader_state", &leader, out},
    ARMADA_RUN_PORTS,
    ARMADA_PACED_PORTS,
};

constexpr port_decl topology_ports[] = {
    {"lists", &neighbour_lists, out},
    {"progress", &progress, in, robots::own, when::lockstep},  // where a restart rejoins
    ARMADA_RUN_PORTS,
};

// The logger records every topic of the run; it waits in lockstep for the per-step state
// it writes per step (leader, joints, end effectors, torques), not for the estimates.
constexpr port_decl logger_ports[] = {
    {"leader_state", &leader, in, robots::own, when::always, true, true},
    {"lists", &neighbour_lists, in, robots::own, when::always, false, true},
    {"events", &events, in, robots::own, when::always, false, true},
    {"timing", &loop_timing, in, robots::own, when::realtime, false, true},
    {"reports", &service_report, in, robots::own, when::always, false, true},
    {"link_stats", &link_stats, in, robots::own, when::faults, false, true},
    {"fault_log", &fault_log, in, robots::own, when::faults, false, true},
    {"joint", &joint_state, in, robots::every, when::always, true, true},
    {"end_effector", &end_effector, in, robots::every, when::always, true, true},
    {"torque", &torque, in, robots::every, when::always, true, true},
    {"diagnostics", &diagnostics, in, robots::every, when::always, false, true},
    {"estimate", &leader_estimate, in, robots::every, when::observer, false, true},
    {"progress", &progress, out},
    {"events_out", &events, out},
    {"report", &service_report, out},
};

constexpr port_decl plant_ports[] = {
    {"torque", &torque, in, robots::own, when::always, true, false, 1},  // held over the next step
    {"joint", &joint_state, out},
    {"end_effector", &end_effector, out},
    {"link_stats", &link_stats, out, robots::own, when::torque_faults},
    {"fault_log", &fault_log, out, robots::own, when::torque_faults},
    ARMADA_RUN_PORTS,
    ARMADA_PACED_PORTS,
};

constexpr port_decl follower_ports[] = {
    {"joint", &joint_state, in, robots::own, when::always, true},
    {"leader_state", &leader, in, robots::own, when::reads_leader, true},
    {"lists", &neighbour_lists, in},
    {"neighbours", &end_effector, in, robots::heard, when::always, true},
    {"estimates", &leader_estimate, in, robots::heard, when::observer, true},
    {"torque", &torque, out},
    {"diagnostics", &diagnostics, out},
    {"estimate", &leader_estimate, out, robots::own, when::observer},
    {"link_stats", &link_stats, out, robots::own, when::faults},
    {"fault_log", &fault_log, out, robots::own, when::faults},
    ARMADA_RUN_PORTS,
    ARMADA_PACED_PORTS,
};

constexpr port_decl orchestrator_port_list[] = {
    {"events", &events, out},
    {"events_in", &events, in},
    {"progress", &progress, in},
};

#undef ARMADA_RUN_PORTS
#undef ARMADA_PACED_PORTS

}  // namespace

std::span<const port_decl> ports_of(service_kind k) {
  switch (k) {
    case service_kind::leader: return leader_ports;
    case service_kind::topology: return topology_ports;
    case service_kind::logger: return logger_ports;
    case service_kind::plant: return plant_ports;
    case service_kind::follower: return follower_ports;
  }
  return {};
}

std::span<const port_decl> orchestrator_ports() { return orchestrator_port_list; }

const port_decl* find_port(std::span<const port_decl> ports, const topic_info& topic, bool output) {
  for (const port_decl& p : ports)
    if (p.topic == &topic && p.output == output) return &p;
  return nullptr;
}

named_topic parse_topic_name(std::string_view name) {
  for (const topic_info* t : all_topics) {
    if (!t->per_robot) {
      if (name == t->stem) return {t, 0};
      continue;
    }
    if (name.size() <= t->stem.size() + 1 || !name.starts_with(t->stem) || name[t->stem.size()] != '_') continue;
    const std::string_view digits = name.substr(t->stem.size() + 1);
    int robot = 0;
    const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), robot);
    if (ec == std::errc() && p == digits.data() + digits.size() && robot >= 1) return {t, robot};
  }
  return {};
}

}  // namespace armada::svc
