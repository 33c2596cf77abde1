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

namespace armada {
namespace {

arm_params paper_arm(int i) {
  arm_params p;
  const double m[3] = {0.52 + 0.1 * i, 0.61 + 0.06 * i, 0.54 + 0.08 * i};
  const double l[3] = {3.2 + 0.08 * i, 2.3 + 0.04 * i, 3.38 + 0.06 * i};
  for (int a = 0; a < 3; ++a) p.links.push_back({m[a], l[a], 0.5 * l[a], m[a] * l[a] * l[a] / 12.0});
  p.friction = {5.81 + 0.02 * i, 5.81 + 0.021 * i, 5.81 + 0.023 * i};
  return p;
}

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

/// Counts followers that diverged: a frozen follower does no work, so a run with one
/// would overstate the speed.
struct divergence_check final : step_observer {
  int diverged = 0;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    diverged = 0;
    for (const auto& v : f) diverged += v.diverged ? 1 : 0;
  }
};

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
  rng r(2026);
  const network_graph g = random_spanning_graph(r, n, 2.0 / n);
  simulation_config cfg;
  cfg.duration = sim_duration::from_seconds(1.0);
  cfg.adjacency = g.adjacency();
  cfg.leader_weights = g.leader_weights();
  for (int i = 0; i < n; ++i) {
    follower_setup f;
    f.id = i + 1;
    f.arm = paper_arm(1 + i % 4);
    const planar_arm m(link_lengths(f.arm), cfg.gravity);
    f.controller.subtask.type = subtask_config::kind::paper_eq22;
    f.q0 = Eigen::Vector3d(0.4 + 0.01 * r.uniform(-1, 1), -0.6, 0.5);
    f.qd0 = Eigen::Vector3d::Zero();
    f.theta_hat0 = m.theta(f.arm);
    cfg.followers.push_back(f);
  }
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
