#!/usr/bin/env bash
# summary.json's micromechanics (eq. 5 of the seed paper) against an independent evaluation
# from the run's own history: a wet cell of equal grains (s = 1 exactly, every bridge of the
# same volume, so kappa follows from eq. 3's coefficients at that one volume), relaxed at
# 300 Pa. z = 2 n_bridges / N, kappa = (pi/2) gamma (exp(B) + C) at v = V_b / R^3,
# c_th / tan(phi) = (3 / (2 pi)) kappa s phi z / <D>, and c_th = tan(phi) times it with the
# given macroscopic friction coefficient.
# Usage: rve_micromechanics.sh meniscus
set -eu
meniscus="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cat > "$work/case.prm" <<PRM
set output directory = $work/out
set number of stages = 1
set output interval = 100
set macroscopic friction coefficient = 0.48
subsection Material
  set normal stiffness = 1000
  set friction coefficient = 0.4
  set water content = 0.01
  set surface tension = 0.073
  set contact angle = 0
end
subsection Packing
  set number of grains = 100
  set minimum diameter = 0.0015
  set maximum diameter = 0.0015
  set target pressure = 300
end
subsection Stage 1
  set type = relax
  set local damping = 0.7
end
PRM
"$meniscus" rve "$work/case.prm" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
/usr/bin/python3 - "$work/out" <<'PY'
import csv, json, math, sys
d = sys.argv[1]
m = json.load(open(d + "/summary.json"))["results"]["micromechanics"]
last = list(csv.DictReader(open(d + "/history.csv")))[-1]
n, R, gamma, theta = 100, 0.75e-3, 0.073, 0.0
nb = float(last["n_bridges [-]"])
assert nb > 0, "no bridge"
Vb = float(last["water_in_bridges [m3]"]) / nb
v = Vb / R**3
lv = math.log(v)
B = (-0.148 * lv - 0.96) * theta**2 - 0.0082 * lv + 0.48
C = 0.0018 * lv + 0.078
kappa = math.pi / 2 * gamma * (math.exp(B) + C)
z = 2 * nb / n
phi = float(last["solid_fraction [-]"])
c_over = 3 / (2 * math.pi) * kappa * 1.0 * phi * z / (2 * R)
checks = [("liquid_bonds_per_grain_z", z), ("D_mean_m", 2 * R), ("s_polydispersity", 1.0),
          ("solid_fraction", phi), ("kappa_N_per_m", kappa), ("c_th_over_tan_phi_Pa", c_over),
          ("tan_phi", 0.48), ("c_th_Pa", 0.48 * c_over)]
for key, expected in checks:
    got = m[key]
    print("%-26s %.10g (independent: %.10g)" % (key, got, expected))
    # history.csv prints 10 significant digits; everything else is exact arithmetic
    assert abs(got - expected) <= 1e-8 * abs(expected), key
PY
echo "ok: micromechanics"
