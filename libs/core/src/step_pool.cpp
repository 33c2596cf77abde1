#include "armada/step_pool.hpp"

#include <algorithm>
#include <chrono>

namespace armada {

step_pool::step_pool(int threads) {
  const int extra = std::max(threads, 1) - 1;
  workers_.reserve(static_cast<std::size_t>(extra));
  for (int t = 0; t < extra; ++t) workers_.emplace_back([this] { worker_loop(); });
}

step_pool::~step_pool() {
  stop_.store(true);
  state_.fetch_add(std::uint64_t{1} << 32);  // a new phase with nothing in it: every worker wakes and sees stop_
  state_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void step_pool::work(std::uint64_t seen) {
  const phase& p = phases_[(seen >> 32) & 1];
  const body fn = p.fn.load(std::memory_order_acquire);
  void* const ctx = p.ctx.load(std::memory_order_acquire);
  const std::size_t n = p.n.load(std::memory_order_acquire);
  std::uint64_t s = seen;
  while ((s & 0xffffffffu) < n) {
    // Fails when another thread claimed index s, or the phase is no longer `seen`'s (then
    // fn, ctx and n may be another phase's: nothing of them is used).
    if (!state_.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_acquire)) {
      if ((s >> 32) != (seen >> 32)) return;
      continue;
    }
    const std::size_t i = s & 0xffffffffu;
    try {
      fn(ctx, i);
    } catch (...) {
      std::lock_guard lock(failure_m_);
      if (!failure_ || i < failure_index_) {
        failure_ = std::current_exception();
        failure_index_ = i;
      }
    }
    finished_.fetch_add(1, std::memory_order_acq_rel);
    ++s;
  }
}

void step_pool::worker_loop() {
  std::uint64_t done_phase = 0;  // the phase whose indices this worker last found exhausted
  while (true) {
    std::uint64_t s = state_.load(std::memory_order_acquire);
    // Wait for a phase after done_phase: spin (the next phase usually comes within
    // microseconds), then yield, then block.
    for (int i = 0; (s >> 32) == done_phase && i < 256; ++i) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
      s = state_.load(std::memory_order_acquire);
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(50);
    while ((s >> 32) == done_phase && std::chrono::steady_clock::now() < until) {
      std::this_thread::yield();
      s = state_.load(std::memory_order_acquire);
    }
    while ((s >> 32) == done_phase) {
      sleepers_.fetch_add(1);  // seq_cst, against run()'s store of state_ then load of sleepers_
      state_.wait(s);
      sleepers_.fetch_sub(1);
      s = state_.load();
    }
    if (stop_.load()) return;
    work(s);
    done_phase = s >> 32;
  }
}

void step_pool::run(std::size_t n, body b, void* ctx) {
  const std::uint64_t next = (state_.load(std::memory_order_relaxed) >> 32) + 1;
  phase& p = phases_[next & 1];
  p.fn.store(b, std::memory_order_relaxed);
  p.ctx.store(ctx, std::memory_order_relaxed);
  p.n.store(n, std::memory_order_relaxed);
  finished_.store(0, std::memory_order_relaxed);
  const std::uint64_t s = next << 32;
  state_.store(s);  // seq_cst: publishes the phase (and, before it, p and finished_)
  if (sleepers_.load() > 0) state_.notify_all();
  work(s);
  // Every index is claimed; wait for those other threads still run (they are running).
  while (finished_.load(std::memory_order_acquire) < n) std::this_thread::yield();
  if (failure_) {
    std::exception_ptr e;
    std::swap(e, failure_);
    std::rethrow_exception(e);
  }
}

int default_step_threads(std::size_t followers, unsigned cores) {
  constexpr std::size_t break_even = 16;  // measured: docs/performance.md, "Parallel stepping"
  if (cores <= 1 || followers < break_even) return 1;
  return static_cast<int>(std::min<std::size_t>(cores, followers));
}

}  // namespace armada
