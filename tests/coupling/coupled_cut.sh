#!/usr/bin/env bash
# A vertical cut in DEM cells (issue 6: "a vertical cut that stands wet and collapses dry"). The
# cells start in the geostatic state of the uncut ground, p(y) = q + rho_b g (H - y), held on the
# face x = 0 by the support of the soil to be excavated; s in [0, 1] removes that support at the
# real weight. What must hold:
#  - the geostatic state is in equilibrium: out of balance by less than 10 % of the internal
#    force. A start that is not geostatic is out by the weight itself (order 1); the floor is the
#    relaxed cells' own stress scatter, which falls with their size: 3.1-3.4 % with these
#    80-grain cells, 0.6 % with 300 grains (normal stresses sit on p(y) to 1 %, and tightening
#    that to 0.3 % changes nothing: the scatter is in the shear stresses);
#  - dry cells collapse during the excavation, once the support has fallen to about the Rankine
#    active pressure Ka p: at an excavated fraction 1 - Ka, in [0.5, 0.9] for any friction angle
#    from 20 to 45 deg (Ka from 0.49 to 0.17) plus one load step;
#  - wet cells (w = 1 %, c ~ 100 Pa) stand at the real weight: Rankine needs no support once
#    2 c sqrt(Ka) / (q + gamma H / 2) > Ka, here by a factor of ~2 (about 4 cm of cut stands);
#  - a density > 0 (the weight is the cells' own) and a zero surcharge are refused.
# Usage: coupled_cut.sh meniscus
set -eu
meniscus="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
case_prm() { # $1 output directory, $2 water content, $3 load program, $4 maximum gravity factor
  cat <<PRM
set output directory = $1
subsection Problem
  set type                  = vertical-cut
  set finite element degree = 2
  set quadrature points     = 2
  set load program          = $3
end
subsection Vertical cut
  set height                 = 0.03
  set length                 = 0.06
  set cells high             = 2
  set cells long             = 4
  set refinements            = 0
  set surcharge              = 20
  set maximum gravity factor = $4
end
subsection Material
  set material = dem
  set density  = 0
end
subsection DEM cells
  set water content = $2
  set inertial number = 5e-3
  set maximum relax steps = 1000
  set relax stress tolerance = 3e-3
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
  set relative tolerance = 4e-2
  set absolute tolerance = 1e-6
  set maximum iterations = 12
end
subsection Load stepping
  set initial step = 0.1
  set maximum step = 0.1
  set minimum step = 0.05
end
subsection Output
  set vtu interval = 0
  set verbose      = false
end
PRM
}
run() { "$meniscus" bvp "$1" > "$1.log" 2>&1 || { cat "$1.log"; exit 1; }; }
case_prm "$work/dry" 0 "" 1 > "$work/dry.prm"; run "$work/dry.prm"
case_prm "$work/wet" 0.01 "" 1 > "$work/wet.prm"; run "$work/wet.prm"
/usr/bin/env python3 - "$work" <<'PY'
import csv, json, sys
def history(name):
    rows = list(csv.reader(open(f"{sys.argv[1]}/{name}/history.csv")))
    return [dict(zip([h.split(" ")[0] for h in rows[0]], map(float, r))) for r in rows[1:]]
dry, wet = history("dry"), history("wet")
face = "face_max_horizontal_displacement"
for name in ("dry", "wet"):
    imbalance = json.load(open(f"{sys.argv[1]}/{name}/summary.json"))["results"]["initial_out_of_balance"]
    print(f"{name}: initial state out of balance by {imbalance:.2e} of the internal force")
    assert 0 <= imbalance < 0.1, "the geostatic state is not in equilibrium"
print("dry: (excavated fraction, face displacement [m])", [(r["excavated_fraction"], r[face]) for r in dry])
print("wet: (excavated fraction, face displacement [m])", [(r["excavated_fraction"], r[face]) for r in wet])
collapse = dry[-1]["excavated_fraction"]
assert 0.5 <= collapse <= 0.9, f"dry cut: last equilibrium at an excavated fraction {collapse}, outside [0.5, 0.9]"
assert wet[-1]["excavated_fraction"] == 1.0 and wet[-1]["gravity_factor"] == 1.0, "the wet cut does not stand"
print(f"ok: dry collapses at an excavated fraction {collapse}, wet stands at its real weight")
PY
grep -q "reached the end of the load program" "$work/wet.prm.log" || { echo "FAIL: wet run did not complete"; exit 1; }
sed "s|set density  = 0|set density  = 1600|" "$work/dry.prm" > "$work/dense.prm"
rc=0; out=$("$meniscus" bvp "$work/dense.prm" 2>&1) || rc=$?
[ "$rc" = 2 ] && grep -q "density = 1600 kg/m^3 with material = dem and type = vertical-cut; allowed: 0" <<<"$out" \
  || { echo "FAIL: density > 0 not refused as bad input (exit $rc)"; echo "$out"; exit 1; }
sed "s|set surcharge              = 20|set surcharge              = 0|" "$work/dry.prm" > "$work/bare.prm"
rc=0; out=$("$meniscus" bvp "$work/bare.prm" 2>&1) || rc=$?
[ "$rc" = 2 ] && grep -q "surcharge = 0 Pa with material = dem; allowed: > 0" <<<"$out" \
  || { echo "FAIL: zero surcharge not refused as bad input (exit $rc)"; echo "$out"; exit 1; }
echo "ok: density > 0 and zero surcharge refused"
