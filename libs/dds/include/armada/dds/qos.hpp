#pragma once
/// Fluent builder over an owned `dds_qos_t`.
#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace armada::dds {

/// "No limit" for durations (maps to DDS_INFINITY).
inline constexpr std::chrono::nanoseconds infinite = std::chrono::nanoseconds::max();

/// Converts a duration to `dds_duration_t` [ns], saturating to DDS_INFINITY.
[[nodiscard]] dds_duration_t to_dds_duration(std::chrono::nanoseconds d) noexcept;

/// An owned set of QoS policies. Only the policies set here are applied; the rest
/// keep Cyclone's defaults (or are inherited from the topic). Every setter returns
/// `*this`, e.g.
///   auto q = qos{}.reliable().keep_last(1).transient_local().deadline(50ms);
/// Put QoS on readers and writers, not topics: creating one topic twice in a
/// participant with different QoS fails with INCONSISTENT_POLICY.
/// Setters with invalid values do not throw; entity creation with the QoS does.
class qos {
public:
  /// An empty QoS. Throws `std::bad_alloc`.
  qos();
  qos(const qos& other);
  qos& operator=(const qos& other);
  qos(qos&& other) noexcept;
  qos& operator=(qos&& other) noexcept;
  ~qos();

  /// RELIABLE; `max_blocking` bounds how long a write may block on a full history.
  qos& reliable(std::chrono::nanoseconds max_blocking = std::chrono::milliseconds(100));
  qos& best_effort();
  /// KEEP_LAST with `depth` >= 1 samples per instance.
  qos& keep_last(std::int32_t depth);
  qos& keep_all();
  qos& volatile_durability();
  /// TRANSIENT_LOCAL: a writer keeps its history for late-joining readers.
  qos& transient_local();
  /// How many samples per instance a TRANSIENT_LOCAL writer keeps for late joiners
  /// (DURABILITY_SERVICE history, KEEP_LAST `depth`; DDS's default is 1).
  qos& durable_depth(std::int32_t depth);
  /// Expected maximum period between samples of an instance.
  qos& deadline(std::chrono::nanoseconds period);
  /// AUTOMATIC liveliness: asserted by the participant while the process runs.
  qos& liveliness_automatic(std::chrono::nanoseconds lease = infinite);
  /// MANUAL_BY_TOPIC liveliness: each write (or `writer::assert_liveliness`) renews it.
  qos& liveliness_manual_by_topic(std::chrono::nanoseconds lease);
  /// Samples expire `duration` after being written.
  qos& lifespan(std::chrono::nanoseconds duration);
  /// Publisher/subscriber partition (one name).
  qos& partition(const std::string& name);
  /// Publisher/subscriber partitions (several names).
  qos& partitions(std::span<const std::string> names);
  /// USER_DATA: opaque bytes that discovery carries to the matched peers (they read them
  /// with `writer_base::matched_readers_user_data`). Not part of matching.
  qos& user_data(std::string_view bytes);
  /// Resource limits; DDS_LENGTH_UNLIMITED (-1) for no limit.
  qos& resource_limits(std::int32_t max_samples, std::int32_t max_instances,
                       std::int32_t max_samples_per_instance);

  [[nodiscard]] const dds_qos_t* get() const noexcept { return qos_; }
  [[nodiscard]] dds_qos_t* get() noexcept { return qos_; }

private:
  dds_qos_t* qos_;
};

}  // namespace armada::dds
