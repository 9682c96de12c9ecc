# mpmplan task file: thesis case 1 (Sec. 7.5), minimum time.
# Run: build/bin/mpm plan examples/tasks/thesis_min_time.yaml --json
# Every key is described in docs/task-file.md; unknown keys are an error.
# SI units, radians; joint order of every 5-vector: [thL, thR, th1, th2, th3].
name: thesis case 1 (minimum time)
# No `robot:` key: the embedded thesis robot (the same as examples/robots/thesis.yaml).
start:
  q: [0, 0, 1.3, 0.8, 1.4]     # the thesis's start configuration; base at the origin, at rest
goal:
  q: [1, 0.8, 1.1, 1.2, 1.1]   # the thesis's target configuration, reached at rest
# Cost sum_k [tau^T U tau + w_t + qd^T Q qd + delta omega] h_k: the duration alone.
weights:
  U: 0
  w_t: 1
  Q: 0
  delta: 0
N: 1e9
