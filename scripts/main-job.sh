#!/usr/bin/env bash
# The main job: sets everything up (apt packages, build) and runs, on the embedded thesis robot,
# the kinematic analysis of the thesis's start and target configurations (Sec. 7.5), the
# minimum-time cycloidal trajectory between them (the planner's warm start), the thesis's three
# planning cases (7.5), the time-energy Pareto front, the controller scenarios (Sec. 5.3.2),
# case 3 tracked by the closed-loop simulator and its 3D viewer; then the figures and one
# self-contained report. Output: out/ (or $OUT), the report out/report.html; docs/figures.md.
#
# The terminal shows one line per step; apt, compiler and solver output goes to out/setup.log.
# A plan that does not converge (mpm exit 1) does not stop the job: the report shows its status.
# Any other failure stops it with the log's last lines.
# Environment: OUT (output folder), MPM_BUILD_DIR (default build), MPM_SKIP_SETUP=1 (skip the
# install and build steps, use the build that is there).
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-out}
BUILD=${MPM_BUILD_DIR:-build}
MPM="$PWD/$BUILD/bin/mpm"
PY=/usr/bin/python3
mkdir -p "$OUT/figures" || { echo "main job: cannot create $OUT/" >&2; exit 1; }
LOG="$OUT/setup.log"
: > "$LOG"
export PYTHONPATH="$PWD/$BUILD/python${PYTHONPATH:+:$PYTHONPATH}"
export MPM_CLI="$MPM"
START="0 0 1.3 0.8 1.4"
TARGET="1 0.8 1.1 1.2 1.1"
CASES=(min_time min_energy time_energy)
declare -A CASE_TITLE=([min_time]="case 1, minimum time" [min_energy]="case 2, minimum energy"
                       [time_energy]="case 3, time and energy 1:1")

STEP=0
TOTAL=21
begin() {  # begin DESCRIPTION: the step's line on the terminal, its header in the log
  STEP=$((STEP + 1))
  printf '[%2d/%d] %s ... ' "$STEP" "$TOTAL" "$1"
  printf '\n=== [%d] %s\n' "$STEP" "$1" >> "$LOG"
}
fail() {  # fail REASON: a clear message and the log's last lines, then stop
  echo "FAILED"
  echo "main job: step $STEP failed: $1" >&2
  echo "--- last lines of $LOG:" >&2
  tail -n 30 "$LOG" >&2
  exit 1
}
run() {  # run DESCRIPTION CMD...: CMD's output into the log
  begin "$1"; shift
  echo "\$ $*" >> "$LOG"
  "$@" >> "$LOG" 2>&1 || fail "$* (exit code $?)"
  echo "ok"
}
result() {  # result FILE DESCRIPTION ARGS...: mpm ARGS --json > OUT/FILE, atomically
  local file="$OUT/$1" desc=$2; shift 2
  begin "$desc"
  echo "\$ mpm $* --json > $file" >> "$LOG"
  if "$MPM" "$@" --json > "$file.tmp" 2>> "$LOG"; then
    mv "$file.tmp" "$file"
    echo "ok"
  else
    local rc=$?
    rm -f "$file.tmp"
    fail "mpm $* (exit code $rc)"
  fi
}
status_of() {  # status_of RESULT.json: the key numbers of a plan, for the terminal
  "$PY" - "$1" 2>> "$LOG" <<'PYEOF' || echo "?"
import json, sys
d = json.load(open(sys.argv[1]))
print(f"{d['status']}, T = {d['duration']:.4g} s, energy term {d['objective']['energy']:.4g}, "
      f"max violation {d['max_violation']:.1e}, {d['solve_time_ms'] / 1000:.1f} s")
PYEOF
}
solve() {  # solve DESCRIPTION FILE ARGS...: mpm ARGS --out DIR; exit 1 (not converged) is reported, not fatal
  local desc=$1 file=$2; shift 2
  begin "$desc"
  echo "\$ mpm $*" >> "$LOG"
  local rc=0
  "$MPM" "$@" >> "$LOG" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ]; then fail "mpm $* (exit code $rc)"; fi
  if [ -n "$file" ]; then status_of "$file"; else [ "$rc" -eq 0 ] && echo "ok" || echo "not every point converged"; fi
}

if [ "${MPM_SKIP_SETUP:-0}" = 1 ]; then
  begin "install the Debian packages (scripts/install-deps.sh)"
  echo "skipped (MPM_SKIP_SETUP=1)"
  begin "build (scripts/build.sh)"
  [ -x "$MPM" ] || fail "no mpm executable at $MPM (MPM_BUILD_DIR=$BUILD)"
  echo "skipped (MPM_SKIP_SETUP=1), using $BUILD/"
else
  run "install the Debian packages (scripts/install-deps.sh)" bash scripts/install-deps.sh
  run "build (scripts/build.sh)" bash scripts/build.sh
  [ -x "$MPM" ] || { echo "main job: the build left no mpm executable at $MPM" >&2; exit 1; }
fi

