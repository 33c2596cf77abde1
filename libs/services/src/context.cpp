#include "armada/plants.hpp"
#include "armada/services/context.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>

#include "runtime/protocol.hpp"

namespace armada::svc {

// The sender ids of the service-kind table are the IDL's.
static_assert(row(service_kind::leader).sender_id == armada_LEADER_ID);
static_assert(row(service_kind::topology).sender_id == armada_TOPOLOGY_ID);
static_assert(row(service_kind::logger).sender_id == armada_LOGGER_ID);
static_assert(orchestrator_sender == armada_ORCHESTRATOR_ID);

std::uint32_t sender_of(const std::string& service) {
  if (service == orchestrator_name) return orchestrator_sender;
  const auto id = parse_service_id(service);
  if (!id) throw input_error("'" + service + "' is not a service (" + service_forms_text() + ")");
  return id->sender();
}

scenario load_for_service(const service_options& o) {
  // A lease below ~0.1 s expires between two heartbeats on a loaded machine (every peer is
  // taken for dead at once and a run never gets going); above an hour a crash goes unnoticed.
  if (!(o.lease >= min_lease_s && o.lease <= max_lease_s))
    throw input_error(fmt::format("--lease {}: must be between {} and {} s", o.lease, min_lease_s, max_lease_s));
  scenario sc = load_scenario(o.scenario_path, o.seed, plant_engines(), o.overrides);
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

dds::data_representation representation_of(const scenario& sc) {
  return sc.deploy.dds.representation == dds_representation::xcdr1 ? dds::data_representation::xcdr1
                                                                   : dds::data_representation::xcdr2;
}

// ---------------------------------------------------------------------------------------
// The domain's representation is every participant's (dds::participant(domain)): all the
// services of the process, and those of other processes, read it from the same scenario.
run_env::run_env(const service_options& o)
    : opt_(o), sc_(load_for_service(o)), cat_(sc_), domain_(o.domain, dds_config_of(o), representation_of(sc_)) {}

std::chrono::nanoseconds run_env::deadline() const {
  if (lockstep()) return protocol::stall_report_after;
  const double period = sc_.sim.step.seconds() / sc_.realtime_factor;
  return std::chrono::nanoseconds(static_cast<std::int64_t>(sc_.deadline_periods * period * 1e9));
}

namespace {
std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000)); }
double wall_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The warning of an incompatible-QoS status of watched entity `what` (whose peer is
/// `peer`, if known), for a participant of representation `own`: a peer of another data
/// representation (policy 25) or type definition (24) is named as such, with what to set.
std::string incompatible_qos_text(const dds::status_event& ev, const std::string& what, const std::string& peer,
                                  dds::data_representation own) {
  const bool reader = ev.kind == dds::status_kind::requested_incompatible_qos;
  std::string other = reader ? "a writer" : "a reader";
  if (!peer.empty() && reader) other += " of " + peer;
  const std::string head = fmt::format("{}: {} was not matched ({} incompatible in total): ", what, other, ev.total_count);
  const bool xcdr1 = own == dds::data_representation::xcdr1;
  if (ev.last_policy_id == DDS_DATA_REPRESENTATION_QOS_POLICY_ID)
    return head + (xcdr1 ? "it speaks another data representation (XCDR2: armada's services with dds.representation: xcdr2, "
                           "the default), this run XCDR1; give every service the same dds.representation (docs/protocol.md)"
                         : "it speaks another data representation (XCDR1: Fast DDS, ROS 2), this run XCDR2; set "
                           "dds.representation: xcdr1 in the scenario (docs/protocol.md)");
  if (ev.last_policy_id == DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID)
    return head + fmt::format("its type has the same name but another definition or data representation (this run: {}; a "
                              "service of another build, or one with another dds.representation; docs/protocol.md)",
                              dds::to_string(own));
  return head + fmt::format("QoS policy {} ({}) differs (docs/protocol.md#qos)", ev.last_policy_id,
                            dds::qos_policy_name(ev.last_policy_id));
}
}  // namespace

