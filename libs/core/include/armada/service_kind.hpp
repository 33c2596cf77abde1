#pragma once
/// The kinds of service a run has, in one table: what the host, the drivers, the
/// orchestrator, the catalog, the scenario's checks and the recording need to know of a
/// kind. A service's identity is a typed `service_id {kind, index}`; its name ("plant-3",
/// "logger") is written and parsed only here. Adding a kind of service: one row here, one
/// factory in libs/services/src/components.cpp (docs/architecture.md, "Adding things").
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace armada {

enum class service_kind : std::uint8_t { leader, topology, logger, plant, follower };

struct service_kind_row {
  service_kind kind;
  std::string_view name;   ///< the kind's name; an indexed service is "NAME-i"
  bool indexed;            ///< one per follower (robot i: plant-i, follower-i), else one per run
  std::uint32_t sender_id; ///< header.sender_id (the IDL's LEADER_ID, TOPOLOGY_ID, LOGGER_ID); indexed kinds: the index
  bool stepped;            ///< runs the run's steps k = 0..K (the topology publishes on a change only)
  bool ends_run;           ///< writes the run's outputs; the host and the run end when it is done
  bool paced_by_progress;  ///< lockstep: waits for the logger's RunProgress (all but the logger)
  bool moves_arm;          ///< robot i's arm: its crash leaves the arm without plant or controller
  std::string_view what;   ///< for messages and docs
};

inline constexpr std::array<service_kind_row, 5> service_kinds{{
    {service_kind::leader, "leader", false, 0, true, false, true, false, "the leader's trajectory x_d (and exosystem state v)"},
    {service_kind::topology, "topology", false, 1000, false, false, true, false, "the neighbour lists and weights of the graph"},
    {service_kind::logger, "logger", false, 1001, true, true, false, false, "records everything, writes the outputs"},
    {service_kind::plant, "plant", true, 0, true, false, true, true, "robot i's dynamics"},
    {service_kind::follower, "follower", true, 0, true, false, true, true, "robot i's controller"},
}};

/// The orchestrator (armada run / launch) is not a service of the run, but it reads events
/// and sends commands under this sender id and name.
inline constexpr std::uint32_t orchestrator_sender = 1002;
inline constexpr std::string_view orchestrator_name = "orchestrator";

/// The row of `k`.
constexpr const service_kind_row& row(service_kind k) { return service_kinds[static_cast<std::size_t>(k)]; }

/// One service of a run: its kind and, for indexed kinds, robot i (1..N); 0 otherwise.
struct service_id {
  service_kind kind = service_kind::leader;
  int index = 0;
  friend bool operator==(const service_id&, const service_id&) = default;
  const service_kind_row& info() const { return row(kind); }
  /// header.sender_id of what it writes.
  std::uint32_t sender() const { return info().indexed ? static_cast<std::uint32_t>(index) : info().sender_id; }
};

/// "plant-3", "logger".
std::string to_string(service_id s);
/// The name of a service of kind `k` (robot `index` for an indexed kind).
inline std::string service_name(service_kind k, int index = 0) { return to_string({k, index}); }
/// The service called `name` ("follower-2": {follower, 2}); nullopt for anything else (an
/// unknown kind, an index where none belongs or a missing one, an index below 1).
std::optional<service_id> parse_service_id(std::string_view name);
/// The kind called `name` ("plant"); nullopt for anything else.
std::optional<service_kind> parse_service_kind(std::string_view name);
/// Every service of a run with `n_followers` followers, in start order: topology, logger,
/// plant-1, follower-1, ..., plant-N, follower-N, leader.
std::vector<service_id> services_of_run(int n_followers);
/// The same, by name.
std::vector<std::string> service_names(int n_followers);
/// "leader, topology, logger, plant-1..plant-N, follower-1..follower-N" (for messages).
std::string service_list_text(int n_followers);
/// "leader, topology, logger, plant-<i> or follower-<i>" (for messages).
std::string service_forms_text();
/// Who wrote a sample with header.sender_id `sender`: "leader", "robot i" (plant-i and
/// follower-i share i), "topology", "logger", "orchestrator", else "service N".
std::string sender_name(std::uint32_t sender);

}  // namespace armada
