#!/usr/bin/env bash
# Builds the whole C++ project with clang, AddressSanitizer and UndefinedBehaviorSanitizer into
# build-asan/ (with the libFuzzer targets) and runs the C++ test suite there; any sanitizer
# finding fails the test that hit it. The Python package is left out: its extension module
# would need the sanitizer runtime preloaded into the Python interpreter. docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-asan -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -gline-tables-only" \
  -DMPM_SANITIZE=ON -DMPM_BUILD_FUZZERS=ON -DMPM_BUILD_PYTHON=OFF -DMPM_BUILD_BENCHMARKS=OFF \
  -DMPM_WARNINGS_AS_ERRORS=ON
# Also at build time: gtest_discover_tests runs each test binary to list its tests.
export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export LSAN_OPTIONS=suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --build build-asan -j"$(nproc)"
# By default the suites that solve whole planning problems many times are left out: at -O1 with
# Eigen's assertions the sanitized solver is 20-50x slower, the thesis case at N = 50 runs into
# the solver's 60 s time limit, and these suites alone would take hours on CI's two cores. What
# runs covers every loader and the CLI's bad-input table, the models and their derivatives, the
# solvers on their toy problems (failures included), the online planner, ANFIS, the determinism
# of the online planner and the fuzz regressions. `scripts/sanitize.sh --all` runs everything.
# The table's `mpm plot` rows need the Python package, which this build leaves out (above).
slow='/plot_|^(CliPlan|CliPlanTask|CliPareto|Planner|solvers/PlannerDeterminism|CliDeterminism|Dataset|DatasetCli|Tracking|TrackingCli|CliSimulate|Simulation|OnlineAccuracyHeldOut|peers/PeerTest|Nefik|NefikCli|PlanJson)\.|Anfis\.TrainsPlannerSizedProblems'
cd build-asan
if [ "${1:-}" = "--all" ]; then
  shift
  ctest --output-on-failure -j"$(nproc)" --timeout 3600 "$@"
else
  ctest --output-on-failure -j"$(nproc)" --timeout 600 -E "$slow" "$@"
fi
