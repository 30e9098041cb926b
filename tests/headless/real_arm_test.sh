#!/usr/bin/env bash
# The real 7-joint arm through the real command line (issue 11): the asset, the real-arm
# scenarios (inside the limits, every controller runs), bad input naming file and field, an
# infeasible trajectory saying where, and the link executing the simulated arm's joints on the
# emulator with a clean audit.
set -u
armlab=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect CODE PATTERN -- command...
  local code=$1 pattern=$2
  shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -ne "$code" ] || ! grep -q -- "$pattern" "$tmp/out" "$tmp/err"; then
    echo "FAIL: $* -> rc $rc (want $code), output lacks '$pattern'"
    tail -n 20 "$tmp/out" "$tmp/err"
    fail=1
  fi
}
json() {  # json FILE KEY: a number from metrics.json
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"
}
sc=$src/assets/scenarios
expect 0 "chain body_link -> r_eef_grasp_link (7 joints)" -- "$armlab" info --urdf "$src/assets/r7f_right_arm.urdf"
expect 0 "1   r_shoulder_p_joint" -- "$armlab" info --urdf "$src/assets/r7f_right_arm.urdf"
for s in real_arm_spiral real_arm_pick_place real_arm_wave; do
  expect 0 "" -- "$armlab" run --scenario "$sc/$s.json" --out "$tmp/$s" --no-plots --no-csv
  out=$(json "$tmp/$s/metrics.json" reference_outside_limits_rad)
  if [ "$out" != "0.0" ]; then echo "FAIL: $s leaves the joint limits by $out rad"; fail=1; fi
done
# Every controller on the 7-joint arm (shorter run). The scenario's expect block is its own
# controller's (rbf_ndo, above); the baselines must track within 5 mm (smc_sign and fa_smc, the
# weakest, reach ~1.1 mm here).
for c in smc_ndo smc_sign pd_ndo fa_smc ctc; do
  expect 0 "" -- "$armlab" run --scenario "$sc/real_arm_spiral.json" --controller $c \
    --set duration_s=3 --set 'expect={"max_error_max": 5e-3}' --out "$tmp/c_$c" --no-plots --no-csv
done
# Bad input names the scenario file and the field.
expect 2 "real_arm_spiral.json: field 'tip'.*unknown tip link 'no_such_link'" -- \
  "$armlab" run --scenario "$sc/real_arm_spiral.json" --tip no_such_link --out "$tmp/bad"
# Infeasible: the spiral 4x faster and wider says where (time, joints at a limit).
expect 2 "real_arm_spiral.json: the path is not reachable within the joint limits at t = .* s" -- \
  "$armlab" run --scenario "$sc/real_arm_spiral.json" --set trajectory.omega_rad_s=12.6 \
  --set trajectory.radius_m=0.05 --out "$tmp/fast"
# Too fast for a velocity limit: the wave in a tenth of its time.
python3 - "$sc/real_arm_wave.json" "$tmp/wave_fast.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["urdf"] = sys.argv[1].rsplit("/", 2)[0] + "/r7f_right_arm.urdf"
for w in s["trajectory"]["waypoints"]:
    w["time_s"] = w["time_s"] / 10
s["duration_s"] = s["duration_s"] / 10
json.dump(s, open(sys.argv[2], "w"))
PY
expect 2 "infeasible trajectory: at t = .* s joint .* rad/s, above its velocity limit" -- \
  "$armlab" run --scenario "$tmp/wave_fast.json" --out "$tmp/fast2"
# Sim, then the robot: the simulated joints streamed to the emulator, unmapped. Retried (up to
# 3 attempts) only when a host stall tripped the link's watchdog, as tests/link/cli_test.sh
# does: the watchdog doing its job on a loaded machine, not a failure of what is tested here.
for attempt in 1 2 3; do
  "$armlab" link --device emu --mode execute --scenario "$sc/real_arm_spiral.json" \
    --out "$tmp/link" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  grep -q "watchdog" "$tmp/out" "$tmp/err" || break
  echo "note: link attempt $attempt: host stall (watchdog), retrying"
done
if [ "$rc" -ne 0 ] || ! grep -q "no D-H mapping" "$tmp/out" "$tmp/err"; then
  echo "FAIL: armlab link --mode execute real_arm_spiral -> rc $rc (want 0, 'no D-H mapping')"
  tail -n 20 "$tmp/out" "$tmp/err"
  fail=1
fi
grep -q "0 outside limits, 0 faster than the velocity limits, 0 jumps" "$tmp/out" ||
  { echo "FAIL: link audit"; grep audit "$tmp/out"; fail=1; }
gap=$(sed -n 's/.*tip gap [^:]*: RMS \([0-9.]*\) mm.*/\1/p' "$tmp/out")
if [ -z "$gap" ] || ! python3 -c "import sys; sys.exit(0 if float('$gap') < 1.0 else 1)"; then
  echo "FAIL: tip gap simulated - measured '$gap' mm (want < 1 mm)"
  grep -i gap "$tmp/out"
  fail=1
fi
[ $fail -eq 0 ] && echo "all real-arm checks passed (tip gap $gap mm)"
exit $fail
