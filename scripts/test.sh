#!/usr/bin/env bash
# Sets everything up (apt packages, builds) and runs every test: the Release suite, the sanitizer
# suite and the fuzzers (docs/reliability.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
# 1. The Release build's whole suite: C++ (GoogleTest), Python (pytest), the CLI, the viewer in
#    Chromium, the tutorial, the installed package, clang-format and clang-tidy.
(cd build && ctest --output-on-failure -j"$(nproc)")
# 2. The C++ suite again under AddressSanitizer + UndefinedBehaviorSanitizer (clang), with the
#    fuzz targets' regression inputs (docs/reliability.md).
bash scripts/sanitize.sh
# 3. Each libFuzzer target for a bounded time from its seed corpus; a crash, leak or hang fails.
bash scripts/fuzz.sh 30
