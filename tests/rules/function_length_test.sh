#!/usr/bin/env bash
# function_length.sh must catch a long function and a stale allowlist entry: a tree with one
# 121-line function fails naming it, passes when it is listed, and fails again when the listed
# function is shortened to 120 lines.
set -euo pipefail
root=${1:?usage: function_length_test.sh ROOT}
rules="$root/tests/rules/function_length.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp"/{app,engine,control,ui}
body() {  # a function of $1 lines in all
  echo "int Long() {"
  for ((i = 0; i < $1 - 3; ++i)); do echo "  int x$i = $i;"; done
  echo "  return 0;"
  echo "}"
}
body 121 > "$tmp/app/long.cpp"
: > "$tmp/list.txt"
if out=$(bash "$rules" "$tmp" "$tmp/list.txt" 2>&1); then
  echo "FAIL: a 121-line function passed:"; echo "$out"; exit 1
fi
grep -q '^app/long.cpp:Long is 121 lines' <<<"$out" ||
  { echo "FAIL: the message does not name the function and its length:"; echo "$out"; exit 1; }
echo "app/long.cpp:Long" > "$tmp/list.txt"
out=$(bash "$rules" "$tmp" "$tmp/list.txt" 2>&1) ||
  { echo "FAIL: the listed long function is refused:"; echo "$out"; exit 1; }
body 120 > "$tmp/app/long.cpp"
if out=$(bash "$rules" "$tmp" "$tmp/list.txt" 2>&1); then
  echo "FAIL: a listed function of 120 lines passed (the list must shrink):"; echo "$out"; exit 1
fi
grep -q 'app/long.cpp:Long is listed' <<<"$out" ||
  { echo "FAIL: the stale entry is not named:"; echo "$out"; exit 1; }
echo "ok: 121 lines fail, a listed one passes, a listed one at 120 lines fails"
