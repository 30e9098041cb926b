#!/usr/bin/env bash
# `armlab info` through its real command line: exit codes and messages that name the problem.
set -u
armlab=$1
shared=$2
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
    cat "$tmp/out" "$tmp/err"
    fail=1
  fi
}
expect 0 "chain link0 -> tool (6 joints)" -- "$armlab" info
expect 2 "/nonexistent.urdf: cannot open the URDF file" -- "$armlab" info --urdf /nonexistent.urdf
printf '<robot name="x">\n  <link name="a">\n</robot>\n' >"$tmp/broken.urdf"
expect 2 "broken.urdf:3:.*XML error" -- "$armlab" info --urdf "$tmp/broken.urdf"
expect 2 "unknown tip link 'no_such_link'" -- "$armlab" info --tip no_such_link
expect 2 "unknown base link 'nope'" -- "$armlab" info --base nope
expect 2 "no chain from base link 'link3' to tip link 'link1'" -- "$armlab" info --base link3 --tip link1
expect 2 "" -- "$armlab" info --no-such-flag
if [ -f "$shared/seed_r7/noid.urdf" ]; then
  expect 0 "chain body_link -> r_eef_grasp_link (7 joints)" -- \
    "$armlab" info --urdf "$shared/seed_r7/noid.urdf" --base body_link --tip r_eef_grasp_link
  expect 0 "1   r_shoulder_p_joint" -- \
    "$armlab" info --urdf "$shared/seed_r7/noid.urdf" --base body_link --tip r_eef_grasp_link
  expect 0 "chain body_link -> r_wrist_center (6 joints)" -- \
    "$armlab" info --urdf "$shared/seed_r7/noid.urdf" --base body_link --tip r_wrist_center
else
  echo "noid.urdf checks skipped: $shared absent"
fi
[ $fail -eq 0 ] && echo "all armlab info checks passed"
exit $fail
