#pragma once
/// DDS status changes and data arrival, delivered as plain values to handlers that
/// run on a Boost.Asio executor (an io_context or a strand), never on Cyclone's
/// threads.
#include "armada/dds/entity.hpp"

#include <boost/asio/any_io_executor.hpp>
#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace armada::dds {

namespace detail {
struct listener_state;
}  // namespace detail

/// The communication statuses `status_listener` reports.
enum class status_kind {
  requested_deadline_missed,  ///< reader: an instance got no sample within the deadline
  offered_deadline_missed,    ///< writer: it wrote no sample of an instance within the deadline
  liveliness_changed,         ///< reader: a matched writer became alive or not alive
  liveliness_lost,            ///< writer: it failed to assert liveliness within its lease
  sample_lost,                ///< reader: a sample was lost in transport
  sample_rejected,            ///< reader: a sample was refused (resource limits)
  requested_incompatible_qos, ///< reader: a writer was not matched because of QoS
  offered_incompatible_qos,   ///< writer: a reader was not matched because of QoS
  publication_matched,        ///< writer: a reader was matched or unmatched
  subscription_matched,       ///< reader: a writer was matched or unmatched
};

[[nodiscard]] std::string_view to_string(status_kind kind) noexcept;

/// The DDS status bit (DDS_*_STATUS) of `kind`.
[[nodiscard]] std::uint32_t status_bit(status_kind kind) noexcept;

/// The name of a QoS policy id (`status_event::last_policy_id` of an incompatible-QoS
/// status): "deadline", "type consistency" (24), "data representation" (25), ...;
/// "policy N" for an id Cyclone 0.10 does not define.
[[nodiscard]] std::string qos_policy_name(std::uint32_t policy_id);

/// Every status reported by `status_listener`.
inline constexpr std::uint32_t all_statuses =
    DDS_REQUESTED_DEADLINE_MISSED_STATUS | DDS_OFFERED_DEADLINE_MISSED_STATUS |
    DDS_LIVELINESS_CHANGED_STATUS | DDS_LIVELINESS_LOST_STATUS | DDS_SAMPLE_LOST_STATUS |
    DDS_SAMPLE_REJECTED_STATUS | DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS |
    DDS_OFFERED_INCOMPATIBLE_QOS_STATUS | DDS_PUBLICATION_MATCHED_STATUS |
    DDS_SUBSCRIPTION_MATCHED_STATUS;

/// One status change, copied out of Cyclone's status struct. Fields that do not
/// apply to `kind` are 0.
struct status_event {
  status_kind kind{};
  dds_entity_t entity = 0;                ///< the reader or writer concerned
  std::uint32_t total_count = 0;          ///< cumulative count (all but liveliness_changed)
  std::int32_t total_count_change = 0;    ///< change since the previous report
  std::uint32_t current_count = 0;        ///< *_matched: matched now; liveliness_changed: alive writers
  std::int32_t current_count_change = 0;
  std::uint32_t not_alive_count = 0;      ///< liveliness_changed: writers not alive
  std::int32_t not_alive_count_change = 0;
  /// Last instance (deadline missed, sample rejected) or last publication/subscription
  /// (matched, liveliness_changed) concerned.
  dds_instance_handle_t last_handle = 0;
  std::uint32_t last_policy_id = 0;       ///< *_incompatible_qos: the offending QoS policy id
  dds_sample_rejected_status_kind last_reason = DDS_NOT_REJECTED;  ///< sample_rejected
  /// When Cyclone reported it (before the hop to the executor).
  std::chrono::steady_clock::time_point raised_at{};
};

/// Where `status_listener` runs its data handler.
enum class data_delivery {
  /// Posted to the executor, coalesced: at most one call is pending.
  posted,
  /// Called on the Cyclone thread that delivered the data, before the listener
  /// returns: one thread hop less, for latency-critical loops (lockstep). The
  /// handler must be short, must not delete DDS entities and must guard its own
  /// state (Cyclone may call it from more than one thread). An exception it throws
  /// is caught there: it is logged, kept (see `rethrow_data_error`) and no further
  /// data calls are made.
  inline_on_cyclone_thread,
};

/// Attaches a DDS listener to one reader or writer and posts what it reports to an
/// Asio executor:
///  - each status in `mask` as a `status_event` to `on_status`;
///  - data arrival (readers, only if `on_data` is set) to `on_data`, posted and
///    coalesced (at most one call is pending; the handler should take everything
///    available), or inline on Cyclone's thread (see `data_delivery`).
/// Statuses already raised before the listener was attached (e.g. a match made
/// during reader creation) are reported once at attach time.
///
/// Threading: the C callbacks only copy the status and post; they are noexcept
/// and swallow (and log) any failure. The handlers run wherever the executor runs
/// them; an exception a handler throws leaves `io_context::run` on that thread.
/// Destruction detaches the DDS listener (waiting for a C callback in progress, so
/// do not destroy it from inside a Cyclone callback); handlers still queued on the
/// executor then do nothing. Destroying the entity first is also safe.
/// The entity's listener is replaced: use one `status_listener` per entity.
class status_listener {
public:
  using status_handler = std::function<void(const status_event&)>;
  using data_handler = std::function<void()>;

  /// Throws `armada::dds::error` (e.g. BAD_PARAMETER for an empty entity).
  status_listener(const entity& target, boost::asio::any_io_executor executor,
                  status_handler on_status, data_handler on_data = {},
                  std::uint32_t mask = all_statuses, data_delivery delivery = data_delivery::posted);
  status_listener(const status_listener&) = delete;
  status_listener& operator=(const status_listener&) = delete;
  status_listener(status_listener&& other) noexcept;
  status_listener& operator=(status_listener&& other) noexcept;
  ~status_listener();

  /// Rethrows, on the calling thread, the first exception an inline data handler
  /// threw (no-op if none did).
  void rethrow_data_error() const;

private:
  void detach() noexcept;

  dds_entity_t target_ = 0;
  // Shared with the handlers queued on the executor (they hold weak references),
  // because those may run after this object is gone.
  std::shared_ptr<detail::listener_state> state_;
};

}  // namespace armada::dds
