#pragma once
// Counts heap allocations (malloc/calloc/realloc, hence also operator new) made by
// the calling thread, by interposing the C allocator in this test executable.
// Cyclone's own threads are not counted.
#include <cstdint>

namespace armada::test {

/// Counts allocations on this thread while alive.
class allocation_counter {
public:
  allocation_counter() noexcept;
  ~allocation_counter();
  allocation_counter(const allocation_counter&) = delete;
  allocation_counter& operator=(const allocation_counter&) = delete;

  [[nodiscard]] std::uint64_t count() const noexcept;
};

}  // namespace armada::test
