#!/usr/bin/env bash
# Opt-in benchmark (not in the test command: times on a shared machine are noisy): the window's
# "as fast as possible" against the headless run of the same scenario, measured right after it.
#   scripts/bench_fast_forward.sh [SCENARIO] [RUNS]      (default: paper_spiral.json, 3 runs)
# Each run: `armlab gui --speed max --quit-after 10 --stats s.json` under its own Xvfb at
# 1280x800 (llvmpipe), then `armlab run` of the scenario; prints the window's measured
# real-time factor (--stats rtf_measured), the headless real_time_factor (metrics.json) and
# their ratio. Exit 1 when the median ratio is below 0.6. Needs build/release (scripts/build.sh
# release armlab armlab-gui), Xvfb and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-assets/scenarios/paper_spiral.json}
runs=${2:-3}
armlab=build/release/app/armlab
[ -x "$armlab" ] || { echo "bench_fast_forward: build first: scripts/build.sh release armlab armlab-gui" >&2; exit 2; }
[ -f "$scenario" ] || { echo "bench_fast_forward: $scenario: no such scenario file" >&2; exit 2; }
command -v Xvfb >/dev/null || { echo "bench_fast_forward: needs Xvfb (scripts/deps.sh)" >&2; exit 2; }

work=$(mktemp -d)
display=":$((100 + $$ % 800))"
Xvfb "$display" -screen 0 1280x800x24 -nolisten tcp >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null; rm -rf "$work"' EXIT
sleep 1

ratios=()
for i in $(seq 1 "$runs"); do
  DISPLAY=$display LIBGL_ALWAYS_SOFTWARE=1 "$armlab" gui --config-dir "$work/config" --size 1280x800 \
    --scenario "$scenario" --speed max --quit-after 10 --stats "$work/s.json" >"$work/gui.log" 2>&1 ||
    { cat "$work/gui.log" >&2; exit 1; }
  "$armlab" run --scenario "$scenario" --out "$work/run" >"$work/run.log" 2>&1 ||
    { cat "$work/run.log" >&2; exit 1; }
  line=$(python3 - "$work/s.json" "$work/run/metrics.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
m = json.load(open(sys.argv[2]))
gui, head = s["rtf_measured"], m["real_time_factor"]
print(f"{gui / head:.3f} window {gui:.1f}x (fps {s['fps']:.1f}, loop CPU {s['cpu_loop_thread_s']:.2f} s, "
      f"scopes {s['plot_ticks_per_bucket_max']} ticks/bucket, {s['plot_samples_dropped']} dropped), "
      f"headless {head:.1f}x (CPU-based {m['real_time_factor_cpu']:.1f}x), load {s.get('machine_load_1min', 0):.1f}")
EOF
)
  ratios+=("${line%% *}")
  echo "run $i: ratio ${line}"
done
median=$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
echo "median ratio window / headless: $median (target >= 0.6)"
awk -v m="$median" 'BEGIN {exit !(m >= 0.6)}'
