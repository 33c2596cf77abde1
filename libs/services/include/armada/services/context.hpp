#pragma once
/// What armada's services share: their options, the run's environment on one host (the
/// scenario parsed once, the catalog, the DDS domain, the QoS of every topic family), and
/// one service's DDS side (`run_context`: its own participant, publisher, subscriber,
/// topics, events). Services adapt core objects to DDS; nothing here is used by the math
/// libraries.
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <spdlog/logger.h>

#include "armada/dds/dds.hpp"
#include "armada/error.hpp"
#include "armada/scenario.hpp"
#include "armada/services/catalog.hpp"
#include "armada/services/ports.hpp"
#include "armada/services/service_io.hpp"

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
  std::vector<std::string> overrides; ///< --set PATH=VALUE (load_scenario)
  int id = 0;                        ///< follower/plant id (1..N)
  std::string out_dir;               ///< logger: where outputs go
  bool record = true;                ///< logger: write DIR/run.mcap
  std::string dds_config;            ///< Cyclone XML or file URI; empty: isolated loopback
  double lease = 2.0;                ///< participant lease [s] (how soon a dead peer is noticed)
  bool restart = false;              ///< a restart after a crash: join the run where it is
  std::optional<double> start_epoch; ///< realtime restart: the run's start [s since the Unix epoch]
  std::string live;                  ///< logger: serve the live view on "[ADDR:]PORT" (empty: off)
  double live_rate = 100;            ///< logger: live messages per client and channel [Hz of simulated time]; 0: all
  /// Services of the run that armada did not start (`armada run --external`, a manifest
  /// host with `external: true`): the logger marks them in summary.json.
  std::vector<std::string> external;
};

/// Sender ids in sample headers (the service-kind table's, armada/service_kind.hpp).
inline constexpr std::uint32_t leader_sender = row(service_kind::leader).sender_id;
inline constexpr std::uint32_t topology_sender = row(service_kind::topology).sender_id;
inline constexpr std::uint32_t logger_sender = row(service_kind::logger).sender_id;
using armada::orchestrator_sender;
/// The sender id of a service by name ("plant-2" -> 2, "logger" -> logger_sender).
std::uint32_t sender_of(const std::string& service);

/// What a reader's USER_DATA tag says: "armada:NAME#INCARNATION;protocol=VERSION;run=RUNID"
/// (docs/protocol.md). `protocol`, `run` are none for a tag without the field.
struct reader_tag {
  std::string service;
  int incarnation = 0;
  std::optional<int> protocol;
  std::optional<std::uint64_t> run;
};
/// The tag of `service`'s readers in `incarnation` of run `run_id`, with this build's
/// protocol version.
std::string reader_tag_of(const std::string& service, int incarnation, std::uint64_t run_id);
/// Parses a reader's tag; none for one that is not armada's (no "armada:NAME#N" prefix).
std::optional<reader_tag> parse_reader_tag(const std::string& text);
/// The wire protocol version of this build (docs/protocol.md).
int protocol_version();

/// Bounds of --lease [s] (see load_for_service).
inline constexpr double min_lease_s = 0.1;
inline constexpr double max_lease_s = 3600.0;

/// The scenario after command-line overrides (validated; also checks the lease: input_error).
scenario load_for_service(const service_options& o);

/// Partition name of a run.
std::string partition_of(const service_options& o);
/// The Cyclone configuration a service uses (options.dds_config or the loopback one).
std::string dds_config_of(const service_options& o);
/// The data representation of the run's topics (the scenario's dds.representation).
dds::data_representation representation_of(const scenario& sc);

/// The run as the services of one host see it: options, the scenario (parsed once for
/// every service of the process), its catalog, the DDS domain (one per process), and the
/// QoS of each topic family.
class run_env {
public:
  /// Loads the scenario (load_for_service) and creates the domain with dds_config_of(o)
  /// and the scenario's data representation (representation_of), which every participant
  /// made on it has. Throws scenario_error, input_error, armada::dds::error.
  explicit run_env(const service_options& o);
  run_env(const run_env&) = delete;
  run_env& operator=(const run_env&) = delete;

