#pragma once
/// The service catalog of a run: every service, every topic, who writes it and who reads
/// it, computed in one place from the service kinds' declared ports (ports.hpp) and the
/// scenario. Everything else derives from it: the readers and writers each service makes
/// (run_context refuses others and reports listed ones it never made), the
/// number of readers a writer waits for before its first write, the logger's
/// subscriptions, the DDS Security grants (`armada catalog SCENARIO --json`, read by
/// deploy/security/make-certs.sh), the services/topics table in the docs, the
/// participant counts of `armada launch`.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armada/scenario.hpp"
#include "armada/services/ports.hpp"

namespace armada::svc {

struct topic_entry {
  std::string name;                  ///< DDS topic name ("JointState_2")
  std::string type;                  ///< IDL type ("armada::JointState")
  std::vector<std::string> writers;  ///< services that write it
  std::vector<std::string> readers;  ///< services that read it (the logger reads every topic)
  topic_kind kind = topic_kind::state;
  qos_profile qos = qos_profile::state;
  /// Every writer sends one sample per exchange step (the logger records it per step and
  /// counts missing steps as gaps).
  bool stepped = false;
};

/// One input of a service: a topic, the service that writes it, and whether a lockstep
/// step waits for its sample of that step.
struct input_port {
  std::string topic;
  std::string peer;
  bool waits = false;
};

struct service_entry {
  std::string name;                 ///< "leader", "topology", "logger", "plant-<i>", "follower-<i>"
  std::vector<input_port> inputs;
  std::vector<std::string> outputs;  ///< topic names it writes
};

class catalog {
public:
  /// The catalog of `sc`'s run (the orchestrator writes the events, reads progress and
  /// events; it is listed as the service "orchestrator").
  explicit catalog(const scenario& sc);
  /// Every topic each service of a run of `followers` followers may write or read, whatever
  /// the scenario (realtime, the leader observer, faults, every follower listening to every
  /// other): what DDS Security grants are made from when no scenario is given.
  static catalog superset(int followers);

  const std::vector<topic_entry>& topics() const { return topics_; }
  const std::vector<service_entry>& services() const { return services_; }
  /// Throws std::out_of_range naming the topic.
  const topic_entry& topic(const std::string& name) const;
  /// Null if the run has no such topic.
  const topic_entry* find_topic(const std::string& name) const;
  const service_entry& service(const std::string& name) const;
  /// How many services read `topic` (what a writer of it waits for before its first write).
  std::size_t reader_count(const std::string& topic) const { return this->topic(topic).readers.size(); }
  /// A writer at its step k writes samples of step k + written_ahead(topic) (1 for a
  /// follower's leader estimate, which serves its neighbours' next step; else 0).
  static int written_ahead(const std::string& topic);
  /// `reader` uses a sample of step s at its step s + lag(topic, reader) (1 for a plant's
  /// torque, held over the next step; else 0): its port's lag.
  static int lag(const std::string& topic, const std::string& reader);
  /// Whether `service` writes `topic` in this run.
  bool writes(const std::string& service, const std::string& topic) const;
  bool reads(const std::string& service, const std::string& topic) const;

  /// The catalog as JSON: {"services": [{name, inputs: [{topic, peer, waits}], outputs}],
  /// "topics": [{name, type, kind, qos, stepped, writers, readers}]}.
  std::string json() const;
  /// A Markdown table: topic, type, writer(s), readers.
  std::string markdown() const;

private:
  catalog() = default;
  struct features {
    int followers = 0;
    bool observer = false, faults = false, lockstep = false, realtime = false;
    std::function<bool(int, int)> listens;  // follower i reads robot j (1-based)
    std::function<bool(int)> reads_leader;
    std::function<bool(int)> torque_faults;  ///< plant i's torque link has a fault (it writes LinkStats)
  };
  void build(const features& f);
  std::vector<topic_entry> topics_;
  std::vector<service_entry> services_;
};

}  // namespace armada::svc
