#!/usr/bin/env bash
# The Rankine estimate of the DEM vertical cuts (examples/bvp/vertical_cut_dem_{dry,wet}.prm) from
# the cells' own strength. The cells' active pressure sigma_a(sigma_v) is measured on the cut's own
# stress path: each cell of the examples (same grains, laws, packings, preparation at 300 Pa) is
# brought to the isotropic p = sigma_v as the bvp does it (wetted there, in the same stage), then
# stretched laterally in plane strain at constant sigma_v until the lateral stress sigma_h stops
# falling; sigma_a is its minimum (negative: tension, which wet cells carry). Over
# sigma_v = 30 ... 750 Pa, 2 packings, dry and w = 1 %.
# Rankine (active state over the whole height, tension allowed, surcharge q, weight gamma = f
# rho_b g): the cut needs no face support while the mean of sigma_a over sigma_v in [q, q + gamma
# H] is <= 0. Dry: the excavation stops when the support fraction left equals mean(sigma_a) /
# mean(p). Wet: the critical gravity factor f_c solves mean(sigma_a) = 0. Also a straight-line
# fit sigma_a = Ka sigma_v - 2 c sqrt(Ka) (c and phi of the cells) and its closed form
# f_c = (4 c sqrt(Kp) - 2 q) / (rho_b g H).
# Usage: scripts/vertical_cut_rankine.sh [meniscus]   (about 1 minute on one core)
# Writes results/vertical_cut_rankine/rankine.json and prints the comparison with the bvp runs'
# summary.json files if they exist.
set -euo pipefail
cd "$(dirname "$0")/.."
meniscus="${1:-build/bin/meniscus}"
out=results/vertical_cut_rankine
mkdir -p "$out"
for w in 0 0.01; do
  for p in 30 100 250 500 750; do
    for seed in 1 2; do
      name="w${w}_p${p}_s${seed}"
      first=water; [ "$w" = 0 ] && first=relax
      isotropic=$(for c in xx yy zz; do printf '  set control %s = stress\n  set stress %s = %s\n' $c $c "$p"; done)
      cat > "$out/$name.prm" <<PRM
set output directory = $out/$name
set number of stages = 3
set progress = false
set save final cell = false
subsection Material
  set normal stiffness = 1000
  set friction coefficient = 0.4
end
subsection Packing
  set number of grains = 150
  set minimum diameter = 0.0008
  set maximum diameter = 0.0025
  set target pressure = 300
  set seed = $seed
end
subsection Stage 1
  set label = to the geostatic pressure
  set type = $first
  set water content = $w
$isotropic
end
subsection Stage 2
  set label = settle
  set type = relax
$isotropic
end
subsection Stage 3
  set label = active: lateral stretch at constant vertical stress
  set type = load
  set velocity gradient = 0.2,0,0, 0,0,0, 0,0,0
  set control yy = stress
  set stress yy = $p
  set strain amount = 0.03
end
PRM
      "$meniscus" rve "$out/$name.prm" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
    done
  done
done
/usr/bin/python3 - "$out" <<'PY'
import csv, glob, json, math, os, sys
import numpy as np
out = sys.argv[1]
q, H = 20.0, 0.03  # the examples' surcharge [Pa] and height [m]
runs = {}
for f in sorted(glob.glob(f"{out}/w*_p*_s*/history.csv")):
    w, p, _ = os.path.basename(os.path.dirname(f)).split("_")
    rows = [r for r in csv.DictReader(open(f)) if r["stage [-]"] == "3"]
    sigma_h = min(-float(r["stress_xx [Pa]"]) for r in rows)          # compression positive
    sigma_v = np.mean([-float(r["stress_yy [Pa]"]) for r in rows])
    runs.setdefault(float(w[1:]), {}).setdefault(float(p[1:]), []).append((sigma_v, sigma_h))
bvp = {}
for name in ("dry", "wet"):
    path = f"results/bvp/vertical_cut_dem_{name}/summary.json"
    if os.path.exists(path):
        bvp[name] = json.load(open(path))["results"]
