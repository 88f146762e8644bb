#!/usr/bin/env bash
# Every C++ source in the tree is named in a CMakeLists.txt (the build lists sources explicitly, so
# a file that is not listed would silently not be compiled, or a test silently not run).
# Usage: scripts/check_sources_listed.sh [SOURCE_DIR]; exit 1 naming each unlisted file.
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
status=0
while IFS= read -r f; do
  dir=$(dirname "$f")
  base=$(basename "$f" .cpp)
  case "$dir" in
    */src) lists="${dir%/src}/CMakeLists.txt" ;;
    tests/*) lists=tests/CMakeLists.txt ;;
    *) lists="$dir/CMakeLists.txt" ;;
  esac
  if ! grep -qE "(^|[[:space:]/(])${base}(\.cpp)?([[:space:])]|$)" "$lists" 2>/dev/null; then
    echo "not listed in $lists: $f"
    status=1
  fi
done < <(find geometry hand grasping perception reconstruction pipelines tests benchmarks fuzz -name '*.cpp' | sort | grep -E '^(geometry|hand|grasping|perception|reconstruction|pipelines)/src/|^tests/[a-z]+/[a-z_]+_test\.cpp$|^benchmarks/bench_|^fuzz/fuzz_')
exit $status
