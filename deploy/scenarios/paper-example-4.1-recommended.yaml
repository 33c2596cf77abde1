# Example 4.1, a practitioner's preset: the paper's robots, graph (Fig. 1(b)), leader
# (eq. 21), sub-task (eq. 22) and law (eqs. 6, 9, 10, variant paper), with
#   - Theta_hat(0) = 0: nothing taken from the true parameters (no model at all);
#   - a stiffer task-space term, P = 300 I instead of 9.5 I, and damping on s,
#     tau += -Ks s with Ks = 100 N m s/rad (Ks = 50 tracks a little better but one seed
#     in 20 diverges in the first 20 ms once the leader observer is on);
#   - adaptation gains per parameter (Gamma^-1 = diag(1/gamma)): 20 on the inertia,
#     Coriolis and friction parameters, 50000 on the three gravity parameters Theta_7..9,
#     which carry most of the torque and most of the excitation (the printed law has
#     1/8.5 on all twelve);
#   - damped least squares lambda = 0.05 m (a guard: sigma_min(J) >= 0.68 over seeds 1-20,
#     it costs ~1% of RMS here);
#   - a 0.5 ms RK4 sub-step (the 0.1 ms of the paper preset gives the same 20-seed table
#     to three digits at 5x the cost);
#   - an initial posture a user would command before starting: at rest, every joint in
#     [-0.9, -0.1] rad (drawn from `seed`, so 20 seeds give 20 postures), the arm bent
#     toward the leader's region, instead of q, qd in (-pi, pi).
# Tuned with `armada compare` over seeds 1-20 (checked on 21-60); the table and the
# command that made it are in docs/observer.md. No torque limit: clamping breaks the
# adaptive law's Lyapunov argument and Theta_hat winds up (tried 200 and 500 N m).
name: paper-example-4.1-recommended
description: Example 4.1 robots, graph and leader; uninformed Theta_hat(0) = 0, practical gains and posture.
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
