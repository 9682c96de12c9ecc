#!/usr/bin/env bash
# Builds the whole C++ project with clang, AddressSanitizer and UndefinedBehaviorSanitizer into
# build-asan/ (with the libFuzzer targets) and runs the whole C++ test suite there; any sanitizer
# finding fails the test that hit it. The Python package is not built here: its extension module
# would need the sanitizer runtime preloaded into the Python interpreter. docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
# -O2, assertions (Eigen's bounds checks) on. Even so the sanitized planner is about 16x slower
# than the Release build (measured on the thesis case: 53 ms against 3.3 ms per Newton iteration;
# ASan's checks of the 72-byte dual numbers of the dynamics' derivatives and Eigen's small
# products dominate).
cmake -S . -B build-asan -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O2 -gline-tables-only" \
  -DMPM_SANITIZE=ON -DMPM_BUILD_FUZZERS=ON -DMPM_BUILD_PYTHON=OFF -DMPM_BUILD_BENCHMARKS=OFF \
  -DMPM_WARNINGS_AS_ERRORS=ON
# Also at build time: gtest_discover_tests runs each test binary to list its tests.
export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export LSAN_OPTIONS=suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --build build-asan -j"$(nproc)"
# `mpm plot` replaces itself with /usr/bin/python3 -m mpmplan.plot from the package next to the
# executable: lend it the Release build's package (built by scripts/build.sh, step 1 of
# scripts/test.sh), so that the sanitized CLI's part of `plot` is tested too. Without it the
# table's plot rows are left out.
exclude=""
if [ -d build/python/mpmplan ]; then
  ln -sfn ../build/python build-asan/python
else
  echo "sanitize.sh: build/python not built (scripts/build.sh): the mpm plot rows are left out" >&2
  exclude="/plot_"
fi
cd build-asan
# The whole suite. The tests scale the time limits they give solves by the build's slowdown
# (tests/test_budget.hpp); ctest's per-test timeout here is 30 minutes (tests/CMakeLists.txt).
if [ -n "$exclude" ]; then
  ctest --output-on-failure -j"$(nproc)" -E "$exclude" "$@"
else
  ctest --output-on-failure -j"$(nproc)" "$@"
fi
