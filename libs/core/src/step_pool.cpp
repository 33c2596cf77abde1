#include "armada/step_pool.hpp"

#include <algorithm>
#include <chrono>

namespace armada {

namespace {

// state_: phase (32 bits) | front (16 bits) | back (16 bits). The indices [front, back) are
// not claimed yet; the caller claims from the front, the workers from the back. A stale
// claim could succeed only after 2^32 phases (hours) with the same range left.
constexpr int kIndexBits = 16;
constexpr std::uint64_t kIndexMask = (std::uint64_t{1} << kIndexBits) - 1;
std::uint64_t phase_of(std::uint64_t s) { return s >> (2 * kIndexBits); }
std::size_t front_of(std::uint64_t s) { return static_cast<std::size_t>((s >> kIndexBits) & kIndexMask); }
std::size_t back_of(std::uint64_t s) { return static_cast<std::size_t>(s & kIndexMask); }
std::uint64_t pack(std::uint64_t phase, std::size_t front, std::size_t back) {
  return (phase << (2 * kIndexBits)) | (static_cast<std::uint64_t>(front) << kIndexBits) | static_cast<std::uint64_t>(back);
}

}  // namespace

std::size_t step_pool::max_parallel() { return kIndexMask; }

step_pool::step_pool(int threads) {
  const int extra = std::max(threads, 1) - 1;
  workers_.reserve(static_cast<std::size_t>(extra));
  for (int t = 0; t < extra; ++t) workers_.emplace_back([this] { worker_loop(); });
}

step_pool::~step_pool() {
  stop_.store(true);
  state_.store(pack(phase_of(state_.load()) + 1, 0, 0));  // a phase with nothing in it: every worker wakes and sees stop_
  state_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void step_pool::work(std::uint64_t seen, bool from_front) {
  const phase& p = phases_[phase_of(seen) & 1];
  const body fn = p.fn.load(std::memory_order_acquire);
  void* const ctx = p.ctx.load(std::memory_order_acquire);
  // Contiguous blocks, each 1/(2 threads) of what is left ("guided"), the caller's from the
  // front and the workers' from the back: few claims on the shared word, each thread mostly
  // on the same followers phase after phase (their data stay in its cache), and small
  // blocks at the end so that the threads finish together.
  const std::size_t share = 2 * static_cast<std::size_t>(threads());
  std::uint64_t s = seen;
  while (phase_of(s) == phase_of(seen) && front_of(s) < back_of(s)) {
    const std::size_t front = front_of(s), back = back_of(s);
    const std::size_t size = std::max<std::size_t>(1, (back - front) / share);
    const std::size_t first = from_front ? front : back - size, last = first + size;
    // Fails when another thread claimed meanwhile, or the phase is no longer `seen`'s (then
    // fn and ctx may be another phase's: nothing of them is used).
    const std::uint64_t claimed = from_front ? pack(phase_of(s), last, back) : pack(phase_of(s), front, first);
    if (!state_.compare_exchange_weak(s, claimed, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
    for (std::size_t i = first; i < last; ++i) {
      try {
        fn(ctx, i);
      } catch (...) {
        std::lock_guard lock(failure_m_);
        if (!failure_ || i < failure_index_) {
          failure_ = std::current_exception();
          failure_index_ = i;
        }
      }
    }
    finished_.fetch_add(size, std::memory_order_acq_rel);
    s = claimed;
  }
}

void step_pool::worker_loop() {
  std::uint64_t done_phase = 0;  // the phase whose indices this worker last found all claimed
  while (true) {
    std::uint64_t s = state_.load(std::memory_order_acquire);
    // Wait for a phase after done_phase: spin (the next phase usually comes within
    // microseconds), then yield, then block.
    for (int i = 0; phase_of(s) == done_phase && i < 256; ++i) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
      s = state_.load(std::memory_order_acquire);
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(50);
    while (phase_of(s) == done_phase && std::chrono::steady_clock::now() < until) {
      std::this_thread::yield();
      s = state_.load(std::memory_order_acquire);
    }
    while (phase_of(s) == done_phase) {
      sleepers_.fetch_add(1);  // seq_cst, against run()'s store of state_ then load of sleepers_
      state_.wait(s);
      sleepers_.fetch_sub(1);
      s = state_.load();
    }
    if (stop_.load()) return;
    work(s, false);
    done_phase = phase_of(s);
  }
}

void step_pool::run(std::size_t n, body b, void* ctx) {
  const std::uint64_t next = (phase_of(state_.load(std::memory_order_relaxed)) + 1) & 0xffffffffu;
  phase& p = phases_[next & 1];
  p.fn.store(b, std::memory_order_relaxed);
  p.ctx.store(ctx, std::memory_order_relaxed);
  finished_.store(0, std::memory_order_relaxed);
  const std::uint64_t s = pack(next, 0, n);
  state_.store(s);  // seq_cst: publishes the phase (and, before it, p and finished_)
  if (sleepers_.load() > 0) state_.notify_all();
  work(s, true);
  // Every index is claimed; wait for those other threads still run (they are running).
  while (finished_.load(std::memory_order_acquire) < n) std::this_thread::yield();
  if (failure_) {
    std::exception_ptr e;
    std::swap(e, failure_);
    std::rethrow_exception(e);
  }
}

int default_step_threads(std::size_t followers, std::int64_t substeps, unsigned cores) {
  // Measured (docs/performance.md, "Parallel stepping"): 2 threads gain from 8 followers at
  // 10 sub-steps and from 128 at 1; below, the phases are too short for their hand-over.
  constexpr std::int64_t break_even = 80;
  if (cores <= 1 || static_cast<std::int64_t>(followers) * std::max<std::int64_t>(substeps, 1) < break_even) return 1;
  return static_cast<int>(std::min<std::size_t>(cores, followers));
}

}  // namespace armada
