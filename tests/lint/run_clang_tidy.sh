#!/usr/bin/env bash
# clang-tidy (the checked-in .clang-tidy) over every first-party translation unit of a build
# folder's compile_commands.json: the library, the CLI, the Python bindings, the benchmarks and
# the tests. Any finding fails. Usage: run_clang_tidy.sh SOURCE_DIR BUILD_DIR [JOBS]
set -euo pipefail
src=$(cd "$1" && pwd); build=$(cd "$2" && pwd); jobs=${3:-$(nproc)}
[ -f "$build/compile_commands.json" ] || { echo "no $build/compile_commands.json"; exit 1; }
command -v run-clang-tidy >/dev/null || { echo "run-clang-tidy not found (apt-get install clang-tidy)"; exit 1; }
# First-party sources only: not the generated embeddings, not the fuzz targets' corpus.
mapfile -t files < <(/usr/bin/python3 - "$build/compile_commands.json" "$src" <<'PY'
import json, sys, os
src = sys.argv[2] + "/"
for e in json.load(open(sys.argv[1])):
    f = os.path.realpath(os.path.join(e["directory"], e["file"]))
    if f.startswith(src) and "/generated/" not in f and f.endswith(".cpp"):
        print(f)
PY
)
echo "clang-tidy: ${#files[@]} translation units, $jobs jobs"
# GCC's own warning flags in a GCC build's commands are unknown to clang: not a finding.
run-clang-tidy -p "$build" -j "$jobs" -quiet -extra-arg=-Wno-unknown-warning-option \
  "${files[@]}" > "$build/clang-tidy.log" 2>&1 && rc=0 || rc=$?
grep -E "(warning|error):" "$build/clang-tidy.log" | grep -v "^[0-9]* warnings\? generated" | sort -u || true
if [ $rc -ne 0 ]; then echo "clang-tidy: findings above (full log: $build/clang-tidy.log)"; exit 1; fi
echo "clang-tidy: clean"
