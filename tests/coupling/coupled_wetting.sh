#!/usr/bin/env bash
# A drying stage at held boundary loads (issue 6, item 3). The tiny biaxial of tiny_biaxial.prm,
# wet at w = 1 %, is compressed to 2 % axial strain over t in [0, 2]; then the load program holds
# the platen and the lateral pressure (s = 2) while w falls linearly to 0 over t in [2, 3]. A
# wet twin runs the same program with w = 1 % throughout: the two runs are the same computation
# up to t = 2, and differ only by the water after it. What must hold:
#  - the held stage holds: the prescribed axial strain and the load time do not change;
#  - the history's water column is the expression's value, 1 % down to 0;
#  - the two runs agree bit for bit up to t = 2;
#  - drying removes the capillary cohesion: at t = 3 the dried sample carries a deviator at
#    least 20 % below its twin's. If the water change were ignored the two would be identical.
# The twin is wet, not dry, because a sample at failure held at a fixed platen and a constant
# lateral stress goes on deforming inside and its deviator relaxes, wet or dry, by an amount
# that depends on the path's round-off: a dry twin drifted by 1 % on one CPU and by 5.5 % on
# another (a Zen 3 build, 2026-12-20), where the test asked for at most 5 %. The wet twin is
# the same sample under the same held loads, so the comparison isolates the water (on that
# build: 987.4 Pa at t = 2; at t = 3 the twin 981.3 Pa, the dried sample 561.1 Pa).
# Usage: coupled_wetting.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
for case in dried twin; do
  w='0.01*(1 - min(max(t - 2, 0), 1))'; [ $case = twin ] && w=0.01
  sed -e "s|OUTDIR|$work/$case|" \
      -e "s|set water content = 0|set water content = $w|" \
      -e "s|set final axial strain = 0.004|set final axial strain = 0.02|" \
      -e "s|set type                  = biaxial|set type = biaxial\n  set load program = 0:0, 2:2, 3:2|" \
      -e "s|set initial step = 1|set initial step = 0.5|" -e "s|set maximum step = 1|set maximum step = 0.5|" \
      "$prm" > "$work/$case.prm"
  "$meniscus" bvp "$work/$case.prm" > "$work/$case.log" 2>&1 || { cat "$work/$case.log"; exit 1; }
  grep -q "reached the end of the load program" "$work/$case.log" || { echo "FAIL: $case did not complete"; cat "$work/$case.log"; exit 1; }
done
/usr/bin/env python3 - "$work" <<'PY'
import csv, math, sys
def table(case):
    rows = list(csv.reader(open(sys.argv[1] + "/" + case + "/history.csv")))
    head = rows[0]
    return [{h.split(" ")[0]: float(v) for h, v in zip(head, r)} for r in rows[1:]]
def at(rows, t):
    return [r for r in rows if abs(r["program_time"] - t) < 1e-9][0]
dried, twin = table("dried"), table("twin")
for r in dried:
    t = r["program_time"]
    assert all(math.isfinite(v) for v in r.values()), r
    w = 0.01 * (1 - min(max(t - 2, 0), 1))
    assert abs(r["water_content_at_origin"] - w) < 1e-12, (t, r["water_content_at_origin"], w)
    if t >= 2:
        assert r["load_time"] == 2.0 and abs(r["axial_strain"] - 0.02) < 1e-12, r
assert "water_content_at_origin" not in twin[0], "a constant water content needs no column"
for a, b in zip(dried, twin):
    if a["program_time"] <= 2:
        assert a == dict(b, water_content_at_origin=a["water_content_at_origin"]), (a, b)
q_dried, q_twin, q_2 = at(dried, 3)["deviator_stress"], at(twin, 3)["deviator_stress"], at(dried, 2)["deviator_stress"]
drop = 1 - q_dried / q_twin
print("deviator at t = 2: %.1f Pa; at t = 3: dried %.1f Pa, wet twin %.1f Pa (%.1f %% below the twin)"
      % (q_2, q_dried, q_twin, 100 * drop))
assert drop > 0.20, "drying at held loads lowered the deviator by only %.3f below the wet twin" % drop
print("ok")
PY
