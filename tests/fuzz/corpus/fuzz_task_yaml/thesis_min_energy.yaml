# mpmplan task file: thesis case 2 (Sec. 7.5), minimum energy.
# Run: build/bin/mpm plan examples/tasks/thesis_min_energy.yaml --json
# Every key is described in docs/task-file.md; unknown keys are an error.
# SI units, radians; joint order of every 5-vector: [thL, thR, th1, th2, th3].
name: thesis case 2 (minimum energy)
start:
  q: [0, 0, 1.3, 0.8, 1.4]     # the thesis's start configuration; base at the origin, at rest
goal:
  q: [1, 0.8, 1.1, 1.2, 1.1]   # the thesis's target configuration, reached at rest
# The torque energy sum tau^T tau h alone. It includes the gravity torques, so holding still
# costs energy and the optimal duration is finite (at most N h_max; the result says when the
# periods run into h_max).
weights:
  U: 1
  w_t: 0
  Q: 0
  delta: 0
N: 50
