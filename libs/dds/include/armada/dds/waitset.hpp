#pragma once
/// Waitsets and read conditions, for blocking waits with a timeout.
#include "armada/dds/entity.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/reader.hpp"

#include <dds/dds.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

namespace armada::dds {

/// Triggers while the reader holds samples in the states of `mask`
/// (`not_read_state` by default). Deleted with its reader.
class read_condition : public entity {
public:
  /// Throws `armada::dds::error`.
  explicit read_condition(const reader_base& rd, std::uint32_t mask = not_read_state);
};

/// A DDS waitset. Attach readers, writers (their enabled statuses) or conditions,
/// each with a cookie, then `wait`. Several threads may wait at once.
class waitset : public entity {
public:
  /// Throws `armada::dds::error`.
  explicit waitset(const participant& pp);

  /// Throws `armada::dds::error` (PRECONDITION_NOT_MET if already attached).
  void attach(const entity& e, dds_attach_t cookie = 0);
  /// Throws `armada::dds::error` (PRECONDITION_NOT_MET if not attached).
  void detach(const entity& e);

  /// Blocks until an attached entity triggers or `timeout` passes. Writes the
  /// cookies of up to `triggered.size()` triggered entities into `triggered` and
  /// returns how many entities triggered (0 on timeout). Throws `armada::dds::error`.
  std::size_t wait(std::chrono::nanoseconds timeout, std::span<dds_attach_t> triggered = {});
};

}  // namespace armada::dds
