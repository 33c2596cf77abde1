# expect: 24:7: dds.peers: unknown key (allowed here: multicast, interface, config, domain, representation)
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
  - id: 2
    links:
      - {mass: 1.2, length: 1.4, inertia: uniform_rod}
      - {mass: 0.7, length: 1.6, inertia: uniform_rod}
output: {sample_period: 0.01}
dds: {peers: [10.0.0.9]}
