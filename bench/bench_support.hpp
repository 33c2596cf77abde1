#pragma once
// What the benchmarks share: the paper's arms and a random network of them (the tests'
// own, tests/support/random_network.hpp), and a check that no follower diverged (a frozen
// follower costs nothing, so a run with one overstates speed).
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

}  // namespace armada::bench
