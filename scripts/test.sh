#!/usr/bin/env bash
# Quick start 2: install what is missing, check the formatting, build and run every test in
# Release, then the threaded tests under ThreadSanitizer, then every test but the GUI's under
# AddressSanitizer + UndefinedBehaviorSanitizer. The GUI tests (label `ui`) start their own
# Xvfb. Exit status is non-zero when anything fails.
# A developer's fast loop instead: cmake --build build/release && ctest -L unit -j2 (< 30 s).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
jobs=$(nproc)

echo "== clang-format (.clang-format) over the sources"
scripts/format.sh --check

echo "== Release build and tests"
scripts/build.sh release
(cd build/release && ctest --output-on-failure -j "$jobs" --timeout 600)

echo "== ThreadSanitizer: the link, its emulator, the GUI loops and the session (label tsan)"
# Only the test executables this stage runs (no GUI, no benchmarks, not the armlab binary).
mapfile -t tsan_targets < <(sed -n 's/^ *# tsan-target: *//p' tests/CMakeLists.txt tests/*/CMakeLists.txt)
scripts/build.sh tsan "${tsan_targets[@]}"
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$(pwd)/tests/tsan.supp}
(cd build/tsan && ctest --output-on-failure -j "$jobs" --timeout 900 -L tsan)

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
