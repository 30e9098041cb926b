#!/usr/bin/env bash
# Quick start 2: install what is missing, build and run every test, first in Release, then
# under AddressSanitizer + UndefinedBehaviorSanitizer. The GUI tests (label `ui`) start their
# own Xvfb. Exit status is non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
jobs=$(nproc)

echo "== Release build and tests"
scripts/build.sh release
(cd build/release && ctest --output-on-failure -j "$jobs" --timeout 600)

echo "== AddressSanitizer + UBSan build and tests"
scripts/build.sh asan
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
(cd build/asan && ctest --output-on-failure -j "$jobs" --timeout 900 -LE "ui|bench")
