#pragma once
/// Typed data writers.
#include "armada/dds/entity.hpp"
#include "armada/dds/error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/qos.hpp"
#include "armada/dds/topic.hpp"

#include <dds/dds.h>

#include <chrono>
#include <string>
#include <vector>
#include <cstddef>

namespace armada::dds {

/// Type-independent part of `writer<T>`.
class writer_base : public entity {
public:
  /// Renews MANUAL_BY_TOPIC liveliness without writing, postponing LIVELINESS_LOST
  /// by one lease. Once liveliness is lost, Cyclone 0.10.2 makes the writer alive
  /// again only on the next write, not on this call (measured). Throws
  /// `armada::dds::error`.
  void assert_liveliness();
  /// Sends what write batching (`loopback_options::write_batch`) holds back
  /// (dds_write_flush reports no errors in 0.10).
  void flush();
  /// Number of currently matched readers. Throws `armada::dds::error`.
  [[nodiscard]] std::size_t matched_count() const;
  /// The USER_DATA of every matched reader (qos::user_data; empty for a reader without),
  /// one entry per reader. Allocates: for start-up and rare checks, not the step loop.
  /// Throws `armada::dds::error`.
  [[nodiscard]] std::vector<std::string> matched_readers_user_data() const;
  /// Polls (1 ms period) until at least `n` readers are matched; false on timeout.
  /// For start-up and tests, not for the step loop. Throws `armada::dds::error`.
  [[nodiscard]] bool wait_for_matched(std::size_t n, std::chrono::nanoseconds timeout) const;

protected:
  writer_base(const publisher& pub, const entity& tp, const dds_qos_t* q);
};

/// A writer of samples of `T` (an idlc-generated C struct). For sequences in `T`,
/// see `borrow` in `armada/dds/sequence.hpp` to write from caller storage.
/// Cyclone serialises each sample into a fresh buffer: a write allocates inside
/// Cyclone, whatever the caller does.
template <topic_type T>
class writer : public writer_base {
public:
  /// Throws `armada::dds::error` (e.g. INCONSISTENT_POLICY for contradictory QoS).
  writer(const publisher& pub, const topic<T>& tp) : writer_base(pub, tp, nullptr) {}
  writer(const publisher& pub, const topic<T>& tp, const qos& q) : writer_base(pub, tp, q.get()) {}

  /// Publishes `sample`, stamped with the current wall time. Throws
  /// `armada::dds::error`: BAD_PARAMETER (e.g. a sequence beyond its IDL bound),
  /// TIMEOUT (a reliable write blocked longer than `max_blocking`).
  void write(const T& sample) { check(dds_write(get(), &sample), "dds_write"); }
  /// Publishes `sample` with source timestamp `source_time` [ns since the epoch].
  void write(const T& sample, dds_time_t source_time) {
    check(dds_write_ts(get(), &sample, source_time), "dds_write_ts");
  }
  /// As `write`, returning the DDS return code instead of throwing (for paths that
  /// must not throw).
  [[nodiscard]] dds_return_t try_write(const T& sample) noexcept { return dds_write(get(), &sample); }
  /// Disposes the instance with the key of `sample`. Throws `armada::dds::error`.
  void dispose(const T& sample) { check(dds_dispose(get(), &sample), "dds_dispose"); }
  /// Unregisters the instance with the key of `sample`. Throws `armada::dds::error`.
  void unregister_instance(const T& sample) {
    check(dds_unregister_instance(get(), &sample), "dds_unregister_instance");
  }
};

}  // namespace armada::dds
