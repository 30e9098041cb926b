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

# == Fuzzing (issue 14): libFuzzer targets of tests/fuzz (clang, ASan + UBSan) built into
# build/fuzz, each run for FUZZ_SECONDS (default 60; 5 targets, about 5-6 min); fails on a
# crash, leak, timeout (> 2 s per input) or out-of-memory, and prints executions per target.
echo "== Fuzzing (scripts/fuzz.sh, ${FUZZ_SECONDS:-60} s per target)"
scripts/fuzz.sh "${FUZZ_SECONDS:-60}"
