#pragma once
/// What every armada service shares: its options, the scenario, and the DDS entities of
/// one run (domain with an explicit configuration, participant, partitioned
/// publisher/subscriber, topics, QoS). Services adapt core objects to DDS; nothing here
/// is used by the math libraries.
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include "armada/dds/dds.hpp"
#include "armada/error.hpp"
#include "armada/scenario.hpp"

namespace armada::svc {

/// Command-line options common to the services.
struct service_options {
  std::string scenario_path;
  std::uint64_t run_id = 1;          ///< every sample carries it; others are rejected
  int domain = 1;                    ///< DDS domain id (0..232)
  std::string partition;             ///< empty: "armada-<run_id>"
  std::optional<time_mode> mode;     ///< overrides time.mode
  std::optional<double> rtf;         ///< overrides time.realtime_factor
  std::optional<std::uint64_t> seed; ///< overrides the scenario's seed
  std::optional<double> duration;    ///< overrides time.duration [s]
  int id = 0;                        ///< follower/plant id (1..N)
  std::string out_dir;               ///< logger: where outputs go
  bool record = true;                ///< logger: write DIR/run.mcap
  std::string dds_config;            ///< Cyclone XML or file URI; empty: isolated loopback
  double lease = 2.0;                ///< participant lease [s] (how soon a dead peer is noticed)
  bool restart = false;              ///< a restart after a crash: join the run where it is
  std::optional<double> start_epoch; ///< realtime restart: the run's start [s since the Unix epoch]
};

/// Sender ids in sample headers.
inline constexpr std::uint32_t leader_sender = 0;
inline constexpr std::uint32_t topology_sender = 1000;
inline constexpr std::uint32_t logger_sender = 1001;
inline constexpr std::uint32_t orchestrator_sender = 1002;

/// Bounds of --lease [s] (see load_for_service).
inline constexpr double min_lease_s = 0.1;
inline constexpr double max_lease_s = 3600.0;

/// The scenario after command-line overrides (validated; also checks the lease: input_error).
scenario load_for_service(const service_options& o);

/// The DDS side of one run, for one service.
class run_context {
  // Declared first: members are built in this order, and the topics need pp_.
  service_options opt_;
  scenario sc_;
  std::uint32_t sender_;
  std::string name_;
  dds::domain domain_;
  dds::participant pp_;
  dds::publisher pub_;
  dds::subscriber sub_;

public:
  /// Creates the domain (explicit configuration), participant and topics. Throws
  /// armada::dds::error or scenario_error.
  /// `name` is the service's name in events ("plant-2", "logger").
  run_context(const service_options& o, std::uint32_t sender_id, std::string name);
  ~run_context();
  run_context(const run_context&) = delete;
  run_context& operator=(const run_context&) = delete;

  const scenario& sc() const { return sc_; }
  const service_options& options() const { return opt_; }
  std::uint32_t sender() const { return sender_; }
  const std::string& name() const { return name_; }
  std::uint64_t run_id() const { return opt_.run_id; }
  std::int64_t steps() const { return sc_.sim.duration / sc_.sim.step; }
  bool lockstep() const { return sc_.mode == time_mode::lockstep; }

  /// QoS of the per-step state topics: reliable; KEEP_ALL in lockstep (nothing may be
  /// lost), KEEP_LAST 1 in realtime; deadline (wall time) and automatic liveliness.
  dds::qos state_qos() const;
  /// QoS of the neighbour lists: reliable, TRANSIENT_LOCAL, KEEP_LAST 16 per follower.
  dds::qos durable_qos() const;
  /// Deadline on state readers and writers [wall time].
  std::chrono::nanoseconds deadline() const;

  dds::participant& participant() { return pp_; }
  dds::publisher& pub() { return pub_; }
  dds::subscriber& sub() { return sub_; }
  // Per-robot streams have one topic per robot ("JointState_3"), so a sample travels only
  // to the services that need it, not to every reader of the type: on a loaded 2-core host
  // every delivery costs, and a follower needs one plant and a few neighbours of N.
  dds::topic<armada_LeaderState> leader_topic;
  dds::topic<armada_NeighbourList> neighbours_topic;
  dds::topic<armada_ServiceEvent> events_topic;
  dds::topic<armada_LoopTiming> timing_topic;
  dds::topic<armada_LinkStats> link_stats_topic;
  dds::topic<armada_LinkFaultLog> fault_log_topic;
  /// The logger's progress (ServiceEvent, see idl/armada.idl): durable, one sample.
  dds::topic<armada_ServiceEvent> progress_topic;
  /// QoS of RunProgress: reliable, TRANSIENT_LOCAL, KEEP_LAST 1, liveliness by lease.
  dds::qos progress_qos() const;
  dds::topic<armada_EndEffectorState>& ee_topic(int id) { return ee_topics_.at(static_cast<std::size_t>(id - 1)); }
  dds::topic<armada_JointState>& joint_topic(int id) { return joint_topics_.at(static_cast<std::size_t>(id - 1)); }
  dds::topic<armada_TorqueCommand>& torque_topic(int id) { return torque_topics_.at(static_cast<std::size_t>(id - 1)); }
  /// Follower id's leader estimate (LeaderState, see idl/armada.idl).
  dds::topic<armada_LeaderState>& estimate_topic(int id) { return estimate_topics_.at(static_cast<std::size_t>(id - 1)); }
  /// The run uses the distributed leader observer (every follower does).
  bool observer() const { return !sc_.sim.followers.empty() && sc_.sim.followers.front().observer.has_value(); }
  /// Whether follower `id` reads the leader: always, or with the observer only if it has
  /// b_i > 0 in some topology version.
  bool reads_leader(int id) const;
  dds::topic<armada_ControllerDiagnostics>& diagnostics_topic(int id) {
    return diagnostics_topics_.at(static_cast<std::size_t>(id - 1));
  }

