# mpmplan task file: thesis case 1 (Sec. 7.5), minimum time.
# Run: build/bin/mpm plan examples/tasks/thesis_min_time.yaml --json
# Every key is described in docs/task-file.md; unknown keys are an error.
# SI units, radians; joint order of every 5-vector: [thL, thR, th1, th2, th3].
name: thesis case 1 (minimum time)
# No `robot:` key: the embedded thesis robot (the same as examples/robots/thesis.yaml).
start:
  q: [0, 0, 1.3, 0.8, 1.4]     # the thesis's start configuration; base at