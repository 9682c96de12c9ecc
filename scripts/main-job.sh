#!/usr/bin/env bash
# Sets everything up (apt packages, build) and runs the main job on the embedded thesis robot.
# Output goes to out/ (override with OUT=dir).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
OUT=${OUT:-out}
mkdir -p "$OUT"
MPM=build/bin/mpm
# Thesis Sec. 7.5: start and target configurations (base at the origin).
$MPM fk --joints 0 0 1.3 0.8 1.4 --json > "$OUT/kinematics_start.json.tmp" && mv "$OUT/kinematics_start.json.tmp" "$OUT/kinematics_start.json"
$MPM fk --joints 1 0.8 1.1 1.2 1.1 --json > "$OUT/kinematics_target.json.tmp" && mv "$OUT/kinematics_target.json.tmp" "$OUT/kinematics_target.json"
$MPM workspace --resolution 21 --json > "$OUT/workspace.json.tmp" && mv "$OUT/workspace.json.tmp" "$OUT/workspace.json"
echo "== start configuration q = [0, 0, 1.3, 0.8, 1.4]"
$MPM fk --joints 0 0 1.3 0.8 1.4
echo "== target configuration q = [1, 0.8, 1.1, 1.2, 1.1]"
$MPM fk --joints 1 0.8 1.1 1.2 1.1
echo "== workspace (21^3 grid)"
$MPM workspace --resolution 21
echo "results written to $OUT/"
