#include "armada/services/context.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace armada::svc {

scenario load_for_service(const service_options& o) {
  // A lease below ~0.1 s expires between two heartbeats on a loaded machine (every peer is
  // taken for dead at once and a run never gets going); above an hour a crash goes unnoticed.
  if (!(o.lease >= min_lease_s && o.lease <= max_lease_s))
    throw input_error(fmt::format("--lease {}: must be between {} and {} s", o.lease, min_lease_s, max_lease_s));
  scenario sc = load_scenario(o.scenario_path, o.seed);
  if (o.mode) sc.mode = *o.mode;
  if (o.rtf) {
    if (!(*o.rtf > 0)) throw input_error("--rtf must be > 0");
    sc.realtime_factor = *o.rtf;
  }
  if (o.duration) override_duration(sc, *o.duration);
  return sc;
}

std::string partition_of(const service_options& o) {
  return o.partition.empty() ? "armada-" + std::to_string(o.run_id) : o.partition;
}

std::string dds_config_of(const service_options& o) {
  if (!o.dds_config.empty()) return o.dds_config;
  dds::loopback_options lo;
  lo.max_auto_participant_index = 60;  // several runs of 12 participants on one host
  lo.lease_duration = std::chrono::milliseconds(static_cast<std::int64_t>(o.lease * 1000));
  return dds::loopback_config_xml(lo);
}

run_context::run_context(const service_options& o, std::uint32_t sender_id, std::string name)
    : opt_(o),
      sc_(load_for_service(o)),
      sender_(sender_id),
      name_(std::move(name)),
      domain_(o.domain, dds_config_of(o)),
      pp_(domain_),
      pub_(pp_, partition_of(o)),
      sub_(pp_, partition_of(o)),
      leader_topic(pp_),
      neighbours_topic(pp_),
      events_topic(pp_),
      timing_topic(pp_),
      link_stats_topic(pp_),
      fault_log_topic(pp_),
      progress_topic(pp_, "RunProgress"),
      signals_(io_, SIGINT, SIGTERM) {
  for (std::size_t i = 1; i <= sc_.sim.followers.size(); ++i) {
    const std::string suffix = "_" + std::to_string(i);
    ee_topics_.emplace_back(pp_, "EndEffectorState" + suffix);
    joint_topics_.emplace_back(pp_, "JointState" + suffix);
    torque_topics_.emplace_back(pp_, "TorqueCommand" + suffix);
    diagnostics_topics_.emplace_back(pp_, "ControllerDiagnostics" + suffix);
    estimate_topics_.emplace_back(pp_, "LeaderEstimate" + suffix);
  }
  signals_.async_wait([this](const boost::system::error_code& ec, int sig) {
    if (!ec) {
      spdlog::info("signal {}: stopping", sig);
      stop_signal_.store(sig);
      request_stop();
    }
  });
  io_thread_ = std::thread([this] { io_.run(); });
  events_.emplace(pub_, events_topic, dds::qos().reliable().keep_last(256).transient_local().durable_depth(256));
}

