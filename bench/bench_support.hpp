#pragma once
// What the benchmarks share: the paper's arms, a random network of them, and a check that
// no follower diverged (a frozen follower costs nothing, so a run with one overstates speed).
#include <span>

#include "armada/graph.hpp"
#include "armada/rng.hpp"
#include "armada/simulator.hpp"

namespace armada::bench {

inline arm_params paper_arm(int i) {
  arm_params p;
  const double m[3] = {0.52 + 0.1 * i, 0.61 + 0.06 * i, 0.54 + 0.08 * i};
  const double l[3] = {3.2 + 0.08 * i, 2.3 + 0.04 * i, 3.38 + 0.06 * i};
  for (int a = 0; a < 3; ++a) p.links.push_back({m[a], l[a], 0.5 * l[a], m[a] * l[a] * l[a] / 12.0});
  p.friction = {5.81 + 0.02 * i, 5.81 + 0.021 * i, 5.81 + 0.023 * i};
  return p;
}

/// N paper-like arms on a random graph with a spanning tree (seed 2026), 1 s, the
/// simulator's default timing (1 ms exchange, 0.1 ms RK4).
inline simulation_config random_network(int n) {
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
  return cfg;
}

struct divergence_check final : step_observer {
  int diverged = 0;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    diverged = 0;
    for (const auto& v : f) diverged += v.diverged ? 1 : 0;
  }
};

}  // namespace armada::bench