dds::qos run_env::qos(qos_profile p, bool records) const {
  switch (p) {
    case qos_profile::state: {
      dds::qos q;
      // A reliable write blocks while a reader's history is full, and a reader in a process
      // that died stays matched until its lease runs out: the writer must outwait the lease,
      // or a crash would make its peers' writes time out (and fail) too.
      q.reliable(ms(2 * opt_.lease + 1));
      if (!lockstep()) q.deadline(deadline());
      q.liveliness_automatic(ms(opt_.lease));
      if (lockstep() || records) q.keep_all();
      else q.keep_last(1);
      return q;
    }
    case qos_profile::lists:
      return dds::qos().reliable().transient_local().keep_last(protocol::neighbour_lists_depth).durable_depth(protocol::neighbour_lists_depth);
    case qos_profile::events:
      return dds::qos().reliable().keep_last(protocol::events_depth).transient_local().durable_depth(protocol::events_depth);
    case qos_profile::progress:
      return dds::qos().reliable().keep_last(1).transient_local().durable_depth(1).liveliness_automatic(ms(opt_.lease));
    case qos_profile::report: return dds::qos().reliable().keep_last(1).transient_local().durable_depth(1);
    case qos_profile::link_stats:
      return dds::qos().reliable().keep_last(protocol::link_stats_depth).transient_local().durable_depth(protocol::link_stats_depth);
    case qos_profile::fault_log: return dds::qos().reliable(std::chrono::seconds(5)).keep_all();
  }
  throw std::logic_error("no QoS for this topic profile");
}

// ---------------------------------------------------------------------------------------
std::optional<outage> run_env::outage_of(const std::string& service) const {
  if (const crash_spec* c = crash_of(sc_.crashes, service)) return c->down();
  return std::nullopt;
}

int run_env::incarnation_at(const std::string& service, std::int64_t k) const {
  const std::optional<outage> o = outage_of(service);
  return o && o->until && k >= *o->until ? 1 : 0;
}

