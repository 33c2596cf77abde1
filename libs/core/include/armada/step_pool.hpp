#pragma once
/// A fork-join pool for the phases of one exchange step (issue #28): `for_each(n, fn)` calls
/// fn(i) for every i in [0, n) on the pool's threads and the caller's, and returns once all
/// have. The simulator's phases touch only follower i's own state in fn(i), so the result
/// does not depend on the thread count or on which thread ran which i.
///
/// A step of a 64-follower network lasts tens of microseconds, too short to put a thread to
/// sleep and wake it each phase: a waiting worker spins for a short while (yielding), then
/// blocks (std::atomic::wait); the caller takes part and never waits for a worker that is not
/// running (a busy machine). One pool per simulator; for_each is called from one thread at a
/// time.
#include <atomic>
#include <cstdint>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace armada {

class step_pool {
public:
  /// `threads` in all, the caller's included (1: no thread is started, for_each runs inline).
  explicit step_pool(int threads);
  ~step_pool();
  step_pool(const step_pool&) = delete;
  step_pool& operator=(const step_pool&) = delete;

  [[nodiscard]] int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// fn(i) for i in [0, n); rethrows the exception of the smallest i that threw, whatever
  /// the thread count (on one thread the calls after it do not run, on several the others
  /// may have; nothing throws out of a worker thread).
  template <class F>
  void for_each(std::size_t n, F&& fn) {
    if (workers_.empty() || n <= 1 || n > max_parallel()) {  // (more than 65535: one thread)
      for (std::size_t i = 0; i < n; ++i) fn(i);
      return;
    }
    using fn_t = std::remove_reference_t<F>;
    run(n, [](void* c, std::size_t i) { (*static_cast<fn_t*>(c))(i); }, &fn);
  }

private:
  static std::size_t max_parallel();
  using body = void (*)(void*, std::size_t);
  /// One phase's work. Blocks of indices are claimed by compare-and-swap on state_ (the
  /// phase number and the range not yet claimed, in one word), so a worker that wakes late
  /// claims nothing of a phase that ended, and the caller never waits for a thread that has
  /// not started: it does the work itself. It waits only for blocks claimed and running.
  struct phase {
    std::atomic<body> fn{nullptr};
    std::atomic<void*> ctx{nullptr};
  };
  void run(std::size_t n, body b, void* ctx);
  /// Claims and runs blocks of the phase `seen` (a value of state_) until none is left:
  /// from the front (the caller) or from the back (the workers).
  void work(std::uint64_t seen, bool from_front);
  void worker_loop();

  std::vector<std::thread> workers_;
  phase phases_[2];                       // by phase number mod 2 (a late reader's CAS fails)
  std::atomic<std::uint64_t> state_{0};   // phase | front | back (step_pool.cpp)
  std::atomic<std::size_t> finished_{0};  // indices of the current phase that returned
  std::atomic<int> sleepers_{0};          // workers blocked in state_.wait
  std::atomic<bool> stop_{false};
  std::mutex failure_m_;
  std::exception_ptr failure_;
  std::size_t failure_index_ = 0;
};

/// The thread count `armada simulate` uses by default for `followers` robots integrated
/// with `substeps` sub-steps per exchange step, on `cores` cores: 1 below the measured
/// break-even of followers x substeps (docs/performance.md, "Parallel stepping"), else the
/// cores (at most one per follower).
int default_step_threads(std::size_t followers, std::int64_t substeps, unsigned cores);

}  // namespace armada
