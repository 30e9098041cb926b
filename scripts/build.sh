#!/usr/bin/env bash
# Configure and build. Usage: scripts/build.sh [release|asan|tsan] [TARGET...]
#   release  build/release, everything (default)
#   asan     build/asan, AddressSanitizer + UBSan, without the GUI and the benchmarks (the
#            ASan stage of scripts/test.sh runs neither)
#   tsan     build/tsan, ThreadSanitizer, without the GUI and the benchmarks; give the targets
#            (scripts/test.sh builds only the tests labelled `tsan`)
# With TARGETs only those are built.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-release}
[ $# -gt 0 ] && shift
common=(-DARMLAB_BUILD_BENCH=OFF -DARMLAB_BUILD_GUI=OFF)
case "$kind" in
  release) dir=build/release; args=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build/asan; args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DARMLAB_SANITIZE=ON "${common[@]}") ;;
  tsan) dir=build/tsan; args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DARMLAB_TSAN=ON "${common[@]}") ;;
  *) echo "usage: scripts/build.sh [release|asan|tsan] [TARGET...]" >&2; exit 2 ;;
esac
gen=()
# ccache (installed by deps.sh), keyed on paths relative to the checkout (CCACHE_BASEDIR), so
# that worktrees and fresh clones of the repo share one cache.
if command -v ccache >/dev/null 2>&1; then
  args+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(pwd)}" CCACHE_NOHASHDIR=1
  export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-5G}"
fi
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
if [ ! -f "$dir/CMakeCache.txt" ]; then
  cmake -S . -B "$dir" "${gen[@]}" "${args[@]}" >/dev/null
else
  cmake "$dir" "${args[@]}" >/dev/null  # the kind's options, also on an older build folder
fi
if [ $# -gt 0 ]; then
  cmake --build "$dir" -j "$(nproc)" --target "$@"
else
  cmake --build "$dir" -j "$(nproc)"
fi