std::vector<std::int64_t> run_env::restart_steps(const std::string& except) const {
  std::vector<std::int64_t> out;
  for (const crash_spec& c : sc_.crashes)
    if (c.service != except && c.restart_step) {
      out.push_back(*c.restart_step - 1);
      out.push_back(*c.restart_step);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int protocol_version() { return protocol::version; }

std::string reader_tag_of(const std::string& service, int incarnation, std::uint64_t run_id) {
  std::string t = "armada:";
  t.append(service).append("#").append(std::to_string(incarnation)).append(";protocol=").append(std::to_string(protocol::version));
  t.append(";run=").append(std::to_string(run_id));
  return t;
}

namespace {
/// The unsigned decimal `text` (all of it), or none.
template <class Int>
std::optional<Int> decimal(std::string_view text) {
  Int v{};
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}
}  // namespace

std::optional<reader_tag> parse_reader_tag(const std::string& t) {
  constexpr std::string_view prefix = "armada:";
  if (!t.starts_with(prefix)) return std::nullopt;
  std::string_view rest = std::string_view(t);
  const std::size_t semi = rest.find(';');
  const std::string_view id = rest.substr(0, semi);  // "armada:NAME#N"
  const auto hash = id.rfind('#');
  if (hash == std::string_view::npos || hash <= prefix.size()) return std::nullopt;
  reader_tag out;
  out.service = std::string(id.substr(prefix.size(), hash - prefix.size()));
  const auto inc = decimal<int>(id.substr(hash + 1));
  if (!inc) return std::nullopt;
  out.incarnation = *inc;
  // ";key=value" fields; unknown keys are ignored (a later version may add some).
  for (std::size_t at = semi; at != std::string_view::npos;) {
    const std::size_t next = rest.find(';', at + 1);
    const std::string_view f = rest.substr(at + 1, next == std::string_view::npos ? std::string_view::npos : next - at - 1);
    if (f.starts_with("protocol=")) out.protocol = decimal<int>(f.substr(9));
    else if (f.starts_with("run=")) out.run = decimal<std::uint64_t>(f.substr(4));
    at = next;
  }
  return out;
}

bool run_context::readers_matched(const dds::writer_base& w, const std::string& topic, std::int64_t k, bool rejoining_only) {
  const topic_entry* t = cat().find_topic(topic);
  if (!t) return true;
  const std::int64_t s = k + catalog::written_ahead(topic);  // the step of what it writes now
  std::vector<std::string> tags;
  bool have_tags = false;
  for (const std::string& r : t->readers) {
    const std::int64_t used = s + catalog::lag(topic, r);  // where the reader uses it
    if (!env_->up(r, used)) continue;  // down by the schedule then: not waited for
    if (rejoining_only) {  // only a reader whose new incarnation starts with these samples
      const std::optional<outage> o = env_->outage_of(r);
      if (!o || !o->until || s != *o->until) continue;  // (its first sample: the step it rejoins at)
    }
    if (!have_tags) {
      tags = w.matched_readers_user_data();
      have_tags = true;
    }
    const int want = env_->incarnation_at(r, used);
    const bool have = std::any_of(tags.begin(), tags.end(), [&](const std::string& tag) {
      const auto p = parse_reader_tag(tag);
      if (!p || p->service != r || p->incarnation < want) return false;
      const bool other_run = p->run && *p->run != run_id();
      if (p->protocol == protocol::version && !other_run) return true;
      if (refused_tags_.insert(tag).second) {  // a reader of another protocol version or run: refused, said once
        if (p->protocol != protocol::version)
          event(armada_EVENT_ERROR,
                fmt::format("{} speaks armada protocol {}, this run speaks {}: refused (its reader of {} is not counted; "
                            "see docs/protocol.md)",
                            r, p->protocol ? std::to_string(*p->protocol) : std::string("(none: no ';protocol=' in its USER_DATA)"),
                            protocol::version, topic),
                0, 0.0, 0, r);
        else
          event(armada_EVENT_ERROR,
                fmt::format("{}'s reader of {} is of run {}, this run is {}: refused (a wrong --run-id?)", r, topic, *p->run, run_id()), 0,
                0.0, 0, r);
      }
      return false;
    });
    if (!have) return false;
  }
  return true;
}

run_context::run_context(run_env& env, std::string name, std::shared_ptr<spdlog::logger> log,
                         boost::asio::any_io_executor executor, std::function<void(bool step_input)> on_data, int incarnation)
    : env_(&env),
      name_(std::move(name)),
      sender_(sender_of(name_)),
      log_(std::move(log)),
      pp_(env.domain()),
      pub_(pp_, partition_of(env.options())),
      sub_(pp_, partition_of(env.options())),
      executor_(std::move(executor)),
      on_data_(std::move(on_data)),
      incarnation_(incarnation),
      tag_(reader_tag_of(name_, incarnation, env.run_id())) {
  // Every writer this service needs at its end exists from the start: DDS entities must not
  // be created from inside a listener, where a host of one service runs its steps.
  events_.emplace(make_writer(topics::events));
  auto writes = [&](const topic_info& t) { return cat().writes(name_, t.name()); };
  if (writes(topics::progress)) progress_writer_.emplace(make_writer(topics::progress));
  if (writes(topics::loop_timing)) timing_writer_.emplace(make_writer(topics::loop_timing));
  if (writes(topics::service_report)) report_writer_.emplace(make_writer(topics::service_report));
}

void run_context::claim(const topic_info& t, int robot, bool output) {
  const std::string topic = t.name(robot);
  const bool listed = output ? cat().writes(name_, topic) : cat().reads(name_, topic);
  if (!listed) {
    std::string msg = name_;
    msg.append(output ? " makes a writer of " : " makes a reader of ").append(topic);
    msg.append(", which the catalog does not list it as ").append(output ? "writing" : "reading");
    msg.append(" in this run (declare the port in libs/services/src/ports.cpp)");
    throw std::logic_error(msg);
  }
  made_.insert(std::string(output ? "writes " : "reads ").append(topic));
}

dds::qos run_context::make_reader_qos(const topic_info& t, int robot) {
  claim(t, robot, false);
  const auto id = parse_service_id(name_);
  const port_decl* p = find_port(id ? ports_of(id->kind) : orchestrator_ports(), t, false);
  return tagged(env_->qos(t.qos, p && p->records));
}

std::vector<std::string> run_context::unmade_ports() const {
  std::vector<std::string> out;
  const service_entry& me = cat().service(name_);
  auto check = [&](const std::string& what) {
    if (!made_.count(what) && std::find(out.begin(), out.end(), what) == out.end()) out.push_back(what);
  };
  for (const input_port& in : me.inputs) check("reads " + in.topic);
  for (const std::string& topic : me.outputs) check("writes " + topic);
  return out;
}

run_context::~run_context() { listeners_.clear(); }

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
    if (progress_writer_) progress_writer_->write(ev);
  } catch (const std::exception& e) {
    log_->warn("could not publish progress: {}", e.what());
  }
}

