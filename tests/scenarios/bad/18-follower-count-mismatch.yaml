# expect: 15:3: followers: the graph has 2 followers but 1 are listed
name: minimal
seed: 7
time: {step: 0.001, substep: 0.0005, duration: 0.5}
gravity: [0, 9.8]
leader: {type: constant, position: [1.0, 2.5]}
graph:
  adjacency: [[0, 0], [1, 0]]
  leader_weights: [1, 0]
follower_defaults:
  friction: [1.0, 1.0]
  controller: {variant: local, gamma: 10}
  initial: {q: [0.3, 0.2], qd: [0, 0], theta_hat: true_parameters}
followers:
  - id: 1
    links:
      - {mass: 1.0, length: 1.5, inertia: uniform_rod}
      - {mass: 0.8, length: 1.5, com: 0.7, inertia: 0.1}
output: {sample_period: 0.01}
