#!/usr/bin/python3
"""Fits, figures and report of the seed_table1 campaign (run with Debian's /usr/bin/python3).

usage: plot_table1.py RUNS_DIR RESULTS_DIR [PREFIX] [--pool DIR[,DIR...]]

Reads RUNS_DIR/runs.json (written by bench_seed_table1) and the box runs' history.csv, fits the
Mohr-Coulomb yield locus tau = tan(phi) sigma_n + c per water content (least squares over the
three normal stresses; sigma_n the measured stress on the shear plane, compression positive),
and writes RESULTS_DIR/PREFIX.json, PREFIX_fig4.png, PREFIX_fig5a.png, PREFIX_fig5b.png and
PREFIX.md (PREFIX = seed_table1, or seed_table1_quick for the --quick campaign).

--pool adds the box runs of campaigns on other deposited samples (bench_seed_table1 --seed S):
every fit then runs over all samples' runs of a water content, and the report gives each
sample's own figures beside the pooled ones (their spread is the campaign's resolution).
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PAPER = {"D_mean_mm": 1.65, "s": 0.79, "z": 9.0, "phi": 0.6, "tan_phi": 0.48, "c_m_Pa": 120.0, "c_th_Pa": 118.0}
KEYS = [("D_mean_mm", "<D> (mm)"), ("s", "s = <D>^3/<D^3>"), ("z", "z (liquid bonds/grain)"),
        ("phi", "solid fraction"), ("tan_phi", "tan phi"), ("c_m_Pa", "c_m (Pa)"), ("c_th_Pa", "c_th eq. 5 (Pa)")]


def fit(runs):
    """Least-squares line tau = a sigma + c; returns (a, c, r2, n)."""
    s = np.array([r["sigma_n_Pa"] for r in runs])
    t = np.array([r["tau_Pa"] for r in runs])
    if len(s) < 2:
        return float("nan"), float("nan"), float("nan"), len(s)
    a, c = np.polyfit(s, t, 1)
    pred = a * s + c
    ss_res = float(np.sum((t - pred) ** 2))
    ss_tot = float(np.sum((t - t.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    return float(a), float(c), r2, len(s)


def by_w(runs):
    out = {}
    for r in runs:
        if "error" in r or r.get("nan_seen"):
            continue
        out.setdefault(r["w"], []).append(r)
    return dict(sorted(out.items()))


def table(groups, micro_key):
    """Table 1 'Simulations' column from the fits and the saturated (largest w) runs."""
    fits = {w: fit(rs) for w, rs in groups.items()}
    w_sat = max(groups)
    sat = groups[w_sat]
    tan_phi = float(np.mean([f[0] for f in fits.values()]))  # phi does not depend on w (paper)
    m = [r[micro_key] for r in sat]
    d = float(np.mean([x["D_mean_m"] for x in m]))
    s = float(np.mean([x["s"] for x in m]))
    z = float(np.mean([x["z"] for x in m]))
    phi = float(np.mean([x["solid_fraction"] for x in m]))
    kappa = float(np.mean([x["kappa_N_per_m"] for x in m]))
    c_th = 3.0 / (2.0 * math.pi) * tan_phi * kappa * s * phi * z / d
    # Eq. 5 counts every bond at its contact force; a bond stretched to a gap pulls with
    # f_c(gap) / f_c(0) of it (campaigns since 2026-12-22 record the mean share).
    share = float(np.mean([x["bond_force_fraction"] for x in m])) if all("bond_force_fraction" in x for x in m) else None
    return {"D_mean_mm": 1e3 * d, "s": s, "z": z, "phi": phi, "tan_phi": tan_phi, "c_m_Pa": fits[w_sat][1],
            "c_th_Pa": c_th, "kappa_N_per_m": kappa, "w_saturated": w_sat, "bond_force_fraction": share,
            "by_water_content": [{"w": w, "c_Pa": f[1], "tan_phi": f[0], "r2": f[2]} for w, f in fits.items()]}


def periodic_groups(runs):
    out = {}
    for r in runs:
        if "error" in r or r.get("nan_seen"):
            continue
        m = r["micro"]
        r = dict(r)
        r["sample"] = {"D_mean_m": m["D_mean_m"], "s": m["s_polydispersity"], "z": m["liquid_bonds_per_grain_z"],
                       "solid_fraction": m["solid_fraction"], "kappa_N_per_m": m["kappa_N_per_m"]}
        out.setdefault(r["w"], []).append(r)
    return dict(sorted(out.items()))


def read_history(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array([[float(x) for x in row] for row in rows[1:] if row])
    return {h: data[:, k] for k, h in enumerate(head)}


def window_trends(h, u_from):
    """Steadiness of a run over its residual window: least-squares slopes of the plate rise
    (dh/du, the dilation rate) and of tau (Pa per mm of travel). Both near zero at a steady
    (critical) state. A positive dh/du can mean that tau = F/S still pays for lifting the plate, or
    (at the lowest stress) that the cap rests on a heave at the pushing wall (see the discussion)."""
    u = h["displacement [m]"]
    m = u >= u_from
    if m.sum() < 3:
        return float("nan"), float("nan")
    dh = np.polyfit(u[m], h["plate rise [m]"][m], 1)[0]
    dt = np.polyfit(1e3 * u[m], h["shear stress [Pa]"][m], 1)[0]
    return float(dh), float(dt)


def load_runs(runs_dir):
    """runs.json of one campaign, its box runs tagged with the sample's seed and their
    history paths made absolute (several campaigns can then be pooled)."""
    with open(os.path.join(runs_dir, "runs.json")) as f:
        runs = json.load(f)
    for r in runs["box"]:
        r["sample_seed"] = runs.get("sample_seed", 1)
        if "history" in r:
            r["history"] = os.path.abspath(os.path.join(runs_dir, r["history"]))
    return runs


def main():
    args = sys.argv[1:]
    pool = []
    if "--pool" in args:
        k = args.index("--pool")
        if k + 1 >= len(args):
            sys.exit("plot_table1.py: --pool needs a comma-separated list of campaign directories")
        pool = [d for d in args[k + 1].split(",") if d]
        del args[k:k + 2]
    if len(args) < 2:
        sys.exit(__doc__)
    runs_dir, res_dir = args[0], args[1]
    pre = args[2] if len(args) > 2 else "seed_table1"
    os.makedirs(res_dir, exist_ok=True)
    runs = load_runs(runs_dir)
    samples, seeds = [runs], [runs.get("sample_seed", 1)]
    for d in pool:
        other = load_runs(d)
        if other.get("sample_seed", 1) in seeds:
            sys.exit("plot_table1.py: %s is a campaign on sample seed %d, which is already in the pool %s" %
                     (d, other.get("sample_seed", 1), seeds))
        samples.append(other)
        seeds.append(other.get("sample_seed", 1))
        runs["box"] = runs["box"] + other["box"]
    box = by_w(runs["box"])
    tab = table(box, "sample")
    tab_zone = table(box, "shear_zone")
    per = periodic_groups(runs.get("periodic", [])) if runs.get("periodic") else {}
    tab_per = table(per, "sample") if len(per) >= 1 else None

    result = {k: tab[k] for k, _ in KEYS}
    # Cohesion per w with the slope fixed to the mean tan phi of the five fits (phi independent of
    # w): the least-squares intercept once the slope is fixed.
    c_common = {w: float(np.mean([r["tau_Pa"] - tab["tan_phi"] * r["sigma_n_Pa"] for r in rs])) for w, rs in box.items()}
    result["by_water_content"] = tab["by_water_content"]
    result["kappa_N_per_m"] = tab["kappa_N_per_m"]
    result["w_saturated"] = tab["w_saturated"]
    result["shear_zone"] = {k: tab_zone[k] for k, _ in KEYS}
    result["shear_zone"]["kappa_N_per_m"] = tab_zone["kappa_N_per_m"]
    result["paper"] = PAPER
    result["mode"] = runs["mode"]
    result["n_grains"] = runs["n_grains_box"]
    result["wall_time_s"] = {"preparation": runs["preparation_wall_s"], "box_campaign": runs["box_campaign_wall_s"],
                             "periodic_campaign": runs["periodic_campaign_wall_s"],
                             "total": float(sum(x["total_wall_s"] for x in samples)),
                             "one_box_run_mean": float(np.mean([r["wall_s"] for r in runs["box"] if "wall_s" in r]))}
    if tab_per:
        result["periodic"] = {k: tab_per[k] for k, _ in KEYS}
        result["periodic"]["kappa_N_per_m"] = tab_per["kappa_N_per_m"]
        result["periodic"]["by_water_content"] = tab_per["by_water_content"]
    result["stress_convention"] = "tau, sigma_n, c compression/resistance positive (soil mechanics)"
    if len(samples) > 1:
        result["sample_seeds"] = seeds
        result["by_sample"] = []
        for seed in seeds:
            t = table(by_w([r for r in runs["box"] if r["sample_seed"] == seed]), "sample")
            result["by_sample"].append({"sample_seed": seed, **{k: t[k] for k, _ in KEYS}})
        result["wall_time_s"]["box_campaign_per_sample"] = [x["box_campaign_wall_s"] for x in samples]
    tmp = os.path.join(res_dir, "." + pre + ".json.tmp")
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1)
    os.replace(tmp, os.path.join(res_dir, pre + ".json"))

    # Fig. 4 analogue: tau and plate rise against displacement at sigma_n = 300 Pa, w = 0 and 1 %.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    for r in runs["box"]:
        if r.get("sigma_target_Pa") == 300 and r.get("w") in (0.0, 0.01) and "history" in r:
            h = read_history(os.path.join(runs_dir, r["history"]))
            lab = "w = %g %%" % (100 * r["w"]) + (", sample %d" % r["sample_seed"] if len(samples) > 1 else "")
            ax1.plot(1e3 * h["displacement [m]"], h["shear stress [Pa]"], lw=0.8, label=lab)
            ax2.plot(1e3 * h["displacement [m]"], 1e3 * h["plate rise [m]"], lw=0.8, label=lab)
    ax1.set_ylabel("tau = F/S (Pa)")
    ax2.set_ylabel("plate rise (mm)")
    ax2.set_xlabel("horizontal displacement (mm)")
    ax1.set_title("shear box, sigma_n = 300 Pa (%s, %d grains)" % (runs["mode"], runs["n_grains_box"]))
    ax1.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(res_dir, pre + "_fig4.png"), dpi=120)
    plt.close(fig)

    # Fig. 5a: yield loci.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for w, rs in box.items():
        s = np.array([r["sigma_n_Pa"] for r in rs])
        t = np.array([r["tau_Pa"] for r in rs])
        e = np.array([r["tau_std_Pa"] for r in rs])
        a, c, r2, _ = fit(rs)
        line = ax.errorbar(s, t, yerr=e, fmt="o", capsize=2, label="w = %g %%: tan phi %.2f, c %.0f Pa" % (100 * w, a, c))
        xs = np.linspace(0, 1.1 * s.max(), 10)
        ax.plot(xs, a * xs + c, "-", color=line[0].get_color(), lw=0.8)
    ax.set_xlabel("sigma_n (Pa)")
    ax.set_ylabel("residual tau (Pa)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    ax.set_title("yield loci, shear box")
    fig.tight_layout()
    fig.savefig(os.path.join(res_dir, pre + "_fig5a.png"), dpi=120)
    plt.close(fig)

    # Fig. 5b: cohesion against water content.
    fig, ax = plt.subplots(figsize=(6, 4))
    ws = [x["w"] for x in tab["by_water_content"]]
    cs = [x["c_Pa"] for x in tab["by_water_content"]]
    ax.plot([100 * w for w in ws], cs, "o-", label="shear box, own slope per w")
    # One slope for all w (the paper finds phi independent of w): the intercept per w then
    # rests on the 15 runs' slope, not on a 3-point fit whose slope scatters by +-0.04.
    common = [c_common[w] for w in ws]
    ax.plot([100 * w for w in ws], common, "^-", label="shear box, common tan phi = %.3f" % tab["tan_phi"])
    if tab_per:
        ax.plot([100 * x["w"] for x in tab_per["by_water_content"]], [x["c_Pa"] for x in tab_per["by_water_content"]],
                "s--", label="periodic cell")
    ax.axhline(PAPER["c_m_Pa"], color="gray", ls=":", label="paper c_m = 120 Pa")
    ax.set_xlabel("water content w (%)")
    ax.set_ylabel("Coulomb cohesion c (Pa)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(res_dir, pre + "_fig5b.png"), dpi=120)
    plt.close(fig)

    # Report.
    def rel(a, b):
        return "%+.0f %%" % (100.0 * (a - b) / b) if b else "-"

    lines = ["# seed_table1: Table 1 'Simulations' column, Fig. 4 and Fig. 5 of the seed paper", "",
             "Mode: **%s** (%d grains in the box, %.1f x %.1f mm, y periodic; travel %.1f mm; residual window %s; "
             "water rule: %s). Generated by `benchmarks/seed_table1/plot_table1.py` from `runs.json`." %
             (runs["mode"], runs["n_grains_box"], 1e3 * runs["box_length_m"], 1e3 * runs["box_width_m"],
              1e3 * runs["travel_m"],
              ("u in [%.1f, %.1f] mm" % (1e3 * runs["residual_from"] * runs["travel_m"], 1e3 * runs["travel_m"])
               if "residual_from" in runs else runs["residual_window"]), runs.get("water_rule", "free water")), "",
             "Stresses: soil mechanics, compression positive; sigma_n is the stress on the shear plane "
             "(plate dead weight + grains above the plane, over S).", "",
             "## Table 1, Simulations column", "",
             "| quantity | paper | shear box (sample) | rel. diff. | shear box (shear zone) |" +
             (" periodic cell |" if tab_per else ""),
             "|---|---|---|---|---|" + ("---|" if tab_per else "")]
    for k, name in KEYS:
        row = "| %s | %.3g | %.3g | %s | %.3g |" % (name, PAPER[k], tab[k], rel(tab[k], PAPER[k]), tab_zone[k])
        if tab_per:
            row += " %.3g |" % tab_per[k]
        lines.append(row)
    # kappa is not in Table 1: 0.200 N/m is the value that reproduces its c_th row from its own
    # other rows (physics-notes section 4)
    row = "| kappa (N/m) | 0.200 (from c_th) | %.4f | %s | %.4f |" % (
        tab["kappa_N_per_m"], rel(tab["kappa_N_per_m"], 0.2), tab_zone["kappa_N_per_m"])
    if tab_per:
        row += " %.4f |" % tab_per["kappa_N_per_m"]
    lines.append(row)
    if tab["bond_force_fraction"] is not None and tab_zone["bond_force_fraction"] is not None:
        # Not in Table 1: eq. 5 with each bond at the force it pulls with (see the discussion).
        result["c_th_bonds_at_their_force_Pa"] = tab["c_th_Pa"] * tab["bond_force_fraction"]
        lines.append("| c_th, bonds at their force (Pa) | - | %.3g | - | %.3g |" % (
            tab["c_th_Pa"] * tab["bond_force_fraction"], tab_zone["c_th_Pa"] * tab_zone["bond_force_fraction"]) +
            (" - |" if tab_per else ""))
    lines += ["", "z, phi, kappa are the means over the runs at the largest water content (w = %g %%), "
              "at the end of shearing; tan phi is the mean of the five fits (the paper finds phi independent "
              "of w); c_m is the cohesion at the largest w; c_th = (3/(2 pi)) tan(phi) kappa s phi z / <D> "
              "(eq. 5) with kappa = %.4f N/m. c_th / c_m = %.2f (target within 15 %%)." %
              (100 * tab["w_saturated"], tab["kappa_N_per_m"], tab["c_th_Pa"] / tab["c_m_Pa"] if tab["c_m_Pa"] else float("nan")),
              ""]
    if len(samples) > 1:
        lines += ["## Per sample", "",
                  "The box runs of %d deposited samples (seeds %s), pooled above: each fit runs over every "
                  "sample's runs of its water content. Each sample's own figures:" %
                  (len(samples), ", ".join(str(x) for x in seeds)), "",
                  "| sample seed | tan phi | c_m (Pa) | c_th (Pa) | c_th / c_m | z |", "|---|---|---|---|---|---|"]
        for x in result["by_sample"]:
            lines.append("| %d | %.3f | %.1f | %.1f | %.2f | %.2f |" % (x["sample_seed"], x["tan_phi"], x["c_m_Pa"],
                         x["c_th_Pa"], x["c_th_Pa"] / x["c_m_Pa"] if x["c_m_Pa"] else float("nan"), x["z"]))
        lines.append("| pooled | %.3f | %.1f | %.1f | %.2f | %.2f |" % (tab["tan_phi"], tab["c_m_Pa"], tab["c_th_Pa"],
                     tab["c_th_Pa"] / tab["c_m_Pa"] if tab["c_m_Pa"] else float("nan"), tab["z"]))
        lines.append("")
    lines += ["## Yield loci per water content", "", "| w | c (Pa) | tan phi | R^2 | c at common tan phi (Pa) |" +
              (" c periodic (Pa) | tan phi periodic |" if tab_per else ""), "|---|---|---|---|---|" + ("---|---|" if tab_per else "")]
    per_by_w = {x["w"]: x for x in tab_per["by_water_content"]} if tab_per else {}
    result["c_at_common_tan_phi_Pa"] = [{"w": w, "c_Pa": c} for w, c in c_common.items()]
    for x in tab["by_water_content"]:
        row = "| %g %% | %.1f | %.3f | %.3f | %.1f |" % (100 * x["w"], x["c_Pa"], x["tan_phi"], x["r2"], c_common[x["w"]])
        if tab_per:
            p = per_by_w.get(x["w"])
            row += (" %.1f | %.3f |" % (p["c_Pa"], p["tan_phi"])) if p else " - | - |"
        lines.append(row)
    u_from = runs.get("residual_from", 0.5) * runs["travel_m"]
    lines += ["", "## Runs", "",
              "dh/du and dtau/du: slopes of the plate rise and of tau over the residual window (steady state: both near 0).", "",
              "| sample | w | sigma_n (Pa) | tau (Pa) | std (Pa) | tau lower half (Pa) | peak (Pa) | plate rise (mm) | dh/du | dtau/du (Pa/mm) | z | z zone | I | wall (s) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs["box"]:
        if "error" in r:
            lines.append("| %d | %g %% | %g | FAILED: %s |" % (r["sample_seed"], 100 * r["w"], r["sigma_target_Pa"], r["error"]))
            continue
        dh, dt = window_trends(read_history(os.path.join(runs_dir, r["history"])), u_from)
        r["window_dilation_rate"], r["window_tau_slope_Pa_per_mm"] = dh, dt
        lines.append("| %d | %g %% | %.0f | %.1f | %.1f | %.1f | %.1f | %.3f | %+.3f | %+.1f | %.2f | %.2f | %.1e | %.0f |" %
                     (r["sample_seed"], 100 * r["w"], r["sigma_n_Pa"], r["tau_Pa"], r["tau_std_Pa"], r["tau_lower_Pa"], r["tau_peak_Pa"],
                      1e3 * r["plate_rise_m"], dh, dt, r["sample"]["z"], r["shear_zone"]["z"], r["inertial_number"],
                      r["wall_s"]))
        result.setdefault("runs_steadiness", []).append(
            {"w": r["w"], "sigma_n_Pa": r["sigma_n_Pa"], "dilation_rate": dh, "tau_slope_Pa_per_mm": dt})
    wt = result["wall_time_s"]
    lines += ["", "## Wall time (2 runs at a time on the 2-core machine, shared)", "",
              "- preparation of the sample: %.0f s" % wt["preparation"] +
              ("; of the others: %s s" % ", ".join("%.0f" % x["preparation_wall_s"] for x in samples[1:])
               if len(samples) > 1 else ""),
              "- one box run (mean): %.0f s" % wt["one_box_run_mean"],
              "- 15 box runs: %.0f s" % wt["box_campaign"] +
              ("; on the other samples: %s s" % ", ".join("%.0f" % x for x in wt["box_campaign_per_sample"][1:])
               if len(samples) > 1 else ""),
              "- 15 periodic-cell runs (%d grains): %.0f s" % (runs["n_grains_periodic"], wt["periodic_campaign"]),
              "- total: %.0f s" % wt["total"] + (" (%d campaigns, one after the other)" % len(samples)
                                                   if len(samples) > 1 else ""), "",
              "Figures: `%s_fig4.png` (tau and plate rise vs displacement, 300 Pa, w = 0 and 1 %%), "
              "`%s_fig5a.png` (yield loci), `%s_fig5b.png` (c vs w)." % (pre, pre, pre), ""]
    tmp = os.path.join(res_dir, "." + pre + ".json.tmp")
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1)
    os.replace(tmp, os.path.join(res_dir, pre + ".json"))
    disc = os.path.join(os.path.dirname(os.path.abspath(__file__)), "discussion.md")
    if os.path.exists(disc):
        with open(disc) as f:
            lines += [f.read()]
    tmp = os.path.join(res_dir, "." + pre + ".md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(res_dir, pre + ".md"))
    print("\n".join(lines[8:8 + len(KEYS) + 2]))


if __name__ == "__main__":
    main()
