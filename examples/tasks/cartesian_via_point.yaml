# mpmplan task file: a Cartesian goal pose and a free-time via-point (beyond the thesis).
# Run: build/bin/mpm plan examples/tasks/cartesian_via_point.yaml --json
# Every key is described in docs/task-file.md; unknown keys are an error.
# SI units, radians; joint order of every 5-vector: [thL, thR, th1, th2, th3]; world poses
# [x, y, z, phi] of the end-effector P (phi = the heading of the base).
name: Cartesian goal with a via-point
robot: ../robots/thesis.yaml   # relative to this file's folder (here: the shipped thesis robot)
start:
  # The thesis's start: the end-effector is at (-0.2176, 0.0134, 0.5332), phi = 0.
  q: [0, 0, 1.3, 0.8, 1.4]
  base: [0, 0, 0]
goal:
  # 27 cm ahead of the start's end-effector and 1.3 cm lower, same heading, reached at rest: the
  # base drives forward about 12 cm and the Delta does the rest. (Goals that need the base to
  # turn may take a retry of the solve, and seconds: docs/planning.md, "Retries".)
  pose: [0.05, 0.0, 0.52, 0.0]
via_points:
  # 3 cm to the left of the start's end-effector and 0.7 cm above it, with no `time` (a free
  # knot: the optimiser chooses when) and no `knot` (the planner picks the middle one).
  - position: [-0.12, 0.03, 0.54]
weights:
  U: 0.1
  w_t: 1
N: 50
discretisation: piecewise_linear