namespace {
double wall_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

dds::qos run_context::progress_qos() const {
  return dds::qos().reliable().keep_last(1).transient_local().durable_depth(1).liveliness_automatic(
      std::chrono::milliseconds(static_cast<std::int64_t>(opt_.lease * 1000)));
}

void run_context::progress(std::int64_t k, double t) {
  armada_ServiceEvent ev{};
  ev.header = header(k);
  ev.id = sender_;
  ev.kind = armada_EVENT_INFO;
  std::snprintf(ev.text, sizeof ev.text, "progress");
  std::snprintf(ev.service, sizeof ev.service, "%s", name_.c_str());
  ev.value = t;
  ev.wall_time = wall_now();
  try {
    if (!progress_writer_) progress_writer_.emplace(pub_, progress_topic, progress_qos());
    progress_writer_->write(ev);
  } catch (const std::exception& e) {
    spdlog::warn("could not publish progress: {}", e.what());
  }
}

bool run_context::peer_lost(const std::string& peer) const {
  std::lock_guard lock(peers_mutex_);
  for (const auto& w : peer_watches_)
    if (w.peer == peer && w.seen_alive && w.alive == 0) return true;
  return false;
}

void run_context::watch(const dds::entity& e, const std::string& what, dds::status_listener::data_handler on_data,
                        const std::string& peer) {
  peer_watch* pw = nullptr;
  if (!peer.empty()) {
    std::lock_guard lock(peers_mutex_);
    pw = &peer_watches_.emplace_back(peer_watch{peer});
  }
  constexpr std::uint32_t mask = DDS_LIVELINESS_CHANGED_STATUS | DDS_REQUESTED_DEADLINE_MISSED_STATUS |
                                 DDS_OFFERED_DEADLINE_MISSED_STATUS | DDS_SAMPLE_LOST_STATUS | DDS_SAMPLE_REJECTED_STATUS;
  listeners_.emplace_back(
      e, io_.get_executor(),
      [this, what, pw, peer](const dds::status_event& ev) {
        switch (ev.kind) {
          case dds::status_kind::liveliness_changed:
            if (pw) {
              std::lock_guard lock(peers_mutex_);
              pw->alive = ev.current_count;
              pw->seen_alive = pw->seen_alive || ev.current_count > 0;
            }
            // A writer whose process died goes "not alive", or vanishes with its participant's lease.
            if (ev.not_alive_count_change > 0 || ev.current_count_change < 0)
              event(armada_EVENT_LIVELINESS_CHANGED,
                    fmt::format("{}: a writer{} lost liveliness ({} alive, {} not alive)", what,
                                peer.empty() ? "" : " of " + peer, ev.current_count, ev.not_alive_count),
                    0, static_cast<double>(ev.not_alive_count), 0, peer);
            else if (ev.current_count_change > 0)
              spdlog::debug("{}: writer alive ({} alive)", what, ev.current_count);
            break;
          case dds::status_kind::requested_deadline_missed:
          case dds::status_kind::offered_deadline_missed:
            if (streams_ended_.load()) break;
            deadline_missed_ += static_cast<std::uint64_t>(std::max(0, ev.total_count_change));
            event(armada_EVENT_DEADLINE_MISSED, fmt::format("{}: deadline missed ({} in total)", what, ev.total_count), 0,
                  static_cast<double>(std::max(0, ev.total_count_change)), 0, peer);
            break;
          default:
            event(armada_EVENT_WARNING, fmt::format("{}: {} ({} in total)", what, dds::to_string(ev.kind), ev.total_count), 0,
                  static_cast<double>(ev.total_count));
        }
      },
      on_data, mask, dds::data_delivery::inline_on_cyclone_thread);
}

bool run_context::reads_leader(int id) const {
  if (!observer()) return true;
  const auto i = static_cast<Eigen::Index>(id - 1);
  bool b = sc_.sim.leader_weights(i) > 0;
  for (const graph_change& c : sc_.sim.graph_changes) b = b || c.leader_weights(i) > 0;
  return b;
}

dds::qos run_context::timing_qos() { return dds::qos().reliable().keep_last(1).transient_local().durable_depth(1); }

void run_context::publish_timing(const std::string& service, std::uint64_t ticks, double p50_us, double p99_us,
                                 double max_us, std::uint64_t late_inputs) {
  armada_LoopTiming t{};
  t.header = header(steps());
  t.id = sender_;
  std::snprintf(t.service, sizeof t.service, "%s", service.c_str());
  t.ticks = ticks;
  t.lateness_p50_us = p50_us;
  t.lateness_p99_us = p99_us;
  t.lateness_max_us = max_us;
  t.late_inputs = late_inputs;
  t.deadline_missed = deadline_missed();
  try {
    timing_writer_.emplace(pub_, timing_topic, timing_qos());
    timing_writer_->write(t);
  } catch (const std::exception& e) {
    spdlog::warn("could not publish the loop timing: {}", e.what());
  }
}

void run_context::rethrow_listener_errors() const {
  for (const auto& l : listeners_) l.rethrow_data_error();
}

run_context::~run_context() {
  listeners_.clear();
  io_.stop();
  if (io_thread_.joinable()) io_thread_.join();
}

std::chrono::nanoseconds run_context::deadline() const {
  if (lockstep()) return std::chrono::seconds(2);  // a stalled lockstep run
  const double period = sc_.sim.step.seconds() / sc_.realtime_factor;
  return std::chrono::nanoseconds(static_cast<std::int64_t>(sc_.deadline_periods * period * 1e9));
}

dds::qos run_context::state_qos() const {
  dds::qos q;
  // A reliable write blocks while a reader's history is full, and a reader in a process
  // that died stays matched until its lease runs out: the writer must outwait the lease,
  // or a crash would make its peers' writes time out (and fail) too.
  q.reliable(std::chrono::milliseconds(static_cast<std::int64_t>((2 * opt_.lease + 1) * 1000)));
  if (!lockstep()) q.deadline(deadline());
  q.liveliness_automatic(std::chrono::milliseconds(
      static_cast<std::int64_t>(opt_.lease * 1000)));
  if (lockstep()) q.keep_all();
  else q.keep_last(1);
  return q;
}

dds::qos run_context::durable_qos() const {
  dds::qos q;
  q.reliable().transient_local().keep_last(16).durable_depth(16);  // every topology version for late joiners
  return q;
}

armada_SampleHeader run_context::header(std::int64_t k) const {
  armada_SampleHeader h{};
  h.run_id = opt_.run_id;
  h.sender_id = sender_;
  h.step = static_cast<std::uint64_t>(k);
  h.t_ns = sim_time::at_step(k, sc_.sim.step).ns();
  return h;
}

void run_context::event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t related, double value,
                        std::uint64_t step, const std::string& peer) {
  if (kind == armada_EVENT_ERROR) spdlog::error("{}", text);
  else if (kind == armada_EVENT_WARNING || kind == armada_EVENT_DEADLINE_MISSED || kind == armada_EVENT_LIVELINESS_CHANGED ||
           kind == armada_EVENT_INPUT_LOST || kind == armada_EVENT_CRASH_INJECTED || kind == armada_EVENT_RESET)
    spdlog::warn("{}", text);
  else spdlog::info("{}", text);
  armada_ServiceEvent ev{};
  ev.header = header(static_cast<std::int64_t>(step));
  ev.id = sender_;
  ev.kind = kind;
  std::snprintf(ev.text, sizeof ev.text, "%s", text.c_str());
  ev.related_id = related;
  ev.value = value;
  std::snprintf(ev.service, sizeof ev.service, "%s", name_.c_str());
  std::snprintf(ev.peer, sizeof ev.peer, "%s", peer.c_str());
  ev.wall_time = wall_now();
  try {
    events_->write(ev);
  } catch (const std::exception& e) {
    spdlog::warn("could not publish event: {}", e.what());
  }
}

}  // namespace armada::svc
