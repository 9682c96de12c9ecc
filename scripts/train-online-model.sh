#!/usr/bin/env bash
# Regenerates the shipped online model examples/models/online_default.json (docs/online.md):
# a dataset of offline optima (thesis case 3 weights, N = 20, wheels in [-2, 2] rad, Delta joints
# 0.05 rad inside their limits), then the ANFIS. Deterministic: same seeds, same model.
#   bash scripts/train-online-model.sh [COUNT] [BUILD]
set -euo pipefail
cd "$(dirname "$0")/.."
COUNT=${1:-1000}
BUILD=${2:-build}
mkdir -p "$BUILD/online"
"$BUILD/bin/mpm" dataset --count "$COUNT" --seed 1 --out "$BUILD/online/dataset.jsonl"
"$BUILD/bin/mpm" train --data "$BUILD/online/dataset.jsonl" --out examples/models/online_default.json