# rho_b as the bvp computes it: grain density (2600 kg/m^3) x solid fraction of the packings
# as prepared at 300 Pa (the end of stage 0, the preparation, of one run per packing)
fractions = []
for seed in (1, 2):
    rows = [r for r in csv.DictReader(open(f"{out}/w0_p30_s{seed}/history.csv")) if r["stage [-]"] == "0"]
    fractions.append(float(rows[-1]["solid_fraction [-]"]))
rho_b = 2600.0 * float(np.mean(fractions))
for r in bvp.values():
    assert abs(r["cells_bulk_density_kg_per_m3"] / rho_b - 1) < 1e-6, "the bvp's cells are not these"
gamma_H = rho_b * 9.81 * H
report = {"surcharge_Pa": q, "height_m": H, "bulk_density_kg_per_m3": rho_b, "by_water_content": []}
for w, by_p in sorted(runs.items()):
    sv = np.array([np.mean([a for a, _ in by_p[p]]) for p in sorted(by_p)])
    sa = np.array([np.mean([b for _, b in by_p[p]]) for p in sorted(by_p)])
    def sigma_a(s):  # piecewise linear, extrapolated linearly at both ends
        k = 0 if s < sv[0] else len(sv) - 2 if s > sv[-1] else min(np.searchsorted(sv, s) - 1, len(sv) - 2)
        k = max(k, 0)
        return sa[k] + (sa[k + 1] - sa[k]) / (sv[k + 1] - sv[k]) * (s - sv[k])
    def mean_active(f):
        s = np.linspace(q, q + f * gamma_H, 2001)
        v = np.array([sigma_a(x) for x in s])
        return float(np.sum((v[1:] + v[:-1]) / 2 * np.diff(s)) / (s[-1] - s[0]))
    support = mean_active(1.0) / (q + gamma_H / 2)
    f_c = None
    fs = np.linspace(0.05, 4.0, 400)
    m = [mean_active(f) for f in fs]
    for a, b, x, y in zip(fs, fs[1:], m, m[1:]):
        if x <= 0 < y:
            f_c = float(a + (b - a) * (-x) / (y - x))
            break
    Ka, b = np.polyfit(sv, sa, 1)
    c = -b / (2 * math.sqrt(Ka))
    phi = math.degrees(math.asin((1 - Ka) / (1 + Ka)))
    entry = {"w": w, "sigma_v_Pa": sv.round(1).tolist(), "sigma_a_Pa": sa.round(1).tolist(),
             "fit_Ka": Ka, "fit_phi_deg": phi, "fit_c_Pa": c,
             "face_support_at_collapse": support, "excavated_fraction_at_collapse": min(1.0, 1 - support),
             "critical_gravity_factor": f_c,
             "critical_gravity_factor_from_fit": (4 * max(c, 0) / math.sqrt(Ka) - 2 * q) / gamma_H}
    report["by_water_content"].append(entry)
    print(f"w = {w:g}: sigma_a [Pa] at sigma_v [Pa]", list(zip(entry["sigma_v_Pa"], entry["sigma_a_Pa"])))
    print(f"  fit: Ka = {Ka:.3f} (phi = {phi:.1f} deg), c = {c:.1f} Pa")
    if support > 0:
        print(f"  Rankine: the excavation stops at an excavated fraction {1 - support:.3f}")
    else:
        print(f"  Rankine: stands at the real weight; critical gravity factor {f_c:.3f} "
              f"(straight-line fit: {entry['critical_gravity_factor_from_fit']:.3f})")
    r = bvp.get("dry" if w == 0 else "wet")
    if r:
        if support > 0:
            print(f"  bvp: last equilibrium at an excavated fraction {r['excavated_fraction']:g}")
        else:
            print(f"  bvp: last equilibrium at a gravity factor {r['last_converged_gravity_factor']:g}"
                  f" ({100 * (r['last_converged_gravity_factor'] / f_c - 1):+.1f} %)")
        entry["bvp"] = {k: r[k] for k in ("excavated_fraction", "last_converged_gravity_factor", "final_pseudo_time")}
tmp = f"{out}/rankine.json.tmp"
json.dump(report, open(tmp, "w"), indent=2)
os.replace(tmp, f"{out}/rankine.json")
print(f"wrote {out}/rankine.json")
PY
