#!/usr/bin/env bash
# Configure and build. Usage: scripts/build.sh [release|asan]  (default release)
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-release}
case "$kind" in
  release) dir=build/release; args=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build/asan; args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DARMLAB_SANITIZE=ON -DARMLAB_BUILD_BENCH=OFF) ;;
  *) echo "usage: scripts/build.sh [release|asan]" >&2; exit 2 ;;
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
fi
cmake --build "$dir" -j "$(nproc)"
