#!/usr/bin/env bash
# Every built-in RVE example (examples/rve/*.prm) runs as shipped, its cell reduced to 100
# grains (about 40 s for all eight): it exits 0, and its history.csv and summary.json are
# complete and finite. This catches an example that no longer parses or no longer runs, which
# only its users would otherwise find. The figures of the examples at 400 grains are in their
# headers and in the README.
# Usage: rve_examples.sh meniscus examples_dir
set -eu
meniscus="$1"; examples="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
n=0
for e in "$examples"/rve/*.prm; do
  name=$(basename "$e" .prm)
  printf 'include %s\nset output directory = %s\nsubsection Packing\n  set number of grains = 100\nend\n' \
    "$e" "$work/$name" > "$work/$name.prm"
  "$meniscus" rve "$work/$name.prm" > "$work/$name.log" 2>&1 || { echo "FAIL: $name"; cat "$work/$name.log"; exit 1; }
  /usr/bin/python3 - "$work/$name" "$name" <<'PY'
import csv, json, math, sys
d, name = sys.argv[1], sys.argv[2]
rows = list(csv.reader(open(d + "/history.csv")))
assert len(rows) > 2, name + ": history.csv has no rows"
assert all(math.isfinite(float(v)) for r in rows[1:] for v in r), name + ": a value in history.csv is not finite"
s = json.load(open(d + "/summary.json"))
assert s["command"] == "rve", name
print("%-18s %6d rows, %s s" % (name, len(rows) - 1, s["wall_time_s"]))
PY
  n=$((n + 1))
done
[ "$n" -ge 8 ] || { echo "FAIL: found $n examples, expected the 8 of the README"; exit 1; }
echo "ok: $n RVE examples"
