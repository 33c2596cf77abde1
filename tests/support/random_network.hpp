#pragma once
// N of the paper's arms (1..4 in turn) on a random directed graph with a spanning tree
// rooted at the leader, the simulator's default timing (1 ms exchange, 0.1 ms RK4), 1 s:
// the network of the parallel-stepping tests and of the benchmarks (bench/).
#include <cstdint>

#include "armada/graph.hpp"
#include "armada/rng.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace armada::test {

inline simulation_config random_network(int n, std::uint64_t seed = 2026) {
  rng r(seed);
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

}  // namespace armada::test
