# Example 4.1, the recommended preset (paper-example-4.1-recommended.yaml: Theta_hat(0) = 0,
# P = 300 I, Ks = 100, damping 0.05, postures in [-0.9, -0.1] rad) with composite
# adaptation (docs/laws.md): the paper's gradient Y^T s plus the prediction error of the
# dynamics integrated over each exchange step, W Theta_hat - tau (no joint acceleration),
# both filtered at 40 rad/s, normalised, gain 1200 (its discrete limit is 2 / dt = 2000),
# added after the first second (start_after: the start's transient misleads it).
# Over seeds 1-20: median RMS |e| over the last 10 s below 1 mm for every follower, no
# divergence (the gradient alone: 2-3 mm); seeds 1-60 likewise. Table: docs/laws.md.
name: paper-example-4.1-composite
description: The recommended preset with composite adaptation (the paper's law plus the prediction error of the integrated dynamics); uninformed Theta_hat(0) = 0.
seed: 3
time:
  step: 0.001       # exchange period [s]
  substep: 0.0005   # RK4 sub-step [s]
  duration: 60
  mode: lockstep
  deadline_periods: 25
gravity: [0, 9.8]   # along +x2: reproduces the printed G (docs/paper-errata.md E9)
leader:
  type: paper_eq21
graph:
  H: [[ 1,  0,  0,  0],
      [ 0,  2,  0, -1],
      [ 0, -1,  1,  0],
      [-1,  0, -1,  2]]
  P: 300
follower_defaults:
  controller:
    law: composite
    composite: {gain: 1200, filter: 40, start_after: 1}
    variant: paper
    gamma: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.00002, 0.00002, 0.00002, 0.05, 0.05, 0.05]
    ks: 100
    damping: 0.05
    subtask: {type: paper_eq22}
  initial:
    q: {uniform: [-0.9, -0.1]}
    qd: [0, 0, 0]
    theta_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
followers:
  - id: 1
    links:   # m_i{1,2,3}, l_i{1,2,3}; l_ci = l_i / 2, I_i = m_i l_ci^2 / 3 (a uniform rod)
      - {mass: 0.62, length: 3.28, com: 1.64, inertia: uniform_rod}
      - {mass: 0.67, length: 2.34, com: 1.17, inertia: uniform_rod}
      - {mass: 0.62, length: 3.44, com: 1.72, inertia: uniform_rod}
    friction: [5.83, 5.831, 5.833]
  - id: 2
    links:   # m_i{1,2,3}, l_i{1,2,3}; l_ci = l_i / 2, I_i = m_i l_ci^2 / 3 (a uniform rod)
      - {mass: 0.72, length: 3.36, com: 1.68, inertia: uniform_rod}
      - {mass: 0.73, length: 2.38, com: 1.19, inertia: uniform_rod}
      - {mass: 0.7, length: 3.5, com: 1.75, inertia: uniform_rod}
    friction: [5.85, 5.852, 5.856]
  - id: 3
    links:   # m_i{1,2,3}, l_i{1,2,3}; l_ci = l_i / 2, I_i = m_i l_ci^2 / 3 (a uniform rod)
      - {mass: 0.82, length: 3.44, com: 1.72, inertia: uniform_rod}
      - {mass: 0.79, length: 2.42, com: 1.21, inertia: uniform_rod}
      - {mass: 0.78, length: 3.56, com: 1.78, inertia: uniform_rod}
    friction: [5.87, 5.873, 5.879]
  - id: 4
    links:   # m_i{1,2,3}, l_i{1,2,3}; l_ci = l_i / 2, I_i = m_i l_ci^2 / 3 (a uniform rod)
      - {mass: 0.92, length: 3.52, com: 1.76, inertia: uniform_rod}
      - {mass: 0.85, length: 2.46, com: 1.23, inertia: uniform_rod}
      - {mass: 0.86, length: 3.62, com: 1.81, inertia: uniform_rod}
    friction: [5.89, 5.894, 5.902]
output:
  sample_period: 0.01
