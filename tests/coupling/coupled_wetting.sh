#!/usr/bin/env bash
# A drying stage at held boundary loads (issue 6, item 3). The tiny biaxial of tiny_biaxial.prm,
# wet at w = 1 %, is compressed to 2 % axial strain over t in [0, 2]; then the load program holds
# the platen and the lateral pressure (s = 2) while w falls linearly to 0 over t in [2, 3]. A dry
# twin runs the same program with w = 0. What must hold:
#  - the held stage holds: the prescribed axial strain and the load time do not change;
#  - the history's water column is the expression's value, 1 % down to 0;
#  - drying removes the capillary cohesion, so the deviator the wet sample carried falls by far
#    more than the dry twin's drifts over the same held stage (relaxation noise, ~1 %): at least
#    20 % against at most 5 %. If the water change were ignored both would drift alike.
# Usage: coupled_wetting.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
for case in wet dry; do
  w='0.01*(1 - min(max(t - 2, 0), 1))'; [ $case = dry ] && w=0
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
wet, dry = table("wet"), table("dry")
for r in wet:
    t = r["program_time"]
    assert all(math.isfinite(v) for v in r.values()), r
    w = 0.01 * (1 - min(max(t - 2, 0), 1))
    assert abs(r["water_content_at_origin"] - w) < 1e-12, (t, r["water_content_at_origin"], w)
    if t >= 2:
        assert r["load_time"] == 2.0 and abs(r["axial_strain"] - 0.02) < 1e-12, r
assert "water_content_at_origin" not in dry[0], "a constant water content needs no column"
drop_wet = 1 - at(wet, 3)["deviator_stress"] / at(wet, 2)["deviator_stress"]
drift_dry = abs(1 - at(dry, 3)["deviator_stress"] / at(dry, 2)["deviator_stress"])
print("deviator before/after the stage: wet %.1f -> %.1f Pa (drop %.1f %%), dry %.1f -> %.1f Pa (drift %.1f %%)"
      % (at(wet, 2)["deviator_stress"], at(wet, 3)["deviator_stress"], 100 * drop_wet,
         at(dry, 2)["deviator_stress"], at(dry, 3)["deviator_stress"], 100 * drift_dry))
assert drift_dry < 0.05, "the dry twin drifted %.3f over a held stage" % drift_dry
assert drop_wet > 0.20, "drying at held loads lowered the deviator by only %.3f" % drop_wet
print("ok")
PY
