#!/usr/bin/env bash
# Opt-in benchmark of the streamed log (issue 24, "Streaming logs"): `armlab run`'s peak RSS
# (/usr/bin/time -v) on real_arm_wave.json for each duration given (default 60 600 3600), the
# log.csv size, and a complete-log check: python3's csv module reads every row, the row count
# is duration x control rate, every row has the header's cell count and the times are
# consecutive ticks. Prints one line per run and the largest RSS over the 60 s run's.
#   scripts/bench_log_memory.sh [DURATION...]      (ARMLAB=path/to/armlab, OUT=folder)
# The 3600 s run takes ~1 min of CPU and writes a 5.3 GB log.csv (the folder is removed after
# each run unless KEEP=1). Not part of the test suite: figures on a shared machine are noisy.
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${ARMLAB:-build/release/app/armlab}
out=${OUT:-/tmp/armlab_log_memory}
durations=("$@")
[ ${#durations[@]} -eq 0 ] && durations=(60 600 3600)
scenario=assets/scenarios/real_arm_wave.json
first_kb=""
for d in "${durations[@]}"; do
  dir="$out/d$d"
  rm -rf "$dir"
  /usr/bin/time -v "$exe" run --scenario "$scenario" --set "duration_s=$d" --out "$dir" --quiet \
    2> "$out.time.txt" || { cat "$out.time.txt" >&2; exit 1; }
  kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$out.time.txt")
  cpu=$(awk -F: '/User time/ {gsub(/ /, "", $2); print $2}' "$out.time.txt")
  size=$(stat -c %s "$dir/log.csv")
  check=$(python3 - "$dir/log.csv" "$d" <<'EOF'
import csv, sys
path, duration = sys.argv[1], float(sys.argv[2])
with open(path, newline="") as f:
    rows = csv.reader(f)
    header = next(rows)
    n, prev = 0, None
    for row in rows:
        if len(row) != len(header):
            sys.exit(f"row {n + 1}: {len(row)} cells, the header has {len(header)}")
        t = float(row[0])
        if abs(t - n * 0.001) > 1e-6:
            sys.exit(f"row {n + 1}: t = {t}, expected {n * 0.001}")
        n += 1
expected = round(duration * 1000)
if n != expected:
    sys.exit(f"{n} rows, expected {expected}")
print(f"{n} rows of {len(header)} columns, parsed")
EOF
)
  [ -z "$first_kb" ] && first_kb=$kb
  printf 'duration_s=%-5s peak RSS %6.1f MB (%+.1f %% of the first run)  user CPU %6s s  log.csv %8.1f MB  %s\n' \
    "$d" "$(echo "$kb / 1024" | bc -l)" "$(echo "100 * ($kb - $first_kb) / $first_kb" | bc -l)" \
    "$cpu" "$(echo "$size / 1000000" | bc -l)" "$check"
  [ "${KEEP:-0}" = 1 ] || rm -rf "$dir"
done