result model.json "robot model (the embedded thesis robot)" model
result kinematics_start.json "kinematics at the start q = [$START]" fk --joints $START
result kinematics_target.json "kinematics at the target q = [$TARGET]" fk --joints $TARGET
result workspace.json "workspace of the Delta" workspace --resolution 21 --summary
result profile.json "minimum-time cycloidal profile (the planner's warm start)" \
  profile --from $START --to $TARGET --samples 201
for c in "${CASES[@]}"; do
  solve "plan ${CASE_TITLE[$c]}" "$OUT/plan_$c/trajectory.json" \
    plan "examples/tasks/thesis_$c.yaml" --out "$OUT/plan_$c"
done
solve "Pareto front, 5 points" "" pareto examples/tasks/thesis_time_energy.yaml --points 5 --out "$OUT/pareto"
# The AL-ANFIS online planner on case 3's pair (docs/online.md): its answer, in microseconds,
# next to the offline plans in the report (a plan_* folder).
solve "online planner (AL-ANFIS) on case 3's pair" "$OUT/plan_online_time_energy/trajectory.json" \
  online --model examples/models/online_default.json --from $START --to $TARGET --out "$OUT/plan_online_time_energy"
result simulate_line.json "controller, linear locus" simulate --scenario line
result simulate_parabola.json "controller, parabola-like locus" simulate --scenario parabola
result condition_0.001.json "controller, self-motion 0.001 rad/s (condition number)" \
  simulate --scenario hold --self-motion 0.001 --joint-limit-gain 0
result condition_0.0001.json "controller, self-motion 0.0001 rad/s (condition number)" \
  simulate --scenario hold --self-motion 0.0001 --joint-limit-gain 0

# Case 3 through the closed-loop simulator (mpm simulate --trajectory, issue 7 item 5): on the
# robot it was planned for (the feedforward is exact: errors at integration accuracy), and on a
# robot whose platform is 25 % heavier (feedback has to correct the model error).
CASE3="$OUT/plan_time_energy/trajectory.json"
run "case 3 tracked by the closed-loop simulator" \
  "$MPM" simulate --trajectory "$CASE3" --out "$OUT/tracking_time_energy"
sed 's/^\(  m_p: \)0\.8 /\11.0 /' examples/robots/thesis.yaml > "$OUT/robot_heavy_platform.yaml"
grep -q '^  m_p: 1.0 ' "$OUT/robot_heavy_platform.yaml" || { begin "heavier-platform robot file"; fail "could not derive it from examples/robots/thesis.yaml"; }
run "case 3 tracked on a robot with a 25 % heavier platform" \
  "$MPM" simulate --trajectory "$CASE3" --robot "$OUT/robot_heavy_platform.yaml" --hold 0.5 \
  --out "$OUT/tracking_heavy_platform"

# The figures (mpm plot = python3 -m mpmplan.plot). A plan that did not converge may hold no
# trajectory: then it has no figures, and the report says so.
plot() {  # plot RESULT NAME [ARGS...]
  local res=$1 name=$2; shift 2
  echo "\$ mpm plot $res --out $OUT/figures --name $name $*" >> "$LOG"
  "$MPM" plot "$res" --out "$OUT/figures" --name "$name" "$@" >> "$LOG" 2>&1
}
begin "figures (out/figures/*.png, *.svg)"
nfig=0
for c in "${CASES[@]}"; do
  if plot "$OUT/plan_$c/trajectory.json" "plan_$c" --task "examples/tasks/thesis_$c.yaml"; then
    nfig=$((nfig + 1))
  elif grep -q '"status": "converged"' "$OUT/plan_$c/trajectory.json" 2>/dev/null; then
    fail "the figures of plan_$c"
  else
    echo "(no figures of plan_$c: it did not converge and holds no trajectory)" >> "$LOG"
  fi
done
plot "$OUT/plan_online_time_energy/trajectory.json" plan_online_time_energy --task examples/tasks/thesis_time_energy.yaml \
  || fail "the figures of the online answer"
plot "$OUT/pareto/pareto.json" pareto || fail "the figures of the Pareto front"
plot "$OUT/profile.json" profile || fail "the figures of the profile"
for f in simulate_line simulate_parabola condition_0.001 condition_0.0001; do
  plot "$OUT/$f.json" "$f" || fail "the figures of $f"
done
plot "$OUT/tracking_time_energy/tracking.json" tracking_time_energy || fail "the figures of the tracked plan"
plot "$OUT/tracking_heavy_platform/tracking.json" tracking_heavy_platform \
  || fail "the figures of the plan tracked on the heavier robot"
echo "ok ($(find "$OUT/figures" -name '*.png' | wc -l) figures)"

# The 3D viewer of case 3 (mpm view, issue 7 item 4).
run "3D viewer of case 3 (out/viewer.html)" \
  "$MPM" view "$CASE3" --task examples/tasks/thesis_time_energy.yaml --out "$OUT/viewer.html"

begin "report (out/report.html)"
echo "\$ python3 -m mpmplan.report $OUT" >> "$LOG"
SUMMARY=$("$PY" -m mpmplan.report "$OUT" 2>> "$LOG") || fail "python3 -m mpmplan.report $OUT"
echo "ok"
echo
echo "$SUMMARY" | sed '$d'
echo
echo "results and figures in $OUT/, the report: $OUT/report.html (log: $LOG)"
