# expect: 13:51: the document expands to more than
name: minimal
seed: 7
time: {step: 0.001, substep: 0.0005, duration: 0.5}
gravity: [0, 9.8]
leader: {type: constant, position: [1.0, 2.5]}
graph:
  adjacency: [[0, 0], [1, 0]]
  leader_weights: [1, 0]
# Each level aliases the one below nine times; follower 1 repeats m5, so merging
# follower_defaults under it walks 9^5 maps (27 s and 0.7 GB before the budget).
follower_defaults:
  m0: &m0 {a: 0, b: 0, c: 0, d: 0, e: 0, f: 0, g: 0, h: 0, i: 0}
  m1: &m1 {a: *m0, b: *m0, c: *m0, d: *m0, e: *m0, f: *m0, g: *m0, h: *m0, i: *m0}
  m2: &m2 {a: *m1, b: *m1, c: *m1, d: *m1, e: *m1, f: *m1, g: *m1, h: *m1, i: *m1}
  m3: &m3 {a: *m2, b: *m2, c: *m2, d: *m2, e: *m2, f: *m2, g: *m2, h: *m2, i: *m2}
  m4: &m4 {a: *m3, b: *m3, c: *m3, d: *m3, e: *m3, f: *m3, g: *m3, h: *m3, i: *m3}
  m5: &m5 {a: *m4, b: *m4, c: *m4, d: *m4, e: *m4, f: *m4, g: *m4, h: *m4, i: *m4}
  friction: [1.0, 1.0]
  controller: {variant: local, gamma: 10}
  initial: {q: [0.3, 0.2], qd: [0, 0], theta_hat: true_parameters}
followers:
  - id: 1
    m5: *m5
    links:
      - {mass: 1.0, length: 1.5, inertia: uniform_rod}
      - {mass: 0.8, length: 1.5, com: 0.7, inertia: 0.1}
  - id: 2
    links:
      - {mass: 1.2, length: 1.4, inertia: uniform_rod}
      - {mass: 0.7, length: 1.6, inertia: uniform_rod}
output: {sample_period: 0.01}