  const service_options& options() const { return opt_; }
  const scenario& sc() const { return sc_; }
  const catalog& cat() const { return cat_; }
  std::uint64_t run_id() const { return opt_.run_id; }
  std::int64_t steps() const { return sc_.sim.duration / sc_.sim.step; }
  bool lockstep() const { return sc_.mode == time_mode::lockstep; }
  /// The run uses the distributed leader observer (every follower does).
  bool observer() const { return !sc_.sim.followers.empty() && sc_.sim.followers.front().observer.has_value(); }
  dds::domain& domain() { return domain_; }

  /// The QoS of a topic's readers and writers, by its profile: the one table of QoS.
  ///   state:      reliable (writes outwait the lease); KEEP_ALL in lockstep (nothing may be
  ///               lost), KEEP_LAST 1 in realtime with a deadline; automatic liveliness with
  ///               the lease; `records` (the logger): KEEP_ALL in both modes
  ///   lists:      reliable, TRANSIENT_LOCAL, every topology version
  ///   events:     reliable, TRANSIENT_LOCAL (late joiners see the history)
  ///   progress:   reliable, TRANSIENT_LOCAL, KEEP_LAST 1, liveliness by the lease
  ///   report:     reliable, TRANSIENT_LOCAL, one per writer
  ///   link_stats: the same, protocol::link_stats_depth per writer
  ///   fault_log:  reliable, KEEP_ALL, no deadline (batches come every 100 steps)
  dds::qos qos(qos_profile p, bool records = false) const;
  /// Deadline on state readers and writers [wall time]; in lockstep how long a stalled
  /// step waits before it is reported.
  std::chrono::nanoseconds deadline() const;

  /// The scheduled crash of `service` (faults.crashes), or none.
  std::optional<outage> outage_of(const std::string& service) const;
  /// Whether `service` is up at step k by the crash schedule (every service is, without one).
  bool up(const std::string& service, std::int64_t k) const { return up_at(outage_of(service), k); }
  /// The incarnation of `service` that runs at step k: 0 before its scheduled restart, 1
  /// from it (a service crashes at most once).
  int incarnation_at(const std::string& service, std::int64_t k) const;
  /// The steps at which a writer waits for a service that restarts by the schedule (other
  /// than `except`): its restart step k_r, and k_r - 1 (what is written one step ahead).
  std::vector<std::int64_t> restart_steps(const std::string& except) const;

private:
  service_options opt_;
  scenario sc_;
  catalog cat_;
  dds::domain domain_;
};

/// Samples refused by reason (wire.hpp), and what a service took.
struct intake_counts {
  std::array<std::uint64_t, 6> rejected{};
  std::uint64_t received = 0;
};

/// One service's DDS side: its own participant (so that a service can stop abruptly, as a
/// crash does, without the others in the process), partitioned publisher and subscriber,
/// the run's topics, its events, its peers' liveliness. Built and used on the thread the
/// host runs the service on; `watch` handlers run on `executor`. It is the service_io the
/// runtime (input_set, component, the drivers) uses.
class run_context : public service_io {
  run_env* env_;
  std::string name_;
  std::uint32_t sender_;
  std::shared_ptr<spdlog::logger> log_;
  dds::participant pp_;
  dds::publisher pub_;
  dds::subscriber sub_;

public:
  /// Data arrival on any watched reader calls `on_data` on Cyclone's delivering thread (or
  /// on the writing thread, for a writer in this process): it must be short and must not
  /// call into DDS. Status changes (liveliness, deadlines) run on `executor`.
  /// Throws armada::dds::error.
  /// `incarnation`: 0 for a service's first start, n after its n-th restart; every reader
  /// carries "armada:NAME#N;protocol=V" as USER_DATA, so that writers know whom they are
  /// matched with (and refuse a reader of another protocol version).
  run_context(run_env& env, std::string name, std::shared_ptr<spdlog::logger> log, boost::asio::any_io_executor executor,
              std::function<void(bool step_input)> on_data, int incarnation = 0);
  ~run_context() override;
  run_context(const run_context&) = delete;
  run_context& operator=(const run_context&) = delete;

  run_env& env() { return *env_; }
  const run_env& env() const { return *env_; }
  const scenario& sc() const { return env_->sc(); }
  const service_options& options() const { return env_->options(); }
  const catalog& cat() const { return env_->cat(); }
  std::uint32_t sender() const { return sender_; }
  const std::string& name() const override { return name_; }
  spdlog::logger& log() { return *log_; }
  std::uint64_t run_id() const { return env_->run_id(); }
  std::int64_t steps() const { return env_->steps(); }
  bool observer() const { return env_->observer(); }
  /// The crash schedule, as run_env has it.
  std::optional<outage> outage_of(const std::string& service) const override { return env_->outage_of(service); }
  int incarnation_at(const std::string& service, std::int64_t k) const override { return env_->incarnation_at(service, k); }
  std::vector<std::int64_t> restart_steps(const std::string& except) const override { return env_->restart_steps(except); }

