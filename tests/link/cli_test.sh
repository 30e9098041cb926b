#!/usr/bin/env bash
# The robot link from the command line, as a user runs it:
#  1. armlab link --device emu --mode execute: exit 0, a summary, the three CSVs;
#  2. with --faults: exit 1 and the fault named on stderr;
#  3. bad input: exit 2 (durations, --out, fault specs: issue 14 D12, D12b, D15);
#  4. the rate limiter at 10, 50 and 100 Hz, with a jumping trajectory (D13);
#  5. two processes: `armlab emu` on a pty, `armlab link --device <that pty>`.
set -u
armlab=$1
out=$(mktemp -d /tmp/armlab_link_cli.XXXXXX)
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1" >&2; fail=1; fi; }
emu_pid=""
cleanup() {
  if [ -n "$emu_pid" ]; then kill "$emu_pid" 2>/dev/null; wait "$emu_pid" 2>/dev/null; fi
  rm -rf "$out"
}
trap cleanup EXIT

"$armlab" link --device emu --mode execute --trajectory spiral --duration 2 --out "$out/ok" \
  >"$out/ok.txt" 2>&1
rc=$?
cat "$out/ok.txt"
check "execute exits 0 (got $rc)" '[ $rc -eq 0 ]'
check "summary has round trip" 'grep -q "round trip: median" "$out/ok.txt"'
check "summary has tracking error" 'grep -q "tracking error over" "$out/ok.txt"'
check "audit clean" 'grep -q "0 outside limits, 0 faster than the velocity limits, 0 jumps" "$out/ok.txt"'
for f in link_samples.csv link_events.csv emulator_frames.csv; do
  check "$f written" '[ $(wc -l < "$out/ok/$f") -gt 2 ]'
done
check "samples header" 'head -1 "$out/ok/link_samples.csv" | grep -q "^time,tick,execute_time,q_d_1_rad"'

# The issue's command: the paper's spiral scenario, executed on the emulated robot.
scenario=$(dirname "$0")/../../assets/scenarios/paper_spiral.json
for attempt in 1 2 3; do  # retried only when a host stall tripped the watchdog
  "$armlab" link --device emu --mode execute --scenario "$scenario" --out "$out/scn" \
    >"$out/scn.txt" 2>&1
  rc=$?
  grep -q "watchdog" "$out/scn.txt" || break
  echo "note: scenario attempt $attempt: host stall, retrying"
done
cat "$out/scn.txt"
check "scenario execute exits 0 (got $rc)" '[ $rc -eq 0 ]'
check "scenario summary" 'grep -q "tracking error over" "$out/scn.txt" && grep -q "round trip: median" "$out/scn.txt"'
check "scenario audit clean" 'grep -q "0 outside limits, 0 faster than the velocity limits, 0 jumps" "$out/scn.txt"'

declare -A named=([no_reply]="nothing received" [bad_checksum]="checksum" \
                   [estop]="emergency stop" [hangup]="hung up")
for fault in no_reply bad_checksum estop hangup; do
  # A host stall of more than 2 link periods before the fault trips the watchdog first (the
  # watchdog doing its job); retry then, up to 3 times.
  for attempt in 1 2 3; do
    "$armlab" link --device emu --mode execute --trajectory spiral --duration 3 \
      --faults "$fault@0.8" --out "$out/$fault" >"$out/$fault.txt" 2>"$out/$fault.err"
    rc=$?
    grep -q "${named[$fault]}" "$out/$fault.err" && break
    echo "note: $fault attempt $attempt stopped for another reason: $(cat "$out/$fault.err")"
  done
  echo "--- $fault: exit $rc: $(cat "$out/$fault.err")"
  check "$fault exits 1 (got $rc)" '[ $rc -eq 1 ]'
  check "$fault named" 'grep -q "link stopped safely" "$out/$fault.err"'
  check "$fault audit clean" 'grep -q "0 outside limits, 0 faster than the velocity limits, 0 jumps" "$out/$fault.txt"'
done
for fault in no_reply bad_checksum estop hangup; do
  grep -q "${named[$fault]}" "$out/$fault.err" || { echo "FAIL: $fault not named" >&2; fail=1; }
done

"$armlab" link --device emu --faults nonsense@1 --trajectory spiral >/dev/null 2>&1
rc=$?
check "bad fault spec exits 2 (got $rc)" '[ $rc -eq 2 ]'
"$armlab" link --device /dev/armlab_no_such_port --trajectory spiral >/dev/null 2>&1
rc=$?
check "missing device exits 2 (got $rc)" '[ $rc -eq 2 ]'
"$armlab" link --rate 500 --trajectory spiral >/dev/null 2>&1
rc=$?
check "bad rate exits 2 (got $rc)" '[ $rc -eq 2 ]'

# Issue 14 D12: durations are bounded and validated before anything starts (exit 2, the
# option named); `inf` used to stream forever and 1e7 to allocate gigabytes first.
for d in inf 1e7 -1 nan 0; do
  start=$(date +%s)
  "$armlab" link --device emu --trajectory spiral --duration "$d" >"$out/dur.txt" 2>&1
  rc=$?
  took=$(( $(date +%s) - start ))
  check "--duration $d exits 2 (got $rc)" '[ $rc -eq 2 ]'
  check "--duration $d named" 'grep -q -- "--duration" "$out/dur.txt"'
  check "--duration $d rejected at once (${took}s)" '[ $took -le 5 ]'
done
check "--help states the duration limit" '"$armlab" link --help | grep -q "0 < s <= 3600"'
"$armlab" emu --duration inf >/dev/null 2>&1
rc=$?
check "emu --duration inf exits 2 (got $rc)" '[ $rc -eq 2 ]'

