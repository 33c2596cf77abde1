#include "armada/dds/events.hpp"

#include "armada/dds/error.hpp"
#include "detail.hpp"

#include <boost/asio/post.hpp>

#include <atomic>
#include <iterator>
#include <string>
#include <exception>
#include <mutex>
#include <new>
#include <utility>

namespace armada::dds {
namespace detail {

struct listener_state : std::enable_shared_from_this<listener_state> {
  listener_state(boost::asio::any_io_executor ex, status_listener::status_handler s,
                 status_listener::data_handler d, data_delivery how)
      : executor(std::move(ex)), on_status(std::move(s)), on_data(std::move(d)), delivery(how) {}

  void data_arrived() noexcept {
    if (delivery == data_delivery::posted) {
      post_data();
      return;
    }
    if (failed.load(std::memory_order_acquire))
      return;
    try {
      on_data();
    } catch (...) {
      {
        std::lock_guard lock(error_mutex);
        if (!error)
          error = std::current_exception();
      }
      failed.store(true, std::memory_order_release);
      try {
        std::rethrow_exception(std::current_exception());
      } catch (const std::exception& e) {
        log_dropped("data-available (inline handler failed; no further calls)", e.what());
      } catch (...) {
        log_dropped("data-available (inline handler failed; no further calls)", "unknown exception");
      }
    }
  }

  // Called on Cyclone threads: copy, post, never throw.
  void post_status(const status_event& ev) noexcept {
    try {
      boost::asio::post(executor, [self = weak_from_this(), ev] {
        if (auto s = self.lock(); s && s->on_status)
          s->on_status(ev);
      });
    } catch (const std::exception& e) {
      log_dropped("status", e.what());
    } catch (...) {
      log_dropped("status", "unknown exception");
    }
  }

  void post_data() noexcept {
    // At most one pending call: the handler takes everything available, and the
    // flag is cleared before it runs, so a sample arriving later posts again.
    if (data_pending.exchange(true))
      return;
    try {
      boost::asio::post(executor, [self = weak_from_this()] {
        if (auto s = self.lock()) {
          s->data_pending = false;
          s->on_data();
        }
      });
    } catch (const std::exception& e) {
      data_pending = false;
      log_dropped("data-available", e.what());
    } catch (...) {
      data_pending = false;
      log_dropped("data-available", "unknown exception");
    }
  }

  static void log_dropped(const char* what, const char* why) noexcept {
    try {
      logger().error("dropped a {} event: {}", what, why);
    } catch (...) {
    }
  }

