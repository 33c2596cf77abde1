#pragma once
// Shared helpers for unit tests: seeded random states and finite differences.
#include <Eigen/Core>
#include <vector>

#include "armada/planar_arm.hpp"
#include "armada/rng.hpp"

namespace armada::test {

inline Eigen::VectorXd random_vector(rng& r, Eigen::Index n, double lo, double hi) {
  Eigen::VectorXd v(n);
  for (Eigen::Index k = 0; k < n; ++k) v[k] = r.uniform(lo, hi);
  return v;
}

/// A random physical arm with n links.
inline arm_params random_arm(rng& r, int n) {
  arm_params p;
  for (int a = 0; a < n; ++a) {
    link_params k;
    k.length = r.uniform(0.5, 3.0);
    k.mass = r.uniform(0.2, 2.0);
    k.com = r.uniform(0.1, 0.9) * k.length;
    k.inertia = r.uniform(0.0, 0.5);
    p.links.push_back(k);
    p.friction.push_back(r.uniform(0.0, 6.0));
  }
  return p;
}


/// The example's arms (paper Sec. 4): follower i = 1..4.
inline arm_params paper_arm(int i) {
  arm_params p;
  const double m[3] = {0.52 + 0.1 * i, 0.61 + 0.06 * i, 0.54 + 0.08 * i};
  const double l[3] = {3.2 + 0.08 * i, 2.3 + 0.04 * i, 3.38 + 0.06 * i};
  for (int a = 0; a < 3; ++a) {
    const double lc = 0.5 * l[a];
    p.links.push_back({m[a], l[a], lc, m[a] * lc * lc / 3.0});
  }
  p.friction = {5.81 + 0.02 * i, 5.81 + 0.021 * i, 5.81 + 0.023 * i};
  return p;
}

}  // namespace armada::test
