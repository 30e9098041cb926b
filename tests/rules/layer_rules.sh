#!/usr/bin/env bash
# The layers, checked from the map: every `#include "<folder>/..."` of a source file in app/,
# engine/, control/, ui/ or python/ must name its own room or a room that the rooms table of
# ARCHITECTURE.md lists under "May include" for it. Rooms are the table's folders; a file
# belongs to the longest folder that contains it.
#   tests/rules/layer_rules.sh ROOT           check (exit 1 and every violation on a breach)
#   tests/rules/layer_rules.sh ROOT --graph   print the include graph between rooms
set -euo pipefail
root=${1:?usage: layer_rules.sh ROOT [--graph]}
mode=${2:-check}
map="$root/ARCHITECTURE.md"
[ -f "$map" ] || { echo "layer_rules: $map not found" >&2; exit 2; }
cd "$root"
# Lines "FILE<TAB>INCLUDED-PATH" for every quoted include of the product's folders.
find $(ls -d app engine control ui python 2>/dev/null) -type f \( -name '*.h' -o -name '*.cpp' \) 2>/dev/null | sort |
  xargs -r grep -HoE '^#include "[^"]+"' | sed -E 's/:#include "([^"]+)"$/\t\1/' |
  awk -F'\t' -v map="$map" -v mode="$mode" '
    BEGIN {
      # The rooms table: rows "| `folder` | target | what | may include |" under "## Rooms".
      while ((getline line < map) > 0) {
        if (line ~ /^## Rooms/) { on = 1; continue }
        if (line ~ /^## /) on = 0
        if (!on || line !~ /^\| `/) continue
        n = split(line, col, "|")
        folder = col[2]; gsub(/[` ]/, "", folder)
        rooms[++nr] = folder
        may = col[n - 1]; allowed[folder] = " "
        while (match(may, /`[^`]+`/)) {
          allowed[folder] = allowed[folder] substr(may, RSTART + 1, RLENGTH - 2) " "
          may = substr(may, RSTART + RLENGTH)
        }
      }
      if (nr == 0) { print "layer_rules: no rooms table in " map > "/dev/stderr"; exit 2 }
    }
    function room_of(p,   i, best) {
      best = ""
      for (i = 1; i <= nr; ++i)
        if (index(p, rooms[i] "/") == 1 && length(rooms[i]) > length(best)) best = rooms[i]
      return best
    }
    {
      from = room_of($1); to = room_of($2)
      if (from == "") { print "layer_rules: " $1 " is in no room of the table"; ++bad; next }
      if (to == "" || to == from) next
      ++edges[from " -> " to]
      if (index(allowed[from], " " to " ") == 0 && mode != "--graph") {
        print "layer_rules: " $1 " includes \"" $2 "\": " from " may not include " to \
              " (ARCHITECTURE.md, rooms)"
        ++bad
      }
    }
    END {
      if (mode == "--graph") {
        for (e in edges) printf "%-28s %4d includes\n", e, edges[e] | "sort"
        exit 0
      }
      if (bad) { printf "layer_rules: %d include(s) across a forbidden arrow\n", bad; exit 1 }
      ne = 0; for (e in edges) ++ne
      printf "layer_rules: %d rooms, %d arrows between them, all allowed by the map\n", nr, ne
    }'
