#!/usr/bin/env bash
# No function in app/ engine/ control/ ui/ longer than 120 lines (issue 23: one module, one
# job), measured by universal-ctags (line: to end: of every C++ function definition).
# Usage: function_length.sh ROOT [ALLOWLIST]
# ALLOWLIST (default ROOT/tests/rules/long_functions.txt) holds `file:function` lines of the
# functions known to be long (# comments and blank lines ignored). Fails when a function not
# listed is over 120 lines, and when a listed one is no longer over 120 (or no longer exists),
# so that the list only shrinks.
set -euo pipefail
root=${1:?usage: function_length.sh ROOT [ALLOWLIST]}
allow=${2:-$root/tests/rules/long_functions.txt}
limit=120
command -v ctags >/dev/null 2>&1 || { echo "function_length: ctags (universal-ctags) not found"; exit 2; }
ctags --version 2>/dev/null | grep -q 'Universal Ctags' ||
  { echo "function_length: ctags is not universal-ctags"; exit 2; }
long=$(cd "$root" && ctags --fields=+ne --languages=C++ --c++-kinds=f -o - -R app engine control ui |
  awk -F'\t' -v limit=$limit '{l=0; e=0
    for (i = 4; i <= NF; i++) { if ($i ~ /^line:/) l = substr($i, 6); if ($i ~ /^end:/) e = substr($i, 5) }
    if (e - l + 1 > limit) printf "%s:%s %d\n", $2, $1, e - l + 1}' | sort -u)
listed=""
[ -f "$allow" ] && listed=$(sed -e 's/#.*//' -e 's/[[:space:]]*$//' "$allow" | grep -v '^$' | sort -u || true)
fail=0
while read -r key n; do
  [ -n "$key" ] || continue
  if ! grep -qxF "$key" <<<"$listed"; then
    echo "$key is $n lines (over $limit): split it into named steps"
    fail=1
  fi
done <<<"$long"
while read -r key; do
  [ -n "$key" ] || continue
  if ! awk '{print $1}' <<<"$long" | grep -qxF "$key"; then
    echo "$key is listed in $(basename "$allow") but is no longer over $limit lines: remove it"
    fail=1
  fi
done <<<"$listed"
[ $fail -eq 0 ] || exit 1
echo "ok: no function over $limit lines outside $(basename "$allow") ($(grep -c . <<<"$listed" || true) listed)"