bool run_context::peer_lost(const std::string& peer) const {
  if (lost_peers_.load(std::memory_order_acquire) == 0) return false;  // the step path: nobody is lost
  std::lock_guard lock(peers_mutex_);
  for (const auto& w : peer_watches_)
    if (w.peer == peer && w.seen_alive && w.alive == 0) return true;
  return false;
}

void run_context::watch(const dds::entity& e, const std::string& what, const std::string& peer, std::atomic<bool>* pending,
                        bool step_input) {
  peer_watch* pw = nullptr;
  if (!peer.empty()) {
    std::lock_guard lock(peers_mutex_);
    pw = &peer_watches_.emplace_back(peer_watch{peer});
  }
  constexpr std::uint32_t mask = DDS_LIVELINESS_CHANGED_STATUS | DDS_REQUESTED_DEADLINE_MISSED_STATUS |
                                 DDS_OFFERED_DEADLINE_MISSED_STATUS | DDS_SAMPLE_LOST_STATUS | DDS_SAMPLE_REJECTED_STATUS |
                                 DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS | DDS_OFFERED_INCOMPATIBLE_QOS_STATUS;
  const bool reader = pending != nullptr;  // a reader whose arrivals are tracked (inbox::watch)
  listeners_.emplace_back(
      e, executor_,
      [this, what, pw, peer](const dds::status_event& ev) {
        switch (ev.kind) {
          case dds::status_kind::liveliness_changed:
            if (pw) {
              std::lock_guard lock(peers_mutex_);
              const bool was_lost = pw->seen_alive && pw->alive == 0;
              pw->alive = ev.current_count;
              pw->seen_alive = pw->seen_alive || ev.current_count > 0;
              const bool is_lost = pw->seen_alive && pw->alive == 0;
              if (is_lost != was_lost) lost_peers_.fetch_add(is_lost ? 1 : -1, std::memory_order_release);
            }
            // A writer whose process died goes "not alive", or vanishes with its participant's lease.
            if (ev.not_alive_count_change > 0 || ev.current_count_change < 0)
              event(armada_EVENT_LIVELINESS_CHANGED,
                    fmt::format("{}: a writer{} lost liveliness ({} alive, {} not alive)", what,
                                peer.empty() ? "" : " of " + peer, ev.current_count, ev.not_alive_count),
                    0, static_cast<double>(ev.not_alive_count), 0, peer);
            else if (ev.current_count_change > 0)
              log_->debug("{}: writer alive ({} alive)", what, ev.current_count);
            if (on_data_) on_data_(false);  // a step may be able to go on without it now (on the executor)
            break;
          case dds::status_kind::requested_deadline_missed:
          case dds::status_kind::offered_deadline_missed:
            if (streams_ended_.load()) break;
            deadline_missed_ += static_cast<std::uint64_t>(std::max(0, ev.total_count_change));
            event(armada_EVENT_DEADLINE_MISSED, fmt::format("{}: deadline missed ({} in total)", what, ev.total_count), 0,
                  static_cast<double>(std::max(0, ev.total_count_change)), 0, peer);
            break;
          case dds::status_kind::requested_incompatible_qos:
          case dds::status_kind::offered_incompatible_qos:
            event(armada_EVENT_WARNING, incompatible_qos_text(ev, what, peer, pp_.representation()), 0,
                  static_cast<double>(ev.total_count), 0, peer);
            break;
          default:
            event(armada_EVENT_WARNING, fmt::format("{}: {} ({} in total)", what, dds::to_string(ev.kind), ev.total_count), 0,
                  static_cast<double>(ev.total_count));
        }
      },
      reader ? dds::status_listener::data_handler([this, pending, step_input] {
        if (pending) pending->store(true);
        if (on_data_) on_data_(step_input);
      })
             : dds::status_listener::data_handler{},
      mask,
      dds::data_delivery::inline_on_cyclone_thread);
}

