#!/usr/bin/env bash
# meniscus shear-box end to end: examples/shear_box/quick.prm with 400 grains in a box of
# 12 mm (its solid fraction and grains, a quarter of its area) and 1 mm of travel, wet at
# w = 1 %. Checks what the command writes (doc/formats.md): history.csv with its documented
# columns, finite shear stresses, a travel that reaches 1 mm; summary.json with the residual
# shear stress, the sample and shear-zone micromechanics (kappa within the 0.198-0.207 N/m
# that physics-notes gives for theta = 0 over the pendular volumes) and the water record.
# Usage: shear_box_run.sh meniscus example.prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed -e "s|^set output directory = .*|set output directory = $work/out|" -e 's/^set progress *= true/set progress = false/' \
    -e 's/number of grains     = 1500/number of grains = 400/' -e 's/box length           = 0.0234/box length = 0.012/' \
    -e 's/box width            = 0.0234/box width = 0.012/' -e 's/travel               = 0.0025/travel = 0.001/' "$prm" > "$work/case.prm"
grep -q "number of grains = 400" "$work/case.prm" && grep -q "travel = 0.001" "$work/case.prm" || { echo "FAIL: the example changed, this test's edits no longer apply"; exit 1; }
"$meniscus" shear-box "$work/case.prm" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
cat "$work/log"
/usr/bin/python3 - "$work/out" <<'PY'
import csv, json, math, sys
d = sys.argv[1]
rows = list(csv.reader(open(d + "/history.csv")))
head = rows[0]
want = ["time [s]", "displacement [m]", "shear stress [Pa]", "shear stress lower [Pa]", "normal stress [Pa]",
        "normal stress on plane [Pa]", "plate rise [m]", "liquid bonds per grain [-]", "coordination [-]",
        "unbalanced force ratio [-]", "water in bridges [m^3]"]
assert head == want, "history.csv columns %s" % head
data = [[float(x) for x in r] for r in rows[1:] if r]
assert len(data) > 10, "only %d rows" % len(data)
assert all(math.isfinite(x) for r in data for x in r), "a non-finite value in history.csv"
assert abs(data[-1][1] - 1e-3) < 1e-5, "travel %g m, asked 1e-3" % data[-1][1]
r = json.load(open(d + "/summary.json"))["results"]
tau = r["residual_shear_stress_Pa"]
print("residual tau %.1f Pa at sigma_n %.1f Pa, zone z %.2f, kappa %.4f N/m" %
      (tau, r["normal_stress_on_plane_Pa"], r["shear_zone"]["liquid_bonds_per_grain_z"], r["shear_zone"]["kappa_N_per_m"]))
assert math.isfinite(tau) and tau > 0
for part in ("sample", "shear_zone", "sample_at_wetting"):
    m = r[part]
    assert m["n_grains"] > 0 and m["liquid_bonds_per_grain_z"] > 0, part
    assert 0.198 <= m["kappa_N_per_m"] <= 0.207, "%s kappa %g" % (part, m["kappa_N_per_m"])
# At wetting every bond is a contact (the paper's rule), so it pulls with its full contact force;
# after shearing some bonds are stretched: a share below 1, the force share below the contact share's
# bound (a stretched bond pulls with less than f_c(0)).
a = r["sample_at_wetting"]
assert abs(a["bonds_in_contact"] - 1) < 1e-12 and abs(a["bond_force_fraction"] - 1) < 1e-12, a
e = r["sample"]
assert 0 < e["bonds_in_contact"] < 1 and e["bonds_in_contact"] <= e["bond_force_fraction"] < 1, e
assert r["sample"]["n_grains"] == 400
w = r["water"]
# the example's water rule is 'redistribute': the free water is zero after each redistribution
# and may be slightly negative (new bridges' overdraft) between two (doc/dem.md, Water)
assert w["bridges_formed"] > 0 and w["total_m3"] > 0 and w["free_m3"] <= w["total_m3"]
print("ok")
PY
