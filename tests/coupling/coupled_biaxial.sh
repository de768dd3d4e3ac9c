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
# Where the DEM steps go. Every DEM run takes at least 'minimum steps per update' (20) and one
# relaxation window (100) of at most 'maximum relax steps' (500), in whole windows.
c = s["results"]["dem_costs"]
n_mean, n_med, n_p90, n_max = (c["dem_steps_per_update_" + k] for k in ("mean", "median", "p90", "max"))
relax_share, unrelaxed = c["share_of_dem_steps_in_relaxation"], c["share_of_updates_unrelaxed"]
print("DEM steps per update: mean", n_mean, "median", n_med, "p90", n_p90, "max", n_max,
      "; relaxation share", relax_share, "; unrelaxed", unrelaxed)
assert 120 <= n_med <= n_p90 <= n_max, "step quantiles out of order or below 20 + 100"
assert 120 <= n_mean <= n_max
relax_mean = relax_share * n_mean
assert 100 - 1e-9 <= relax_mean <= 500 + 1e-9, "mean relaxation %g steps outside [100, 500]" % relax_mean
assert 0.0 <= unrelaxed <= 1.0
# an unrelaxed run relaxed for all of its 500 steps, so they alone bound the mean from below
assert relax_mean >= 500 * unrelaxed - 1e-9, "unrelaxed share %g inconsistent with %g relaxation steps" % (unrelaxed, relax_mean)
assert c["cell_update_wall_s_mean"] > 0
# the longest tenth of the updates holds at least a tenth of the steps, and at most all of them;
# it holds the longest update, and no more than ceil(N / 10) updates of the longest's length
tenth = c["share_of_dem_steps_in_longest_tenth_of_updates"]
print("share of DEM steps in the longest tenth of updates:", tenth)
assert 0.1 - 1e-9 <= tenth <= 1.0 + 1e-9, tenth
total = n_mean * c["cell_updates"]
assert tenth >= n_max / total - 1e-9, (tenth, n_max, total)
assert tenth <= math.ceil(0.1 * c["cell_updates"]) * n_max / total + 1e-9, (tenth, n_max, total)
print("ok")
PY