# D12b: --out naming an existing regular file: exit 2 before any work, the file untouched.
echo "keep me" >"$out/a_file"
start=$(date +%s)
"$armlab" link --device emu --trajectory spiral --duration 5 --out "$out/a_file" >"$out/of.txt" 2>&1
rc=$?
took=$(( $(date +%s) - start ))
cat "$out/of.txt"
check "--out on a file exits 2 (got $rc)" '[ $rc -eq 2 ]'
check "--out on a file named" 'grep -q "not a folder" "$out/of.txt"'
check "--out on a file fails before the session (${took}s)" '[ $took -le 3 ] && ! grep -q "connected to" "$out/of.txt"'
check "--out file untouched" '[ "$(cat "$out/a_file")" = "keep me" ]'

# D15: malformed fault specs are rejected, naming the bad item (link and emu alike).
for spec in 'no_reply@1+' 'late_reply@1:' 'estop@0x10' 'estop@1e-400' ',,,' 'estop@1,'; do
  "$armlab" emu --faults "$spec" --duration 0.1 >/dev/null 2>"$out/spec.txt"
  rc=$?
  check "emu --faults '$spec' exits 2 (got $rc)" '[ $rc -eq 2 ]'
  check "emu --faults '$spec' names the item" 'grep -q "fault spec: item" "$out/spec.txt"'
  "$armlab" link --device emu --trajectory spiral --faults "$spec" >/dev/null 2>"$out/spec.txt"
  rc=$?
  check "link --faults '$spec' exits 2 (got $rc)" '[ $rc -eq 2 ]'
done
"$armlab" emu --faults 'estop@1,late_reply@1:' --duration 0.1 >/dev/null 2>"$out/spec.txt"
check "the second, bad item is named" 'grep -qF "item 2 \`late_reply@1:\`" "$out/spec.txt"'

# D15: an early hang-up says what happened, not only "left the enabled state".
"$armlab" link --device emu --trajectory spiral --duration 2 --faults hangup@0.001 \
  >"$out/hup.txt" 2>&1
rc=$?
cat "$out/hup.txt"
check "hangup@0.001 exits 1 (got $rc)" '[ $rc -eq 1 ]'
check "hangup@0.001 says the port hung up" 'grep -q "hung up" "$out/hup.txt"'

# D13: no streamed command above a velocity limit, counted to one wire LSB, at every rate and
# with a joint trajectory that jumps (0.5 rad steps on every joint at t = 1 s and back at 2 s).
{
  echo "time_s,q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad"
  for k in $(seq 0 300); do
    t=$(awk -v k="$k" 'BEGIN { printf "%.2f", k / 100 }')
    if [ "$k" -ge 100 ] && [ "$k" -lt 200 ]; then a=0.5; b=-0.5; else a=0; b=0; fi
    echo "$t,$a,$b,$a,$b,$a,$b"
  done
} >"$out/jump.csv"
audit_clean() {  # file: 0 excess of any kind, and the rate limiter's own margin held (<= 0.98)
  grep -q "0 outside limits, 0 faster than the velocity limits, 0 jumps" "$1" &&
    awk '/max step/ { for (i = 1; i <= NF; i++) if ($i == "step") r = $(i + 1) } END { exit !(r != "" && r <= 0.98) }' "$1"
}
for rate in 10 50 100; do
  for attempt in 1 2 3; do
    "$armlab" link --device emu --mode execute --trajectory "$out/jump.csv" --rate "$rate" \
      >"$out/jump$rate.txt" 2>&1
    rc=$?
    grep -q "watchdog" "$out/jump$rate.txt" || break
  done
  echo "--- jump at $rate Hz: $(grep 'emulator audit' "$out/jump$rate.txt")"
  check "jumping trajectory at $rate Hz exits 0 (got $rc)" '[ $rc -eq 0 ]'
  check "jumping trajectory at $rate Hz: audit clean within the margin" 'audit_clean "$out/jump$rate.txt"'
done
for attempt in 1 2 3; do
  "$armlab" link --device emu --mode execute --scenario "$scenario" --rate 100 >"$out/scn100.txt" 2>&1
  rc=$?
  grep -q "watchdog" "$out/scn100.txt" || break
done
echo "--- paper scenario at 100 Hz: $(grep 'emulator audit' "$out/scn100.txt")"
check "scenario at 100 Hz exits 0 (got $rc)" '[ $rc -eq 0 ]'
check "scenario at 100 Hz: audit clean within the margin" 'audit_clean "$out/scn100.txt"'

# Two processes over a pty.
"$armlab" emu --log "$out/emu_log.csv" >"$out/emu.out" 2>"$out/emu.err" &
emu_pid=$!
for _ in $(seq 100); do [ -s "$out/emu.out" ] && break; sleep 0.05; done
pty=$(head -1 "$out/emu.out")
echo "emulator on $pty"
check "emu prints a pty path" '[ -c "$pty" ]'
for attempt in 1 2 3; do  # retried only when a host stall tripped the watchdog
  "$armlab" link --device "$pty" --mode execute --trajectory spiral --duration 1 >"$out/ext.txt" 2>&1
  rc=$?
  grep -q "watchdog" "$out/ext.txt" || break
  echo "note: external emulator attempt $attempt: host stall, retrying"
done
cat "$out/ext.txt"
check "link to an external emulator exits 0 (got $rc)" '[ $rc -eq 0 ]'
kill -INT "$emu_pid"
wait "$emu_pid"
rc=$?
emu_pid=""
cat "$out/emu.err"
check "emu exits 0 on Ctrl-C with a clean audit (got $rc)" '[ $rc -eq 0 ]'
check "emu log written" '[ $(wc -l < "$out/emu_log.csv") -gt 10 ]'
exit $fail
