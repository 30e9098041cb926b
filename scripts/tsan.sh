#!/usr/bin/env bash
# ThreadSanitizer over the link, its emulator, the GUI loops and the session (tests labelled
# `tsan`). Builds only those test executables into build/tsan (no GUI, no benchmarks).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

# Only the test executables this stage runs (no GUI, no benchmarks, not the armlab binary).
mapfile -t tsan_targets < <(sed -n 's/^ *# tsan-target: *//p' tests/CMakeLists.txt tests/*/CMakeLists.txt)
scripts/build.sh tsan "${tsan_targets[@]}"
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$(pwd)/tests/tsan.supp}
(cd build/tsan && ctest --output-on-failure -j "$jobs" --timeout 900 -L tsan)

