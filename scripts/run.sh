#!/usr/bin/env bash
# Quick start 1: install what is missing, build (Release) and start armlab. With a display it
# opens the GUI on the paper's scenario; without one it runs the headless demo of the same
# scenario and says where its results are. Extra arguments go to `armlab gui`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh release
bin=build/release/app/armlab
scenario=assets/scenarios/paper_spiral.json
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec "$bin" gui --scenario "$scenario" "$@"
fi
echo "armlab: no display found; running the headless demo instead (the GUI needs DISPLAY;"
echo "        under Xvfb: xvfb-run -s '-screen 0 1280x800x24' $bin gui --scenario $scenario)"
out=out/demo
"$bin" run --scenario "$scenario" --out "$out"
echo "armlab: results in $out (metrics.json, log.csv, *.svg)"
