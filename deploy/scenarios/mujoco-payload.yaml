# A payload the controller does not know: paper-example-4.1-recommended.yaml (the paper's
# robots, graph and leader; Theta_hat(0) = 0, the recommended gains and posture) with every
# arm integrated by MuJoCo, and follower 1's arm from deploy/models/paper-arm-1-payload.xml:
# the MJCF armada generates for that arm (`armada mjcf`) plus a 0.186 kg ball welded at the
# tip, +30 % of the last link's mass. The scenario's links (what Theta_hat's regressor and
# the kinematics assume) are unchanged: the payload is the paper's "uncertain dynamics",
# which the adaptation has to absorb. Followers 2-4 run the generated models. The tracking
# compared with the payload-free run (armada compare, 20 seeds) is in docs/mujoco.md.
name: mujoco-payload
description: Recommended Example 4.1 preset on MuJoCo plants; follower 1 carries an unknown payload (+30 % mass on its last link).
seed: 3
time:
  step: 0.001       # exchange period [s]
  substep: 0.001    # RK4 sub-step [s]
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
  plant: {engine: mujoco, integrator: RK4}
  controller:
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
    links:   # what the controller assumes: the arm without its payload
      - {mass: 0.62, length: 3.28, com: 1.64, inertia: uniform_rod}
      - {mass: 0.67, length: 2.34, com: 1.17, inertia: uniform_rod}
      - {mass: 0.62, length: 3.44, com: 1.72, inertia: uniform_rod}
    friction: [5.83, 5.831, 5.833]
    plant: {model: ../models/paper-arm-1-payload.xml}   # relative to this file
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