  int incarnation() const { return incarnation_; }
  /// The USER_DATA of this service's readers: "armada:NAME#INCARNATION;protocol=1;run=RUNID".
  const std::string& reader_tag() const { return tag_; }
  /// The reader QoS `q` with this service's tag (every reader a service makes uses it).
  dds::qos tagged(const dds::qos& q) const { return dds::qos(q).user_data(tag_); }
  /// Whether writer `w` of `topic` reaches the readers that will use what it writes from
  /// step `k` of its own on: each reader the catalog lists that is up, by the crash
  /// schedule, at the step it uses those samples (catalog::written_ahead, catalog::lag),
  /// in the incarnation that runs then (an unscheduled restart counts as any later one).
  /// With `rejoining_only`, only readers whose scheduled restart comes with the samples
  /// of step k (a step at which a peer rejoins; the others were checked before and may
  /// have died since). A lockstep writer checks this before its first write and before
  /// each step at which a reader rejoins: a volatile sample written before a reader
  /// matched never reaches it.
  bool readers_matched(const dds::writer_base& w, const std::string& topic, std::int64_t k, bool rejoining_only = false);
  /// What all_readers_matched (services.hpp) asks readers_matched() for: the service's
  /// first step (every reader), or a step at which a peer rejoins (only those).
  void set_match_step(std::int64_t k, bool rejoining_only = false) override {
    match_step_ = k;
    match_rejoining_ = rejoining_only;
  }
  std::int64_t match_step() const override { return match_step_; }
  bool match_rejoining() const override { return match_rejoining_; }

  dds::participant& participant() { return pp_; }
  dds::publisher& pub() { return pub_; }
  dds::subscriber& sub() { return sub_; }
  /// The DDS topic of `t` (robot `robot`'s, for a per-robot topic), made on first use (a
  /// participant makes only those its service reads or writes: every topic costs type
  /// lookups). Unchecked: readers and writers come from make_writer / make_reader_qos,
  /// which hold them to the catalog; a tool that stands in for several services
  /// (bench/logger_blast) may use it with env().qos() directly.
  template <dds::topic_type T>
  dds::topic<T>& topic(const topic_def<T>& t, int robot = 0) {
    const std::string name = t.name(robot);
    auto it = topics_.find(name);
    if (it == topics_.end()) it = topics_.emplace(name, std::make_shared<dds::topic<T>>(pp_, name)).first;
    return *static_cast<dds::topic<T>*>(it->second.get());
  }
  /// A writer of `t` (robot `robot`'s), with the topic's QoS. Throws std::logic_error if
  /// the catalog does not list this service as a writer of it.
  template <dds::topic_type T>
  dds::writer<T> make_writer(const topic_def<T>& t, int robot = 0) {
    claim(t, robot, true);
    return dds::writer<T>(pub_, topic(t, robot), env_->qos(t.qos));
  }
  /// The QoS (tagged) of this service's reader of `t` (robot `robot`'s), by its declared
  /// port (the logger's keep every sample). Throws std::logic_error if the catalog does
  /// not list this service as a reader of it.
  dds::qos make_reader_qos(const topic_info& t, int robot = 0);
  /// The topics the catalog lists this service as reading or writing that it has not made
  /// a reader or writer of ("reads JointState_2"): each would hang a writer's wait for its
  /// readers or lose what a volatile writer sends before it is made.
  std::vector<std::string> unmade_ports() const override;

