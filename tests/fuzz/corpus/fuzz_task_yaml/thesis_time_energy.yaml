# mpmplan task file: thesis case 3 (Sec. 7.5), time and energy 1:1.
# Run: build/bin/mpm plan examples/tasks/thesis_time_energy.yaml --json
# (`mpm plan` without a task file plans this case.)
# Every key is described in docs/task-file.md; unknown keys are an error.
# SI units, radians; joint order of every 5-vector: [thL, thR, th1, th2, th3].
name: thesis case 3 (time and energy 1:1)
start:
  q: [0, 0, 1.3, 0.8, 1.4]     # the thesis's start configuration; base at the origin, at rest
goal:
  q: [1, 0.8, 1.1, 1.2, 1.1]   # the thesis's target configuration, reached at rest
# The thesis does not say how the two terms are scaled; mpmplan divides each by its
# single-objective optimum, cost = T/T* + E/E*: w_t = 1/T* with T* the minimum duration of
# case 1, U = 1/E* with E* the minimum energy of case 2 (both at N = 50 on the embedded robot).
# Measured: T* = 1.0 s (also the analytic jerk-limited time of thL) and E* = 5.0413 N^2 m^2 s;
# they must equal mpm::planning::thesis_case(ThesisCase::time_energy) (tests/test_task_yaml.cpp)
# and the planner's optima (tests/test_planner.cpp).
weights:
  U: 0.19836153373137883       # 1/E* = 1/5.0413
  w_t: 1.0                     # 1/T* = 1/1.0
  Q: 0
  delta: 0
N: 50
