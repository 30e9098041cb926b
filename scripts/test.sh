#!/usr/bin/env bash
# Quick start 2: install what is missing, check the formatting, build and run every test in
# Release, then every test but the GUI's under AddressSanitizer + UndefinedBehaviorSanitizer,
# the threaded tests (label tsan) under ThreadSanitizer, and each libFuzzer target for
# FUZZ_SECONDS (default 15) seconds.
# The GUI tests (label `ui`) start their own Xvfb. Exit status is non-zero when anything fails.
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

echo "== AddressSanitizer + UBSan build and tests (not the GUI, the benchmarks, the soak)"
scripts/build.sh asan
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
(cd build/asan && ctest --output-on-failure -j "$jobs" --timeout 900 -LE "ui|bench|soak")

echo "== ThreadSanitizer: the link, its emulator, the GUI loops and the session (label tsan)"
scripts/tsan.sh

echo "== libFuzzer: scenario, URDF, pose CSV, link frame and fault-spec parsers"
scripts/fuzz.sh "${FUZZ_SECONDS:-15}"
