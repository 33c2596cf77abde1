// The step pool (fork-join of one exchange step's phases) and parallel stepping: the
// simulator gives the same bits for any thread count (issue #28).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "armada/step_pool.hpp"
#include "random_network.hpp"

namespace armada {
namespace {

const std::filesystem::path kSource = ARMADA_SOURCE_DIR;

TEST(StepPool, CallsEveryIndexExactlyOncePerPhase) {
  for (int threads : {1, 2, 3, 5}) {
    step_pool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (std::size_t n : {0u, 1u, 2u, 7u, 64u, 257u}) {
      std::vector<std::atomic<int>> calls(n);
      for (int phase = 0; phase < 50; ++phase) pool.for_each(n, [&](std::size_t i) { calls[i].fetch_add(1); });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(calls[i].load(), 50) << threads << " threads, n " << n << ", i " << i;
    }
    // More indices than a phase word holds (65535) run on the caller alone, each once.
    std::vector<int> big(70000, 0);
    pool.for_each(big.size(), [&](std::size_t i) { ++big[i]; });
    EXPECT_EQ(std::count(big.begin(), big.end(), 1), 70000);
  }
}

TEST(StepPool, ManyShortPhasesInARowLoseNone) {
  // The barrier between phases under stress: each phase reads what the one before wrote.
  step_pool pool(3);
  std::vector<long> a(6, 0), b(6, 0);
  for (int phase = 0; phase < 20000; ++phase) {
    pool.for_each(a.size(), [&](std::size_t i) { b[i] = a[(i + 1) % a.size()] + 1; });
    pool.for_each(a.size(), [&](std::size_t i) { a[i] = b[i]; });
  }
  for (long v : a) EXPECT_EQ(v, 20000);
}

TEST(StepPool, RethrowsTheSmallestIndexThatThrewWhateverTheThreadCount) {
  for (int threads : {1, 2, 4}) {
    step_pool pool(threads);
    std::atomic<int> ran{0};
    try {
      pool.for_each(40, [&](std::size_t i) {
        ran.fetch_add(1);
        if (i % 10 == 3) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      // One thread stops at the first throw; several run the rest and keep index 3's.
      EXPECT_STREQ(e.what(), "index 3") << threads;
    }
    pool.for_each(4, [&](std::size_t) { ran.fetch_add(1); });  // still usable
    EXPECT_GE(ran.load(), 8);
  }
}

TEST(StepPool, DefaultThreadsStayOneBelowTheBreakEvenAndOnOneCore) {
  EXPECT_EQ(default_step_threads(4, 1, 2), 1);   // Example 4.1 at the presets' 1 ms
  EXPECT_EQ(default_step_threads(4, 10, 2), 1);  // ... and at 0.1 ms
  EXPECT_EQ(default_step_threads(8, 10, 2), 2);
  EXPECT_EQ(default_step_threads(64, 1, 2), 1);
  EXPECT_EQ(default_step_threads(128, 1, 2), 2);
  EXPECT_EQ(default_step_threads(256, 1, 1), 1);
  EXPECT_EQ(default_step_threads(256, 1, 8), 8);
  EXPECT_EQ(default_step_threads(2, 100, 8), 2);  // never more threads than followers
}

/// Every step of every follower, everything a recorder sees.
struct trace final : step_observer {
  struct row {
    Eigen::VectorXd q, qd, tau, theta;
    Eigen::Vector2d x, xdot, xd;
    double sigma_min;
    bool diverged;
    Eigen::Vector2d estimate;
  };
  std::vector<std::vector<row>> f;
  void on_step(std::int64_t, sim_time, const leader_sample& L, std::span<const follower_view> v) override {
    f.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      f[i].push_back({*v[i].q, *v[i].qd, *v[i].tau, *v[i].parameters, *v[i].x, *v[i].xdot, L.x, v[i].sigma_min,
                      v[i].diverged.has_value(), v[i].estimate ? v[i].estimate->x : Eigen::Vector2d::Zero()});
  }
};

void expect_same_bits(const simulation_config& cfg, const std::string& what) {
  trace one;
  simulator(cfg, 1).run(&one);
  for (int threads : {2, 3}) {
    trace many;
    simulator(cfg, threads).run(&many);
    ASSERT_EQ(many.f.size(), one.f.size()) << what;
    for (std::size_t i = 0; i < one.f.size(); ++i) {
      ASSERT_EQ(many.f[i].size(), one.f[i].size()) << what;
      for (std::size_t k = 0; k < one.f[i].size(); ++k) {
        const auto &a = one.f[i][k], &b = many.f[i][k];
        const bool same = a.q == b.q && a.qd == b.qd && a.tau == b.tau && a.theta == b.theta && a.x == b.x && a.xdot == b.xdot &&
                          a.xd == b.xd && a.sigma_min == b.sigma_min && a.diverged == b.diverged && a.estimate == b.estimate;
        ASSERT_TRUE(same) << what << ": " << threads << " threads differ from 1 at follower " << i + 1 << ", step " << k;
      }
    }
  }
}

scenario preset(const std::string& name, double seconds) {
  scenario sc = load_scenario((kSource / "deploy/scenarios" / name).string());
  override_duration(sc, seconds);
  return sc;
}

TEST(ParallelStepping, ThePresetsGiveTheSameBitsForAnyThreadCount) {
  // Faults (lossy), the leader observer, mixed degrees of freedom, the composite law.
  for (const char* name : {"paper-example-4.1.yaml", "paper-example-4.1-lossy.yaml", "paper-example-4.1-observer.yaml",
                           "mixed-dof.yaml", "paper-example-4.1-composite.yaml"})
    expect_same_bits(preset(name, 0.4).sim, name);
}

TEST(ParallelStepping, CrashesAndTopologyChangesGiveTheSameBitsForAnyThreadCount) {
  scenario sc = preset("paper-example-4.1.yaml", 0.3);
  for (const std::string service : {"plant-2", "follower-3", "leader"}) {
    crash_spec c;
    c.service = service;
    c.at = sim_duration::from_seconds(0.1);
    c.kill_step = 100;
    c.restart_after = sim_duration::from_seconds(0.1);
    c.restart_step = 200;
    sc.crashes = {c};
    sc.sim.crashes = schedule_of(sc.crashes, sc.sim.followers.size());
    expect_same_bits(sc.sim, "a crash of " + service);
  }
  scenario change = load_scenario((kSource / "tests/scenarios/topology-change.yaml").string());
  override_duration(change, 1.2);
  expect_same_bits(change.sim, "topology-change.yaml");
}

TEST(ParallelStepping, ARandomNetworkGivesTheSameBitsForAnyThreadCount) {
  simulation_config cfg = test::random_network(24, 28);
  cfg.duration = sim_duration::from_seconds(0.2);
  expect_same_bits(cfg, "24 random followers");
}

}  // namespace
}  // namespace armada
