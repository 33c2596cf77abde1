# A mixed network (Remark 3.1): 3-link (redundant, eqs. 6, 9) and 2-link (non-redundant,
# eqs. 16, 17) arms with different parameters in one run, on the graph of Fig. 1(b),
# following the leader of eq. (21). Followers 1 and 3 are the paper's 3-link arms 1 and 3
# (sub-task of eq. 22); followers 2 and 4 are 2-link arms as in non-redundant-2link.yaml
# (no sub-task: n = m). The law, the graph and the messages are the same for both kinds;
# only n, the parameter layout (12 vs 7 entries) and the sub-task differ.
# Gains, Theta_hat(0) = 0 and the posture at rest follow paper-example-4.1-recommended.yaml.
name: mixed-dof
description: 3-link and 2-link arms with different parameters in one network, graph of Fig. 1(b), leader of eq. (21).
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
    ks: 100
    damping: 0.05
followers:
  - id: 1
    links:   # the paper's 3-link arm i = 1
      - {mass: 0.62, length: 3.28, com: 1.640, inertia: uniform_rod}
      - {mass: 0.67, length: 2.34, com: 1.170, inertia: uniform_rod}
      - {mass: 0.62, length: 3.44, com: 1.720, inertia: uniform_rod}
    friction: [5.830, 5.831, 5.833]
    controller: {gamma: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.00002, 0.00002, 0.00002, 0.05, 0.05, 0.05], subtask: {type: paper_eq22}}
    initial: {q: {uniform: [-0.9, -0.1]}, qd: [0, 0, 0], theta_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
  - id: 2
    links:   # 2 links: m = (1.10, 0.86), l = (4.16, 3.42), uniform rods
      - {mass: 1.10, length: 4.16, com: 2.080, inertia: uniform_rod}
      - {mass: 0.86, length: 3.42, com: 1.710, inertia: uniform_rod}
    friction: [5.850, 5.852]
    controller: {gamma: [0.05, 0.05, 0.05, 0.00002, 0.00002, 0.05, 0.05], subtask: {type: none}}
    initial: {q: {uniform: [-1.5, -0.5]}, qd: [0, 0], theta_hat: [0, 0, 0, 0, 0, 0, 0]}
  - id: 3
    links:   # the paper's 3-link arm i = 3
      - {mass: 0.82, length: 3.44, com: 1.720, inertia: uniform_rod}
      - {mass: 0.79, length: 2.42, com: 1.210, inertia: uniform_rod}
      - {mass: 0.78, length: 3.56, com: 1.780, inertia: uniform_rod}
    friction: [5.870, 5.873, 5.879]
    controller: {gamma: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.00002, 0.00002, 0.00002, 0.05, 0.05, 0.05], subtask: {type: paper_eq22}}
    initial: {q: {uniform: [-0.9, -0.1]}, qd: [0, 0, 0], theta_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
  - id: 4
    links:   # 2 links: m = (1.30, 1.02), l = (4.32, 3.54), uniform rods
      - {mass: 1.30, length: 4.32, com: 2.160, inertia: uniform_rod}
      - {mass: 1.02, length: 3.54, com: 1.770, inertia: uniform_rod}
    friction: [5.890, 5.894]
    controller: {gamma: [0.05, 0.05, 0.05, 0.00002, 0.00002, 0.05, 0.05], subtask: {type: none}}
    initial: {q: {uniform: [-1.5, -0.5]}, qd: [0, 0], theta_hat: [0, 0, 0, 0, 0, 0, 0]}
output:
  sample_period: 0.01
