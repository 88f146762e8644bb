#!/usr/bin/env bash
# Every C++ file of the project is in the form `clang-format` gives it under the tree's
# .clang-format (issue 17). Usage: scripts/check_format.sh [SOURCE_DIR]; exit 1 naming each file
# that differs, exit 2 when clang-format is not installed (`make deps` installs it).
# To mend: git ls-files '*.cpp' '*.hpp' | xargs clang-format -i
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
fmt=$(command -v clang-format || command -v clang-format-14 || true)
if [ -z "$fmt" ]; then
  echo "check_format: clang-format not found (Debian package clang-format)" >&2
  exit 2
fi
status=0
while IFS= read -r f; do
  if ! "$fmt" --style=file "$f" | cmp -s - "$f"; then
    echo "not formatted: $f"
    status=1
  fi
done < <(find geometry hand grasping perception reconstruction pipelines tests benchmarks fuzz \
           \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) | sort)
exit $status
