# Non-redundant arms (n = m = 2), eqs. (16), (17): four nonidentical 2-link planar arms on
# the graph of Fig. 1(b), following the leader of eq. (21). With n = m the law of eqs. (6),
# (9) is eq. (16), (17): J+ = J^-1 (damped least squares only as a guard near det J = 0,
# e.g. a stretched elbow, where the plain inverse does not exist), I - J+ J = 0, so there
# is no sub-task (subtask: none). The arms are longer than the paper's 3-link ones (reach
# 7.4-7.7 m) so that the leader's region (|x_d| = 4.8-6.3 m) needs a bent elbow
# (q2 ~ 1.5 rad) and stays away from the singular stretched pose.
# Gains, Theta_hat(0) = 0 and the posture at rest are those of
# paper-example-4.1-recommended.yaml (gamma reordered for the 7-parameter layout of a
# 2-link arm: [Z1, c12, Z2, g w1, g w2, f1, f2]).
name: non-redundant-2link
description: Four nonidentical 2-link arms (n = m = 2, eqs. 16-17), graph of Fig. 1(b), leader of eq. (21).
seed: 3
time:
  step: 0.001       # exchange period [s]
  substep: 0.001    # RK4 sub-step [s]
  duration: 60
  mode: lockstep
  deadline_periods: 25
gravity: [0, 9.8]   # along +x2 (docs/paper-errata.md E9)
leader:
  type: paper_eq21
graph:              # Fig. 1(b): b = (1, 1, 0, 0); 2 <- 4, 3 <- 2, 4 <- 1, 4 <- 3
  H: [[ 1,  0,  0,  0],
      [ 0,  2,  0, -1],
      [ 0, -1,  1,  0],
      [-1,  0, -1,  2]]
  P: 300
follower_defaults:
  controller:
    variant: paper
    gamma: [0.05, 0.05, 0.05, 0.00002, 0.00002, 0.05, 0.05]
    ks: 100
    damping: 0.05
    subtask: {type: none}
  initial:
    q: {uniform: [-1.5, -0.5]}   # elbow bent, at rest
    qd: [0, 0]
    theta_hat: [0, 0, 0, 0, 0, 0, 0]
followers:
  - id: 1
    links:   # 2 links: m = (1.00, 0.78), l = (4.08, 3.36), uniform rods
      - {mass: 1.00, length: 4.08, com: 2.040, inertia: uniform_rod}
      - {mass: 0.78, length: 3.36, com: 1.680, inertia: uniform_rod}
    friction: [5.830, 5.831]
  - id: 2
    links:   # 2 links: m = (1.10, 0.86), l = (4.16, 3.42), uniform rods
      - {mass: 1.10, length: 4.16, com: 2.080, inertia: uniform_rod}
      - {mass: 0.86, length: 3.42, com: 1.710, inertia: uniform_rod}
    friction: [5.850, 5.852]
  - id: 3
    links:   # 2 links: m = (1.20, 0.94), l = (4.24, 3.48), uniform rods
      - {mass: 1.20, length: 4.24, com: 2.120, inertia: uniform_rod}
      - {mass: 0.94, length: 3.48, com: 1.740, inertia: uniform_rod}
    friction: [5.870, 5.873]
  - id: 4
    links:   # 2 links: m = (1.30, 1.02), l = (4.32, 3.54), uniform rods
      - {mass: 1.30, length: 4.32, com: 2.160, inertia: uniform_rod}
      - {mass: 1.02, length: 3.54, com: 1.770, inertia: uniform_rod}
    friction: [5.890, 5.894]
output:
  sample_period: 0.01
