#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang, -fsanitize=fuzzer,address,undefined) into
# build/fuzz and runs each for a bounded time. Fails on any crash, leak, timeout (> 2 s per
# input) or out-of-memory (> 2 GB); prints the executions per target.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 60, every target)
#   FUZZ_SECONDS=N      same as the first argument
#   FUZZ_MERGE=1        afterwards, merge new interesting inputs into tests/fuzz/corpus/
# Seeds: tests/fuzz/corpus/<name>/ and assets/; the working corpus (it grows from run to
# run) is build/fuzz/corpus/<name>/; crash reproducers land in build/fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${FUZZ_SECONDS:-60}}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scenario urdf pose_csv frame faults reference state gui_settings)
case "$seconds" in '' | *[!0-9]*) echo "fuzz.sh: seconds must be a whole number" >&2; exit 2 ;; esac

dir=build/fuzz
cxx=$(command -v clang++ || command -v clang++-14 || true)
[ -n "$cxx" ] || { echo "fuzz.sh: clang++ not found (scripts/deps.sh installs clang)" >&2; exit 2; }
args=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo)
if command -v ccache >/dev/null 2>&1; then
  args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(pwd)}" CCACHE_NOHASHDIR=1
fi
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
[ -f "$dir/CMakeCache.txt" ] || cmake -S tests/fuzz -B "$dir" "${gen[@]}" "${args[@]}" >/dev/null
cmake --build "$dir" -j "$(nproc)" --target "${targets[@]/#/fuzz_}"

# Seeds from the repository (assets and the tests' own corpus) into the working corpus.
seed() {  # name, then files or folders
  local name=$1
  shift
  mkdir -p "$dir/corpus/$name"
  for s in "$@"; do
    [ -e "$s" ] || continue
    if [ -d "$s" ]; then
      find "$s" -maxdepth 1 -type f -exec cp -n {} "$dir/corpus/$name/" \;
    else
      cp -n "$s" "$dir/corpus/$name/"
    fi
  done
}
seed scenario tests/fuzz/corpus/scenario assets/scenarios
seed urdf tests/fuzz/corpus/urdf assets/r7f_arm.urdf
seed pose_csv tests/fuzz/corpus/pose_csv
seed frame tests/fuzz/corpus/frame
seed faults tests/fuzz/corpus/faults
seed reference tests/fuzz/corpus/reference
seed state tests/fuzz/corpus/state
seed gui_settings tests/fuzz/corpus/gui_settings
mkdir -p "$dir/artifacts"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}:allocator_may_return_null=1"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(pwd)/tests/fuzz/lsan.supp:print_suppressions=0}"
status=0
summary=()
for t in "${targets[@]}"; do
  log="$dir/fuzz_$t.log"
  echo "== fuzz_$t: ${seconds} s"
  set +e
  "$dir/fuzz_$t" "$dir/corpus/$t" -max_total_time="$seconds" -timeout=2 -rss_limit_mb=2048 \
    -malloc_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$dir/artifacts/${t}-" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  corpus=$(ls "$dir/corpus/$t" | wc -l)
  if [ $rc -ne 0 ]; then
    status=1
    echo "fuzz_$t FAILED (exit $rc); the end of $log:" >&2
    tail -40 "$log" >&2
    summary+=("fuzz_$t: FAILED after ${execs:-?} executions, see $log and $dir/artifacts/")
  else
    summary+=("fuzz_$t: ${execs:-?} executions in ${seconds} s, no crash; corpus $corpus inputs")
  fi
  if [ "${FUZZ_MERGE:-0}" = 1 ]; then
    "$dir/fuzz_$t" -merge=1 "tests/fuzz/corpus/$t" "$dir/corpus/$t" >/dev/null 2>&1 || true
  fi
done
echo "== fuzz summary"
printf '  %s\n' "${summary[@]}"
exit $status