  boost::asio::any_io_executor executor;
  status_listener::status_handler on_status;
  status_listener::data_handler on_data;
  std::atomic<bool> data_pending{false};
  data_delivery delivery;
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::exception_ptr error;
};

}  // namespace detail

namespace {

using detail::listener_state;

status_event make_event(status_kind kind, dds_entity_t e) noexcept {
  status_event ev;
  ev.kind = kind;
  ev.entity = e;
  ev.raised_at = std::chrono::steady_clock::now();
  return ev;
}

listener_state& state_of(void* arg) noexcept { return *static_cast<listener_state*>(arg); }

extern "C" {

static void on_requested_deadline_missed(dds_entity_t e, const dds_requested_deadline_missed_status_t st,
                                         void* arg) noexcept {
  auto ev = make_event(status_kind::requested_deadline_missed, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.last_handle = st.last_instance_handle;
  state_of(arg).post_status(ev);
}

static void on_offered_deadline_missed(dds_entity_t e, const dds_offered_deadline_missed_status_t st,
                                       void* arg) noexcept {
  auto ev = make_event(status_kind::offered_deadline_missed, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.last_handle = st.last_instance_handle;
  state_of(arg).post_status(ev);
}

static void on_liveliness_changed(dds_entity_t e, const dds_liveliness_changed_status_t st,
                                  void* arg) noexcept {
  auto ev = make_event(status_kind::liveliness_changed, e);
  ev.current_count = st.alive_count;
  ev.current_count_change = st.alive_count_change;
  ev.not_alive_count = st.not_alive_count;
  ev.not_alive_count_change = st.not_alive_count_change;
  ev.last_handle = st.last_publication_handle;
  state_of(arg).post_status(ev);
}

static void on_liveliness_lost(dds_entity_t e, const dds_liveliness_lost_status_t st, void* arg) noexcept {
  auto ev = make_event(status_kind::liveliness_lost, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  state_of(arg).post_status(ev);
}

static void on_sample_lost(dds_entity_t e, const dds_sample_lost_status_t st, void* arg) noexcept {
  auto ev = make_event(status_kind::sample_lost, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  state_of(arg).post_status(ev);
}

static void on_sample_rejected(dds_entity_t e, const dds_sample_rejected_status_t st, void* arg) noexcept {
  auto ev = make_event(status_kind::sample_rejected, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.last_reason = st.last_reason;
  ev.last_handle = st.last_instance_handle;
  state_of(arg).post_status(ev);
}

static void on_requested_incompatible_qos(dds_entity_t e, const dds_requested_incompatible_qos_status_t st,
                                          void* arg) noexcept {
  auto ev = make_event(status_kind::requested_incompatible_qos, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.last_policy_id = st.last_policy_id;
  state_of(arg).post_status(ev);
}

static void on_offered_incompatible_qos(dds_entity_t e, const dds_offered_incompatible_qos_status_t st,
                                        void* arg) noexcept {
  auto ev = make_event(status_kind::offered_incompatible_qos, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.last_policy_id = st.last_policy_id;
  state_of(arg).post_status(ev);
}

static void on_publication_matched(dds_entity_t e, const dds_publication_matched_status_t st,
                                   void* arg) noexcept {
  auto ev = make_event(status_kind::publication_matched, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.current_count = st.current_count;
  ev.current_count_change = st.current_count_change;
  ev.last_handle = st.last_subscription_handle;
  state_of(arg).post_status(ev);
}

static void on_subscription_matched(dds_entity_t e, const dds_subscription_matched_status_t st,
                                    void* arg) noexcept {
  auto ev = make_event(status_kind::subscription_matched, e);
  ev.total_count = st.total_count;
  ev.total_count_change = st.total_count_change;
  ev.current_count = st.current_count;
  ev.current_count_change = st.current_count_change;
  ev.last_handle = st.last_publication_handle;
  state_of(arg).post_status(ev);
}

static void on_data_available(dds_entity_t, void* arg) noexcept { state_of(arg).data_arrived(); }

}  // extern "C"

// Reports status changes that happened before the listener was attached (e.g. a
// match made while the reader was created). dds_get_*_status resets the change
// counters under the same lock as a listener invocation, so a change is reported
// either here or by the listener, never twice. (The status flags cannot be used to
// find raised statuses: Cyclone does not set them for statuses outside the entity's
// enabled mask, which by default excludes e.g. SUBSCRIPTION_MATCHED.) A getter for
// a status the entity kind lacks fails and is skipped.
template <class Status, class Callback, class Changed>
void replay(dds_entity_t e, listener_state& s, std::uint32_t mask, std::uint32_t bit,
            dds_return_t (*get)(dds_entity_t, Status*), Callback cb, Changed changed) {
  Status st{};
  if ((mask & bit) != 0 && get(e, &st) == DDS_RETCODE_OK && changed(st))
    cb(e, st, &s);
}

template <class Status>
bool total_changed(const Status& st) {
  return st.total_count_change != 0;
}

template <class Status>
bool match_changed(const Status& st) {
  return st.total_count_change != 0 || st.current_count_change != 0;
}

void replay_changes(dds_entity_t e, std::uint32_t mask, listener_state& s) {
  replay(e, s, mask, DDS_REQUESTED_DEADLINE_MISSED_STATUS, dds_get_requested_deadline_missed_status,
         on_requested_deadline_missed, total_changed<dds_requested_deadline_missed_status_t>);
  replay(e, s, mask, DDS_OFFERED_DEADLINE_MISSED_STATUS, dds_get_offered_deadline_missed_status,
         on_offered_deadline_missed, total_changed<dds_offered_deadline_missed_status_t>);
  replay(e, s, mask, DDS_LIVELINESS_CHANGED_STATUS, dds_get_liveliness_changed_status,
         on_liveliness_changed, [](const dds_liveliness_changed_status_t& st) {
           return st.alive_count_change != 0 || st.not_alive_count_change != 0;
         });
  replay(e, s, mask, DDS_LIVELINESS_LOST_STATUS, dds_get_liveliness_lost_status, on_liveliness_lost,
         total_changed<dds_liveliness_lost_status_t>);
  replay(e, s, mask, DDS_SAMPLE_LOST_STATUS, dds_get_sample_lost_status, on_sample_lost,
         total_changed<dds_sample_lost_status_t>);
  replay(e, s, mask, DDS_SAMPLE_REJECTED_STATUS, dds_get_sample_rejected_status, on_sample_rejected,
         total_changed<dds_sample_rejected_status_t>);
  replay(e, s, mask, DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS, dds_get_requested_incompatible_qos_status,
         on_requested_incompatible_qos, total_changed<dds_requested_incompatible_qos_status_t>);
  replay(e, s, mask, DDS_OFFERED_INCOMPATIBLE_QOS_STATUS, dds_get_offered_incompatible_qos_status,
         on_offered_incompatible_qos, total_changed<dds_offered_incompatible_qos_status_t>);
  replay(e, s, mask, DDS_PUBLICATION_MATCHED_STATUS, dds_get_publication_matched_status,
         on_publication_matched, match_changed<dds_publication_matched_status_t>);
  replay(e, s, mask, DDS_SUBSCRIPTION_MATCHED_STATUS, dds_get_subscription_matched_status,
         on_subscription_matched, match_changed<dds_subscription_matched_status_t>);
}

// Owns a dds_listener_t for the duration of dds_set_listener (which copies it).
struct listener_ptr {
  dds_listener_t* p;
  ~listener_ptr() { dds_delete_listener(p); }
};

}  // namespace

std::string_view to_string(status_kind kind) noexcept {
  switch (kind) {
    case status_kind::requested_deadline_missed: return "requested_deadline_missed";
    case status_kind::offered_deadline_missed: return "offered_deadline_missed";
    case status_kind::liveliness_changed: return "liveliness_changed";
    case status_kind::liveliness_lost: return "liveliness_lost";
    case status_kind::sample_lost: return "sample_lost";
    case status_kind::sample_rejected: return "sample_rejected";
    case status_kind::requested_incompatible_qos: return "requested_incompatible_qos";
    case status_kind::offered_incompatible_qos: return "offered_incompatible_qos";
    case status_kind::publication_matched: return "publication_matched";
    case status_kind::subscription_matched: return "subscription_matched";
  }
  return "unknown";
}

std::string qos_policy_name(std::uint32_t policy_id) {
  // In the order of dds_qos_policy_id_t (dds/ddsc/dds_public_qosdefs.h), from 1.
  static constexpr const char* names[] = {
      "user data", "durability", "presentation", "deadline", "latency budget", "ownership", "ownership strength",
      "liveliness", "time-based filter", "partition", "reliability", "destination order", "history", "resource limits",
      "entity factory", "writer data lifecycle", "reader data lifecycle", "topic data", "group data", "transport priority",
      "lifespan", "durability service", "property", "type consistency", "data representation"};
  static_assert(std::size(names) == DDS_DATA_REPRESENTATION_QOS_POLICY_ID);
  static_assert(DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID == 24 && DDS_DATA_REPRESENTATION_QOS_POLICY_ID == 25);
  if (policy_id >= 1 && policy_id <= std::size(names)) return names[policy_id - 1];
  return "policy " + std::to_string(policy_id);
}

std::uint32_t status_bit(status_kind kind) noexcept {
  switch (kind) {
    case status_kind::requested_deadline_missed: return DDS_REQUESTED_DEADLINE_MISSED_STATUS;
    case status_kind::offered_deadline_missed: return DDS_OFFERED_DEADLINE_MISSED_STATUS;
    case status_kind::liveliness_changed: return DDS_LIVELINESS_CHANGED_STATUS;
    case status_kind::liveliness_lost: return DDS_LIVELINESS_LOST_STATUS;
    case status_kind::sample_lost: return DDS_SAMPLE_LOST_STATUS;
    case status_kind::sample_rejected: return DDS_SAMPLE_REJECTED_STATUS;
    case status_kind::requested_incompatible_qos: return DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS;
    case status_kind::offered_incompatible_qos: return DDS_OFFERED_INCOMPATIBLE_QOS_STATUS;
    case status_kind::publication_matched: return DDS_PUBLICATION_MATCHED_STATUS;
    case status_kind::subscription_matched: return DDS_SUBSCRIPTION_MATCHED_STATUS;
  }
  return 0;
}

status_listener::status_listener(const entity& target, boost::asio::any_io_executor executor,
                                 status_handler on_status, data_handler on_data, std::uint32_t mask,
                                 data_delivery delivery)
    : state_(std::make_shared<listener_state>(std::move(executor), std::move(on_status),
                                              std::move(on_data), delivery)) {
  listener_ptr l{dds_create_listener(state_.get())};
  if (l.p == nullptr)
    throw std::bad_alloc();
  if (mask & DDS_REQUESTED_DEADLINE_MISSED_STATUS)
    dds_lset_requested_deadline_missed(l.p, on_requested_deadline_missed);
  if (mask & DDS_OFFERED_DEADLINE_MISSED_STATUS)
    dds_lset_offered_deadline_missed(l.p, on_offered_deadline_missed);
  if (mask & DDS_LIVELINESS_CHANGED_STATUS)
    dds_lset_liveliness_changed(l.p, on_liveliness_changed);
  if (mask & DDS_LIVELINESS_LOST_STATUS)
    dds_lset_liveliness_lost(l.p, on_liveliness_lost);
  if (mask & DDS_SAMPLE_LOST_STATUS)
    dds_lset_sample_lost(l.p, on_sample_lost);
  if (mask & DDS_SAMPLE_REJECTED_STATUS)
    dds_lset_sample_rejected(l.p, on_sample_rejected);
  if (mask & DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS)
    dds_lset_requested_incompatible_qos(l.p, on_requested_incompatible_qos);
  if (mask & DDS_OFFERED_INCOMPATIBLE_QOS_STATUS)
    dds_lset_offered_incompatible_qos(l.p, on_offered_incompatible_qos);
  if (mask & DDS_PUBLICATION_MATCHED_STATUS)
    dds_lset_publication_matched(l.p, on_publication_matched);
  if (mask & DDS_SUBSCRIPTION_MATCHED_STATUS)
    dds_lset_subscription_matched(l.p, on_subscription_matched);
  if (state_->on_data)
    dds_lset_data_available(l.p, on_data_available);

  check(dds_set_listener(target.get(), l.p), "dds_set_listener");
  target_ = target.get();

  replay_changes(target_, mask, *state_);
  // Data that arrived before the listener: one call lets the handler take it.
  std::uint32_t data = 0;
  if (state_->on_data && dds_read_status(target_, &data, DDS_DATA_AVAILABLE_STATUS) == DDS_RETCODE_OK &&
      data != 0)
    state_->data_arrived();
}

void status_listener::rethrow_data_error() const {
  if (!state_ || !state_->failed.load(std::memory_order_acquire))
    return;
  std::exception_ptr e;
  {
    std::lock_guard lock(state_->error_mutex);
    e = state_->error;
  }
  if (e)
    std::rethrow_exception(e);
}

status_listener::status_listener(status_listener&& other) noexcept
    : target_(std::exchange(other.target_, 0)), state_(std::move(other.state_)) {}

status_listener& status_listener::operator=(status_listener&& other) noexcept {
  if (this != &other) {
    detach();
    target_ = std::exchange(other.target_, 0);
    state_ = std::move(other.state_);
  }
  return *this;
}

status_listener::~status_listener() { detach(); }

void status_listener::detach() noexcept {
  // dds_set_listener waits for a callback in progress; afterwards none can start,
  // so the raw state pointer held by Cyclone is no longer used. It fails quietly
  // when the entity is already deleted (which also stopped the callbacks).
  if (target_ > 0)
    static_cast<void>(dds_set_listener(target_, nullptr));
  target_ = 0;
  state_.reset();
}

}  // namespace armada::dds
