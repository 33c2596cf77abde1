# Example 4.1 of the paper, every value as printed.
# Four nonidentical 3-link planar arms, directed graph of Fig. 1(b) (H below), leader of
# eq. (21), sub-task of eq. (22), Gamma_i = 8.5 I (12 x 12, docs/paper-errata.md E4), P = 9.5 I.
# The initial q, qd and Theta_hat are drawn uniformly in (-pi, pi) from `seed`; the
# values actually used are written to summary.json ("initial").
name: paper-example-4.1
description: Example 4.1 with the printed gains; initial values drawn in (-pi, pi).
seed: 3
time:
  step: 0.001       # exchange period [s]
  substep: 0.001    # RK4 sub-step [s]
  duration: 60
  mode: lockstep
  # Realtime only: deadline QoS of the state topics, in exchange periods. On the 2-core
  # VM of docs/performance.md a bare 1 ms timer loop stalls up to ~7 ms and a 30 s run up to ~18 ms,
  # so 25 periods is the shortest deadline with no false alarms there.
  deadline_periods: 25
gravity: [0, 9.8]   # along +x2: reproduces the printed G (docs/paper-errata.md E9)
leader:
  type: paper_eq21
graph:
  H: [[ 1,  0,  0,  0],
      [ 0,  2,  0, -1],
      [ 0, -1,  1,  0],
      [-1,  0, -1,  2]]
  P: 9.5
follower_defaults:
  controller:
    variant: paper
    gamma: 8.5
    subtask: {type: paper_eq22}
  initial:
    q: {uniform: [-pi, pi]}
    qd: {uniform: [-pi, pi]}
    theta_hat: {uniform: [-pi, pi]}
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
