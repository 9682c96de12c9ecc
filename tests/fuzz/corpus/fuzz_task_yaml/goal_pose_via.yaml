start:
  q: [0, 0, 1.3, 0.8, 1.4]
  qd: [0, 0, 0, 0, 0]
  base: [0, 0, 0]
goal:
  pose: [0.5, 0.2, 0.3, 0.1]
via_points:
  - position: [0.2, 0.1, 0.3]
    time: 1.0
  - q: [0.5, 0.4, 1.2, 1.0, 1.2]
    knot: 20
weights: {U: [1, 1, 1, 1, 1], w_t: 1, Q: 0.1, delta: 0}
N: 30
