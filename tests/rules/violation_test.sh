#!/usr/bin/env bash
# layer_rules.sh must fail on a forbidden arrow: a copy of the tree (the map and the four
# product folders) passes, and the same copy with one control/ file including app/lab/session.h
# fails, naming that file and the arrow.
set -euo pipefail
root=${1:?usage: violation_test.sh ROOT}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp "$root/ARCHITECTURE.md" "$tmp/"
for d in app engine control ui; do
  (cd "$root" && find "$d" -type f \( -name '*.h' -o -name '*.cpp' \)) | while IFS= read -r f; do
    mkdir -p "$tmp/$(dirname "$f")" && cp "$root/$f" "$tmp/$f"
  done
done
rules="$root/tests/rules/layer_rules.sh"
if ! out=$(bash "$rules" "$tmp" 2>&1); then
  echo "FAIL: the unchanged copy is refused:"; echo "$out"; exit 1
fi
printf '#include "app/lab/session.h"\n' > "$tmp/control/deliberate_violation.cpp"
if out=$(bash "$rules" "$tmp" 2>&1); then
  echo "FAIL: a control/ -> app/lab include passed:"; echo "$out"; exit 1
fi
echo "$out"
grep -q 'control/deliberate_violation.cpp includes "app/lab/session.h": control may not include app/lab' <<<"$out" ||
  { echo "FAIL: the message does not name the file and the arrow"; exit 1; }
echo "ok: the clean copy passes, the deliberate control -> app/lab include fails"
