#!/usr/bin/env bash
# The robot link from the command line, as a user runs it:
#  1. armlab link --device emu --mode execute: exit 0, a summary, the three CSVs;
#  2. with --faults: exit 1 and the fault named on stderr;
#  3. bad input: exit 2;
#  4. two processes: `armlab emu` on a pty, `armlab link --device <that pty>`.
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

# Two processes over a pty.
"$armlab" emu --log "$out/emu_log.csv" >"$out/emu.out" 2>"$out/emu.err" &
emu_pid=$!
for _ in $(seq 100); do [ -s "$out/emu.out" ] && break; sleep 0.05; done
pty=$(head -1 "$out/emu.out")
echo "emulator on $pty"
check "emu prints a pty path" '[ -c "$pty" ]'
"$armlab" link --device "$pty" --mode execute --trajectory spiral --duration 1 >"$out/ext.txt" 2>&1
rc=$?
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