  /// Publishes a ServiceEvent and logs it.
  void event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t related = 0, double value = 0.0,
             std::uint64_t step = 0, const std::string& peer = {}) override;
  /// The same, for something that happened at `wall` [s since the Unix epoch], not now.
  void event_at(double wall, armada_ServiceEventKind kind, const std::string& text, std::uint32_t related = 0, double value = 0.0,
                std::uint64_t step = 0, const std::string& peer = {});
  /// Publishes the logger's progress on RunProgress (EVENT_INFO, "progress", step = k,
  /// value = t [s]) without logging it.
  void progress(std::int64_t k, double t);

  /// Reports the communication incidents of a reader or writer (liveliness changes,
  /// missed deadlines, lost or rejected samples) as events; a reader's data arrival calls
  /// the context's `on_data`. `what` names the stream in messages; `peer` names the
  /// service that writes what `e` reads: when its writers lose liveliness the event names
  /// it and `peer_lost(peer)` turns true until one is back.
  /// `pending`, if given, is set on every data arrival before `on_data(step_input)` runs.
  /// `step_input`: a step may wait for this reader's data. Only those may run a step on
  /// Cyclone's delivering thread; the others (events, reports, lists, progress: topics a
  /// process may also write itself) must not, or a step's write inside their listener
  /// and another thread's write of the same topic would wait for each other.
  void watch(const dds::entity& e, const std::string& what, const std::string& peer = {}, std::atomic<bool>* pending = nullptr,
             bool step_input = true);
  /// A watched reader of `peer` had live writers and has none now.
  bool peer_lost(const std::string& peer) const override;
  /// Rethrows the first exception a data handler threw.
  void rethrow_listener_errors() const;

  /// The service has run its last step: its streams end, so missed deadlines are no
  /// longer counted or reported from here on.
  void streams_ended() override { streams_ended_.store(true); }
  /// DEADLINE_MISSED (requested or offered) reported so far on watched entities.
  std::uint64_t deadline_missed() const override { return deadline_missed_.load(); }
  /// What the service's inboxes took and refused (wire.hpp adds to it).
  intake_counts& intake() { return intake_; }

  /// Publishes the loop timing of a paced service (durable, for the logger's summary),
  /// with the deadline misses its watched entities reported.
  void publish_timing(std::uint64_t ticks, double p50_us, double p99_us, double max_us, std::uint64_t late_inputs) override;
  /// Publishes this service's end-of-run report (ServiceReport, durable).
  void publish_report(std::uint64_t steps, std::uint64_t inputs_lost, std::uint64_t inputs_resumed, std::uint64_t late_steps,
                      std::uint64_t missed_steps) override;

  /// Fills a sample header for step k.
  armada_SampleHeader header(std::int64_t k) const;

private:
  /// Holds a reader or writer of `t` to the catalog (throws std::logic_error naming the
  /// service and the topic) and notes it as made.
  void claim(const topic_info& t, int robot, bool output);
  std::map<std::string, std::shared_ptr<void>> topics_;  // by DDS topic name (dds::topic<T>)
  std::set<std::string> made_;                            // "reads X" / "writes X"
  boost::asio::any_io_executor executor_;
  std::function<void(bool step_input)> on_data_;
  int incarnation_ = 0;
  std::string tag_;
  std::set<std::string> refused_tags_;  // readers of another protocol version, told once each
  std::int64_t match_step_ = 0;
  bool match_rejoining_ = false;
  std::atomic<std::uint64_t> deadline_missed_{0};
  std::atomic<bool> streams_ended_{false};
  intake_counts intake_;
  std::optional<dds::writer<armada_ServiceEvent>> events_;
  std::optional<dds::writer<armada_ServiceEvent>> progress_writer_;
  std::optional<dds::writer<armada_LoopTiming>> timing_writer_;
  std::optional<dds::writer<armada_ServiceReport>> report_writer_;
  std::deque<dds::status_listener> listeners_;
  struct peer_watch {
    std::string peer;
    bool seen_alive = false;
    std::uint32_t alive = 0;
  };
  mutable std::mutex peers_mutex_;
  std::atomic<int> lost_peers_{0};  // watches whose peer is lost now
  std::deque<peer_watch> peer_watches_;
};

/// A writer of one topic as a service's port: made as the catalog lists it (with its
/// topic's QoS), knowing its topic's name (for all_readers_matched, services.hpp).
template <dds::topic_type T>
class out_port {
public:
  out_port(run_context& ctx, const topic_def<T>& t, int robot = 0) : topic_(t.name(robot)), w_(ctx.make_writer(t, robot)) {}
  void write(const T& s) { w_.write(s); }
  const std::string& topic() const { return topic_; }
  const dds::writer<T>& writer() const { return w_; }

private:
  std::string topic_;
  dds::writer<T> w_;
};

}  // namespace armada::svc