  /// Set by SIGINT/SIGTERM (handled on the context's Asio thread).
  bool stopping() const { return stop_.load(std::memory_order_relaxed); }
  /// The signal that stopped this service (SIGINT or SIGTERM), or 0.
  int stop_signal() const { return stop_signal_.load(); }
  void request_stop() { stop_.store(true); }
  /// The Asio loop that status listeners post to; runs on its own thread.
  boost::asio::io_context& io() { return io_; }

  /// Publishes a ServiceEvent and logs it.
  void event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t related = 0, double value = 0.0,
             std::uint64_t step = 0, const std::string& peer = {});

  /// Publishes the logger's progress on RunProgress (EVENT_INFO, "progress", step = k,
  /// value = t [s]) without logging it.
  void progress(std::int64_t k, double t);

  /// Reports the communication incidents of a reader or writer (liveliness changes,
  /// missed deadlines, lost or rejected samples) as events and in the log, from the
  /// context's Asio thread. `what` names the stream in the messages. If `on_data` is
  /// set, it is called on Cyclone's delivery thread whenever the reader gets data
  /// (`dds::data_delivery::inline_on_cyclone_thread`).
  /// `peer` names the service that writes what `e` reads: when its writers lose
  /// liveliness the event names it and `peer_lost(peer)` turns true until one is back.
  void watch(const dds::entity& e, const std::string& what, dds::status_listener::data_handler on_data = {},
             const std::string& peer = {});
  /// A watched reader of `peer` had live writers and has none now.
  bool peer_lost(const std::string& peer) const;
  /// Rethrows the first exception an inline data handler (see `watch`) threw.
  void rethrow_listener_errors() const;

  /// Publishes this service's loop timing (durable, for the logger's summary), adding
  /// the deadline misses its watched readers and writers reported.
  void publish_timing(const std::string& service, std::uint64_t ticks, double p50_us, double p99_us, double max_us,
                      std::uint64_t late_inputs);
  /// The service has run its last step: its streams end, so missed deadlines are no
  /// longer counted or reported from here on.
  void streams_ended() { streams_ended_.store(true); }
  /// DEADLINE_MISSED (requested or offered) reported so far on watched entities.
  std::uint64_t deadline_missed() const { return deadline_missed_.load(); }
  /// QoS of LoopTiming: reliable, TRANSIENT_LOCAL, one per service.
  static dds::qos timing_qos();
  /// QoS of LinkFaultLog: reliable, KEEP_ALL, no deadline (batches come every 100 steps).
  static dds::qos fault_log_qos() { return dds::qos().reliable(std::chrono::seconds(5)).keep_all(); }

  /// Fills a sample header for step k.
  armada_SampleHeader header(std::int64_t k) const;

private:
  std::vector<dds::topic<armada_EndEffectorState>> ee_topics_;
  std::vector<dds::topic<armada_JointState>> joint_topics_;
  std::vector<dds::topic<armada_TorqueCommand>> torque_topics_;
  std::vector<dds::topic<armada_ControllerDiagnostics>> diagnostics_topics_;
  std::vector<dds::topic<armada_LeaderState>> estimate_topics_;
  std::atomic<bool> stop_{false};
  std::atomic<int> stop_signal_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
  std::atomic<bool> streams_ended_{false};
  boost::asio::io_context io_;
  boost::asio::signal_set signals_;
  std::thread io_thread_;
  std::optional<dds::writer<armada_ServiceEvent>> events_;
  std::optional<dds::writer<armada_LoopTiming>> timing_writer_;
  std::deque<dds::status_listener> listeners_;
  struct peer_watch {
    std::string peer;
    bool seen_alive = false;
    std::uint32_t alive = 0;
  };
  mutable std::mutex peers_mutex_;
  std::deque<peer_watch> peer_watches_;
  std::optional<dds::writer<armada_ServiceEvent>> progress_writer_;
};

/// Partition name of a run.
std::string partition_of(const service_options& o);
/// The Cyclone configuration a service uses (options.dds_config or the loopback one).
std::string dds_config_of(const service_options& o);

}  // namespace armada::svc
