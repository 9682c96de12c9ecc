#!/usr/bin/env bash
# Regenerates the shipped online model examples/models/online_default.json (docs/online.md):
# two datasets of offline optima (thesis case 3 weights, N = 20, wheels in [-2, 2] rad, Delta
# joints 0.05 rad inside their limits; 1000 pairs of seed 1 and 3000 of seed 2), then the ANFIS
# with mpm train's defaults (pair_timing features, radius 1, width 3, ridge 1e-5: 18 rules).
# Deterministic: same seeds, same build, same model. About 35 minutes on 2 idle cores.
#   bash scripts/train-online-model.sh [BUILD]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
mkdir -p "$BUILD/online"
"$BUILD/bin/mpm" dataset --count 1000 --seed 1 --out "$BUILD/online/dataset.jsonl"
"$BUILD/bin/mpm" dataset --count 3000 --seed 2 --out "$BUILD/online/dataset2.jsonl"
"$BUILD/bin/mpm" train --data "$BUILD/online/dataset.jsonl" "$BUILD/online/dataset2.jsonl" \
  --out examples/models/online_default.json
