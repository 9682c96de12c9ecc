#!/usr/bin/env bash
# Sets everything up (apt packages, build) and runs the main job on the embedded thesis robot:
# the kinematic analysis of the thesis's start and target configurations (Sec. 7.5), the
# minimum-time cycloidal trajectory between them (the planner's warm start), the thesis's three
# planning cases (7.5) with the offline planner, the time-energy Pareto front, the thesis's
# controller scenarios (Sec. 5.3.2), and the figures. Output: out/ (or $OUT).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
OUT=${OUT:-out}
mkdir -p "$OUT"
MPM=build/bin/mpm
START="0 0 1.3 0.8 1.4"
TARGET="1 0.8 1.1 1.2 1.1"
# Each result goes to a temporary file first: a failed step never leaves a half-written file.
run() {  # run FILE ARGS...: mpm ARGS --json > FILE atomically
  local file="$OUT/$1"; shift
  "$MPM" "$@" --json > "$file.tmp"
  mv "$file.tmp" "$file"
}
run model.json model
run kinematics_start.json fk --joints $START
run kinematics_target.json fk --joints $TARGET
run workspace.json workspace --resolution 21 --summary
run profile.json profile --from $START --to $TARGET --samples 201
# The offline planner: each case writes DIR/trajectory.json, knots.csv and samples.csv (1 kHz).
# Exit code 1 means "solved but not converged" (the result says why): keep going, report it;
# 2 (bad input) or anything else stops the job.
solve() {  # solve FILE ARGS...: mpm ARGS --json > FILE atomically, tolerating exit 1
  local file="$OUT/$1"; shift
  local rc=0
  "$MPM" "$@" --json > "$file.tmp" || rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ]; then rm -f "$file.tmp"; exit "$rc"; fi
  [ "$rc" -eq 1 ] && echo "warning: mpm $1 did not converge everywhere (see $file)" >&2
  mv "$file.tmp" "$file"
}
for c in min_time min_energy time_energy; do
  solve plan_$c.json plan examples/tasks/thesis_$c.yaml --out "$OUT/plan_$c"
done
solve pareto.json pareto examples/tasks/thesis_time_energy.yaml --points 5 --out "$OUT/pareto"
run simulate_line.json simulate --scenario line
run simulate_parabola.json simulate --scenario parabola
run condition_0.001.json simulate --scenario hold --self-motion 0.001 --joint-limit-gain 0
run condition_0.0001.json simulate --scenario hold --self-motion 0.0001 --joint-limit-gain 0
/usr/bin/python3 scripts/plot_results.py "$OUT"
echo "== start configuration q = [$START]"
$MPM fk --joints $START
echo "== target configuration q = [$TARGET]"
$MPM fk --joints $TARGET
echo "== minimum-time cycloidal trajectory (warm start of the planner)"
$MPM profile --from $START --to $TARGET
echo "== offline planner, thesis Sec. 7.5 (case 3: time and energy 1:1)"
$MPM plan examples/tasks/thesis_time_energy.yaml || true
echo "== task-space controller, thesis Sec. 5.3.2"
$MPM simulate --scenario line
$MPM simulate --scenario parabola
echo "results and figures written to $OUT/"
