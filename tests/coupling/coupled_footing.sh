#!/usr/bin/env bash
# A strip footing on a weightless layer of DEM cells (issue 6, examples: footing on dry and wet
# sand). The cells are prepared at q = 300 Pa and the layer is held there by a surcharge q on
# its surface, the footing's faces included until the footing is pushed. What must hold:
#  - over t in [0, 1] (nothing pushed, the footing's faces free) its reaction is the Newton
#    residual there, below 1 % of q;
#  - the initial state is in equilibrium: a twin run whose footing is held where it stands
#    (final settlement 0) carries p = q, the surcharge, to 3 % (the relaxed cells' stresses
#    scatter by ~1 % of p); without the surcharge on the footing's faces before the push, or on
#    the surface, the layer would relax first and the held footing carry less;
#  - pushing the footing raises its pressure above the surcharge q, monotonically here;
#  - with gravity the layer weighs its cells' bulk density and starts geostatic, p(y) = q +
#    rho_b g (D - y): held where it stands, the footing still carries q to 3 %, and the initial
#    state is out of balance by less than 10 % of the internal force (the 80-grain cells' own
#    stress scatter, as in coupled_cut.sh; a layer left at p = q under its weight would be out
#    by the weight itself, here 5 times q at the base);
#  - a footing on DEM cells with a density > 0 (the weight is the cells' own) is refused.
# Usage: coupled_footing.sh meniscus
set -eu
meniscus="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cat > "$work/case.prm" <<PRM
set output directory = $work/out
subsection Problem
  set type                  = footing
  set finite element degree = 1
  set quadrature points     = 2
  set gravity               = 0
end
subsection Footing
  set footing width       = 0.1
  set domain half width   = 0.15
  set depth               = 0.1
  set cells under footing = 1
  set grading             = 2
  set final settlement    = 0.002
end
subsection Material
  set material = dem
  set density  = 0
end
subsection DEM cells
  set inertial number = 5e-3
  set maximum relax steps = 500
  subsection Material
    set normal stiffness = 1000
    set friction coefficient = 0.4
  end
  subsection Packing
    set number of grains = 80
    set minimum diameter = 0.0008
    set maximum diameter = 0.0025
    set target pressure = 300
  end
end
subsection Newton
  set relative tolerance = 2e-2
  set absolute tolerance = 1e-6
  set maximum iterations = 12
end
subsection Load stepping
  set initial step = 0.5
  set maximum step = 0.5
  set minimum step = 0.05
end
subsection Output
  set vtu interval = 0
  set verbose      = false
end
PRM
"$meniscus" bvp "$work/case.prm" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
grep -q "reached the end of the load program" "$work/log" || { echo "FAIL: did not complete"; cat "$work/log"; exit 1; }
/usr/bin/env python3 - "$work/out/history.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
data = [dict(zip([h.split(" ")[0] for h in rows[0]], map(float, r))) for r in rows[1:]]
q = 300.0
before = [r for r in data if r["pseudo_time"] <= 1.0]
after = [r for r in data if r["pseudo_time"] > 1.0]
print("footing pressure [Pa]:", [(r["pseudo_time"], round(r["footing_pressure"], 2)) for r in data])
assert before and after
assert all(abs(r["footing_pressure"]) < 0.01 * q for r in before), "reaction before the push: not in equilibrium"
assert after[0]["footing_pressure"] > q, "the pushed footing carries less than the surcharge"
assert all(b["footing_pressure"] > a["footing_pressure"] for a, b in zip(after, after[1:])), "not monotonic"
print("ok")
PY
sed -e "s|set final settlement    = 0.002|set final settlement    = 0|" -e "s|$work/out|$work/held|" \
  "$work/case.prm" > "$work/held.prm"
"$meniscus" bvp "$work/held.prm" > "$work/held.log" 2>&1 || { cat "$work/held.log"; exit 1; }
/usr/bin/env python3 - "$work/held/history.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
data = [dict(zip([h.split(" ")[0] for h in rows[0]], map(float, r))) for r in rows[1:]]
held = [r["footing_pressure"] for r in data if r["pseudo_time"] > 1.0]
print("held footing pressure [Pa]:", held)
assert held and all(abs(p / 300.0 - 1) < 0.03 for p in held), "the held footing does not carry the surcharge q"
print("ok: held footing carries q")
PY
sed -e "s|set gravity               = 0|set gravity               = 9.81|" -e "s|$work/held|$work/heavy|" \
  "$work/held.prm" > "$work/heavy.prm"
"$meniscus" bvp "$work/heavy.prm" > "$work/heavy.log" 2>&1 || { cat "$work/heavy.log"; exit 1; }
/usr/bin/env python3 - "$work/heavy" <<'PY'
import csv, json, sys
rows = list(csv.reader(open(sys.argv[1] + "/history.csv")))
data = [dict(zip([h.split(" ")[0] for h in rows[0]], map(float, r))) for r in rows[1:]]
held = [r["footing_pressure"] for r in data if r["pseudo_time"] > 1.0]
results = json.load(open(sys.argv[1] + "/summary.json"))["results"]
imbalance, rho_b = results["initial_out_of_balance"], results["cells_bulk_density_kg_per_m3"]
print("heavy layer: rho_b", rho_b, "kg/m^3, initial out of balance", imbalance, ", held footing pressure [Pa]:", held)
assert 1000 < rho_b < 2600, "bulk density outside grain density x any solid fraction of a packing"
assert 0 <= imbalance < 0.1, "the geostatic state is not in equilibrium"
assert held and all(abs(p / 300.0 - 1) < 0.03 for p in held), "the held footing on a heavy layer does not carry q"
print("ok: heavy layer starts geostatic")
PY
sed -i "s|set density  = 0|set density  = 1600|" "$work/case.prm"
rc=0; out=$("$meniscus" bvp "$work/case.prm" 2>&1) || rc=$?
[ "$rc" = 2 ] && grep -q "density = 1600 kg/m^3 with material = dem and type = footing; allowed: 0" <<<"$out" \
  || { echo "FAIL: density > 0 not refused as bad input (exit $rc)"; echo "$out"; exit 1; }
echo "ok: density > 0 refused"
