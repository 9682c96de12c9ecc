#!/usr/bin/env bash
# clang-format (the checked-in .clang-format) over every first-party C++ file: any file that
# clang-format would change fails, with the diff. Fix with: clang-format -i FILE.
# Usage: check_format.sh SOURCE_DIR
set -euo pipefail
cd "$1"
command -v clang-format >/dev/null || { echo "clang-format not found (apt-get install clang-format)"; exit 1; }
mapfile -t files < <(find include src apps tests bench python/src \
  \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) -not -path 'tests/fuzz/corpus/*' \
  -not -path 'tests/fuzz/regressions/*' 2>/dev/null | sort)
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f"
    clang-format "$f" | diff -u "$f" - | head -40 || true
    bad=$((bad + 1))
  fi
done
echo "clang-format: ${#files[@]} files, $bad not formatted"
[ $bad -eq 0 ]
