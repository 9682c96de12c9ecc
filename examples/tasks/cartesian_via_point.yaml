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
  # 0.83 m from the start's end-effector (0.80 m forward, 0.21 m to the left, 5 cm lower),
  # turned by 0.5 rad; reached at rest. The height z = 0.48 puts the platform at
  # z_p = z - h = 0.28 in frame B, well inside the Delta's reachable heights (0.09 .. 0.398).
  # Not much farther: the wheel angles are limited to +-10 rad, i.e. 0.8 m of wheel travel
  # (r = 0.08 m), and the outer wheel of the 0.5 rad turn travels 0.1 m more than the base.
  pose: [0.58, 0.22, 0.48, 0.5]
via_points:
  # Roughly halfway, 4 cm to the left of the straight line and 1.5 cm above it; no `time`
  # (a free knot: the optimiser chooses when) and no `knot` (the planner picks one).
  - position: [0.17, 0.155, 0.52]
# A time + energy mix: one second of duration costs as much as 10 N^2 m^2 s of torque energy.
weights:
  U: 0.1
  w_t: 1
N: 50
discretisation: piecewise_linear
