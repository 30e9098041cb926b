#!/usr/bin/env bash
# clang-format (.clang-format: Google, 100 columns) over the project's C++ sources.
# Usage: scripts/format.sh [--check]   --check: change nothing, fail on any difference.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.cpp' '*.h' '*.hpp' 2>/dev/null ||
                     find app bench control engine tests tools ui -name '*.cpp' -o -name '*.h')
if [ "${1:-}" = "--check" ]; then
  clang-format --dry-run -Werror "${files[@]}"
  echo "clang-format: ${#files[@]} files formatted"
else
  clang-format -i "${files[@]}"
fi
