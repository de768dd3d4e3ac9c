#!/usr/bin/env bash
# A tiny coupled FEMxDEM biaxial through a few load steps: it must complete, and the axial
# stress must exceed the confining pressure (a granular specimen compressed axially carries a
# deviator) while staying finite. Usage: coupled_biaxial.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed "s|OUTDIR|$work/out|" "$prm" > "$work/case.prm"
"$meniscus" bvp "$work/case.prm" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
grep -q "reached the end of the load program" "$work/log" || { echo "FAIL: did not complete"; cat "$work/log"; exit 1; }
/usr/bin/env python3 - "$work/out" <<'PY'
import csv, json, math, sys
d = sys.argv[1]
rows = list(csv.reader(open(d + "/history.csv")))
head, data = rows[0], [list(map(float, r)) for r in rows[1:]]
col = [i for i, h in enumerate(head) if h.startswith("axial_stress")][0]
last = data[-1][col]
print("axial stress at the end:", last, "Pa; columns:", head)
assert all(math.isfinite(r[col]) for r in data), "NaN in the history"
assert last > 300.0 * 1.05, "axial stress %g Pa does not exceed the confinement 300 Pa" % last
s = json.load(open(d + "/summary.json"))
assert s["command"] == "bvp"
print("ok")
PY
