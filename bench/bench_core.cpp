// Core speed: regressor, model, controller step and whole in-process runs.
// Figures are printed as counters: `rtf` = simulated seconds per wall second (real-time
// factor) and `us_per_sim_ms` = wall microseconds per simulated millisecond.
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "armada/controller.hpp"
#include "armada/graph.hpp"
#include "armada/rng.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "bench_support.hpp"

namespace armada {
namespace {

using bench::divergence_check;
using bench::paper_arm;

void BM_Regressor(benchmark::State& st) {
  const arm_params a = paper_arm(1);
  const planar_arm m(link_lengths(a), {0, 9.8});
  arm_workspace ws(m);
  Eigen::VectorXd q(3), qd(3), p(3), pd(3);
  q << 0.3, -0.5, 0.9;
  qd << 0.1, 0.2, -0.3;
  p << 0.2, -0.1, 0.4;
  pd << -0.3, 0.5, 0.1;
  Eigen::MatrixXd Y(3, 12);
  for (auto _ : st) {
    ws.set_angles(q);
    regressor(ws, qd, p, pd, Y);
    benchmark::DoNotOptimize(Y.data());
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_Regressor);

void BM_ForwardDynamics(benchmark::State& st) {
  const arm_params a = paper_arm(1);
  const planar_arm m(link_lengths(a), {0, 9.8});
  arm_workspace ws(m);
  const Eigen::VectorXd th = m.theta(a);
  Eigen::VectorXd q(3), qd(3), tau(3), qdd(3);
  q << 0.3, -0.5, 0.9;
  qd << 0.1, 0.2, -0.3;
  tau << 1, 2, 3;
  for (auto _ : st) {
    benchmark::DoNotOptimize(forward_dynamics_at(ws, q.data(), qd.data(), tau.data(), th.data(), qdd.data()));
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_ForwardDynamics);

void BM_MassCoriolisGravity(benchmark::State& st) {
  const arm_params a = paper_arm(1);
  const planar_arm m(link_lengths(a), {0, 9.8});
  arm_workspace ws(m);
  const Eigen::VectorXd th = m.theta(a);
  Eigen::VectorXd q(3), qd(3), G(3);
  q << 0.3, -0.5, 0.9;
  qd << 0.1, 0.2, -0.3;
  Eigen::MatrixXd M(3, 3), C(3, 3);
  for (auto _ : st) {
    ws.set_angles(q);
    mass_matrix(ws, th, M);
    coriolis_matrix(ws, qd, th, C);
    gravity_vector(ws, th, G);
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(C.data());
    benchmark::DoNotOptimize(G.data());
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_MassCoriolisGravity);

void BM_ControllerStep(benchmark::State& st) {
  const arm_params a = paper_arm(2);
  const planar_arm m(link_lengths(a), {0, 9.8});
  controller_config cfg;
  cfg.subtask.type = subtask_config::kind::paper_eq22;
  adaptive_controller c(m, cfg, m.theta(a));
  Eigen::VectorXd q(3), qd(3);
  q << 0.3, -0.5, 0.9;
  qd << 0.1, 0.2, -0.3;
  const neighbour_state nb[2] = {{1.0, {4.0, 3.0}, {0.1, 0.0}}, {1.0, {4.1, 3.1}, {0.0, 0.1}}};
  leader_sample L;
  L.x = {4.2, 3.6};
  for (auto _ : st) {
    benchmark::DoNotOptimize(c.compute({q, qd, nb, L, 1.0}).tau.data());
    c.adapt(sim_duration::from_ns(1'000'000));
  }
}
BENCHMARK(BM_ControllerStep);


void run_and_count(benchmark::State& st, const simulation_config& cfg, int threads = 1) {
  std::int64_t sim_ns = 0;
  for (auto _ : st) {
    simulator sim(cfg, threads);
    divergence_check check;
    sim.run(&check);
    if (check.diverged > 0) {
      st.SkipWithError("a follower diverged: the figure would not be comparable");
      return;
    }
    sim_ns += cfg.duration.ns();
  }
  const double sim_s = static_cast<double>(sim_ns) / 1e9;
  st.counters["rtf"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
  st.counters["us_per_sim_ms"] = benchmark::Counter(1e-3 * sim_s, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

/// Example 4.1 exactly as shipped (1 ms exchange, 0.1 ms RK4 sub-step, adaptive law),
/// the first 5 s per run.
void BM_Example41(benchmark::State& st) {
  scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml");
  sc.sim.duration = sim_duration::from_seconds(5.0);
  run_and_count(st, sc.sim);
}
BENCHMARK(BM_Example41)->Unit(benchmark::kMillisecond)->UseRealTime();

/// N paper-like arms on a random graph with a spanning tree, 1 s per run, stepped on
/// range(1) threads (armada simulate --threads).
void BM_RandomNetwork(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const int threads = static_cast<int>(st.range(1));
  const simulation_config cfg = bench::random_network(n);
  run_and_count(st, cfg, threads);
  st.counters["followers"] = n;
  st.counters["threads"] = threads;
}
BENCHMARK(BM_RandomNetwork)
    ->ArgsProduct({{4, 8, 16, 64, 256}, {1, 2}})
    ->ArgNames({"followers", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace armada

BENCHMARK_MAIN();
