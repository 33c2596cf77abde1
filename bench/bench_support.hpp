#pragma once
// What the benchmarks share: the paper's arms and a random network of them (the tests'
// own, tests/support/random_network.hpp), and a check that no follower diverged (a frozen
// follower costs nothing, so a run with one overstates speed).
#include <benchmark/benchmark.h>

#include <chrono>
#include <span>

#include "armada/simulator.hpp"
#include "random_network.hpp"

namespace armada::bench {

using test::paper_arm;
using test::random_network;

struct divergence_check final : step_observer {
  int diverged = 0;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    diverged = 0;
    for (const auto& v : f) diverged += v.diverged ? 1 : 0;
  }
};

/// Runs `cfg` on `threads` threads once per benchmark iteration; sets the `rtf` counter and
/// returns wall seconds of stepping (building the simulator excluded) per simulated second,
/// or 0 when a follower diverged (the run is then marked skipped).
inline double timed_runs(benchmark::State& st, const simulation_config& cfg, int threads = 1) {
  std::int64_t sim_ns = 0;
  double wall = 0;
  for (auto _ : st) {
    simulator sim(cfg, threads);
    divergence_check check;
    const auto t0 = std::chrono::steady_clock::now();
    sim.run(&check);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (check.diverged > 0) {
      st.SkipWithError("a follower diverged: the figure would not be comparable");
      return 0.0;
    }
    sim_ns += cfg.duration.ns();
  }
  const double sim_s = static_cast<double>(sim_ns) / 1e9;
  st.counters["rtf"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
  return wall / sim_s;
}

}  // namespace armada::bench