void run_context::rethrow_listener_errors() const {
  for (const auto& l : listeners_) l.rethrow_data_error();
}

void run_context::publish_timing(std::uint64_t ticks, double p50_us, double p99_us, double max_us, std::uint64_t late_inputs) {
  armada_LoopTiming t{};
  t.header = header(steps());
  t.id = sender_;
  std::snprintf(t.service, sizeof t.service, "%s", name_.c_str());
  t.ticks = ticks;
  t.lateness_p50_us = p50_us;
  t.lateness_p99_us = p99_us;
  t.lateness_max_us = max_us;
  t.late_inputs = late_inputs;
  t.deadline_missed = deadline_missed();
  try {
    if (timing_writer_) timing_writer_->write(t);
  } catch (const std::exception& e) {
    log_->warn("could not publish the loop timing: {}", e.what());
  }
}

void run_context::publish_report(std::uint64_t steps, std::uint64_t inputs_lost, std::uint64_t inputs_resumed,
                                 std::uint64_t late_steps, std::uint64_t missed_steps) {
  armada_ServiceReport r{};
  r.header = header(this->steps());
  std::snprintf(r.service, sizeof r.service, "%s", name_.c_str());
  r.steps = steps;
  r.received = intake_.received;
  for (std::size_t i = 0; i < intake_.rejected.size(); ++i) r.rejected[i] = intake_.rejected[i];
  r.inputs_lost = inputs_lost;
  r.inputs_resumed = inputs_resumed;
  r.late_steps = late_steps;
  r.missed_steps = missed_steps;
  r.deadline_missed = deadline_missed();
  try {
    if (report_writer_) report_writer_->write(r);
  } catch (const std::exception& e) {
    log_->warn("could not publish the service report: {}", e.what());
  }
}

armada_SampleHeader run_context::header(std::int64_t k) const {
  armada_SampleHeader h{};
  h.run_id = run_id();
  h.sender_id = sender_;
  h.step = static_cast<std::uint64_t>(k);
  h.t_ns = sim_time::at_step(k, sc().sim.step).ns();
  return h;
}

void run_context::event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t related, double value,
                        std::uint64_t step, const std::string& peer) {
  event_at(wall_now(), kind, text, related, value, step, peer);
}

void run_context::event_at(double wall, armada_ServiceEventKind kind, const std::string& text, std::uint32_t related, double value,
                           std::uint64_t step, const std::string& peer) {
  if (kind == armada_EVENT_ERROR) log_->error("{}", text);
  else if (kind == armada_EVENT_WARNING || kind == armada_EVENT_DEADLINE_MISSED || kind == armada_EVENT_LIVELINESS_CHANGED ||
           kind == armada_EVENT_INPUT_LOST || kind == armada_EVENT_CRASH_INJECTED || kind == armada_EVENT_RESET)
    log_->warn("{}", text);
  else log_->info("{}", text);
  armada_ServiceEvent ev{};
  ev.header = header(static_cast<std::int64_t>(step));
  ev.id = sender_;
  ev.kind = kind;
  std::snprintf(ev.text, sizeof ev.text, "%s", text.c_str());
  ev.related_id = related;
  ev.value = value;
  std::snprintf(ev.service, sizeof ev.service, "%s", name_.c_str());
  std::snprintf(ev.peer, sizeof ev.peer, "%s", peer.c_str());
  ev.wall_time = wall;
  try {
    events_->write(ev);
  } catch (const std::exception& e) {
    log_->warn("could not publish event: {}", e.what());
  }
}

}  // namespace armada::svc
