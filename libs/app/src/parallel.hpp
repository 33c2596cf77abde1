#pragma once
// Runs of a study (sweep cells, compare seeds) on a few threads: each run is deterministic
// and writes only its own result, so what the command prints does not depend on the count.
#include <algorithm>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace armada {

/// Calls run(i) for i in [0, n) on min(jobs, n) threads (at least one), then, under one
/// lock and in the order they end, done(i, count_done). The first exception stops the
/// hand-out of further runs and is rethrown here once the running ones returned (nothing
/// throws out of a thread).
inline void for_each_run(std::size_t n, int jobs, const std::function<void(std::size_t)>& run,
                         const std::function<void(std::size_t, std::size_t)>& done = {}) {
  std::mutex m;
  std::size_t next = 0, finished = 0;
  std::exception_ptr failure;
  auto worker = [&] {
    try {
      while (true) {
        std::size_t i;
        {
          std::lock_guard lock(m);
          if (next == n || failure) return;
          i = next++;
        }
        run(i);
        std::lock_guard lock(m);
        ++finished;
        if (done) done(i, finished);
      }
    } catch (...) {
      std::lock_guard lock(m);
      if (!failure) failure = std::current_exception();
    }
  };
  const std::size_t threads = std::clamp<std::size_t>(static_cast<std::size_t>(std::max(jobs, 1)), 1, std::max<std::size_t>(n, 1));
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (std::size_t j = 0; j < threads; ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace armada
