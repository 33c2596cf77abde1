#pragma once
// Private helpers of armada_dds.
#include <spdlog/logger.h>

#include <chrono>
#include <memory>
#include <thread>

namespace armada::dds::detail {

/// Calls `done()` every millisecond until it is true or `timeout` passes.
template <class Pred>
bool poll_until(Pred done, std::chrono::nanoseconds timeout) {
  using clock = std::chrono::steady_clock;
  const auto now = clock::now();
  const auto deadline = timeout >= clock::time_point::max() - now ? clock::time_point::max()
                                                                   : now + timeout;
  while (!done()) {
    if (clock::now() >= deadline)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

/// The library's logger "armada.dds": the one registered by the application under
/// that name, else one sharing the default logger's sinks.
spdlog::logger& logger();

}  // namespace armada::dds::detail
