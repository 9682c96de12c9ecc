#!/usr/bin/env bash
# Runs each libFuzzer target of tests/fuzz for SECONDS (default 30) and fails if any finds a
# crash, a sanitizer report, a leak, a timeout (> 10 s for one input) or an out-of-memory
# (> 2048 MB). Assumes build-asan/ was built by scripts/sanitize.sh (clang, ASan + UBSan,
# -DMPM_BUILD_FUZZERS=ON); MPM_FUZZ_BUILD=DIR names another build folder.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]     (default: every target)
#
# Each fuzzer runs on a scratch copy of its seed corpus (tests/fuzz/corpus/<target>/ plus
# tests/fuzz/regressions/<target>/) with tests/fuzz/<target>.dict as its dictionary, so the
# checked-in corpus is never changed; crash inputs go to a scratch artifact folder, named in the
# failure line. The scratch folders are made under $TMPDIR, or MPM_FUZZ_ARTIFACTS=DIR (e.g. for
# CI to keep them); they are removed after a clean run unless MPM_FUZZ_KEEP=1 (grown corpora).
# A finding: minimise it (BIN -minimize_crash=1 -runs=10000 ARTIFACT), put it into
# tests/fuzz/regressions/<target>/, fix the bug, add a test to tests/test_fuzz_regressions.cpp.
set -uo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-30}
if ! [[ $seconds =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: scripts/fuzz.sh [SECONDS] [TARGET...]" >&2
  exit 2
fi
shift $(( $# > 0 ? 1 : 0 ))
build=${MPM_FUZZ_BUILD:-build-asan}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_robot_yaml fuzz_task_yaml fuzz_result_json fuzz_anfis_model fuzz_cli_args)

root=${MPM_FUZZ_ARTIFACTS:-${TMPDIR:-/tmp}}
mkdir -p "$root"
scratch=$(mktemp -d "$root/mpm-fuzz.XXXXXX")
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

failed=0
for t in "${targets[@]}"; do
  bin=$build/bin/$t
  if [ ! -x "$bin" ]; then
    echo "FAIL $t: $bin not found (build it: scripts/sanitize.sh, or cmake --build $build --target $t)"
    failed=1
    continue
  fi
  work=$scratch/$t
  mkdir -p "$work/corpus" "$work/artifacts"
  for d in tests/fuzz/corpus/$t tests/fuzz/regressions/$t; do
    [ -d "$d" ] && find "$d" -maxdepth 1 -type f -exec cp {} "$work/corpus/" \;
  done
  dict=()
  [ -f tests/fuzz/$t.dict ] && dict=(-dict=tests/fuzz/$t.dict)
  # -max_len: above every seed (a larger regression input is cut to it while fuzzing; ctest's
  # fuzz_regress_<target> runs it whole).
  "$bin" "$work/corpus" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -detect_leaks=1 \
    -max_len=16384 "${dict[@]}" -artifact_prefix="$work/artifacts/" -print_final_stats=1 >"$work/log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/log" | tail -1)
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$work/log" | tail -1)
  corp=$(find "$work/corpus" -type f | wc -l)
  artifacts=$(find "$work/artifacts" -type f | sort)
  if [ $rc -ne 0 ] || [ -n "$artifacts" ]; then
    failed=1
    echo "FAIL $t: exit $rc after ${execs:-?} execs; artifact: ${artifacts:-none}; log: $work/log"
    grep -E '^(==[0-9]+==ERROR|==mpm-fuzz==|SUMMARY|.*runtime error)|ERROR: libFuzzer' "$work/log" | head -5 | sed 's/^/    /'
  else
    echo "ok   $t: ${seconds} s, ${execs:-?} execs (${rate:-?}/s), ${cov:-cov: ?}, corpus ${corp} inputs"
  fi
done

if [ $failed -eq 0 ]; then
  if [ -n "${MPM_FUZZ_KEEP:-}" ]; then echo "fuzz: corpora and logs kept in $scratch"; else rm -rf "$scratch"; fi
  exit 0
fi
echo "fuzz: findings kept in $scratch (reproduce: $build/bin/<target> ARTIFACT)"
exit 1
