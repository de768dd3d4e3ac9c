#!/usr/bin/python3
"""Speed against error of the DEM fidelity knobs on the DEM vertical cuts
(examples/bvp/vertical_cut_dem_wet.prm and, with --dry, vertical_cut_dem_dry.prm: 72 cells of
150 grains). Their cells have the DEM footing's settings (inertial number 5e-3, relaxation to
3e-3 of p), measured on the footing by footing.py; this study measures them on the quantity the
cuts are for, their collapse.

The load parameter s is the excavated fraction on [0, 1] (the face's support removed at the real
weight), then the gravity factor (s > 1). The collapse load s_c is the last s at which Newton
converged: the wet cut stands and collapses at a raised gravity (s_c ~ 1.5), the dry cut does
not stand (s_c ~ 0.75). Newton halves its load step down to the example's minimum (0.0125)
before it gives up, so s_c is resolved to that step, about 1 % of the wet s_c and 2 % of the dry.

Reference and knobs as in footing.py: inertial number 1.25e-3 and relaxation to 1e-3 of p, the
example's other settings; each knob changed alone from the example's default, on the same
packings; the noise floor is the default on another packing library (seed 11). Errors: of s_c,
relative to the reference's (error, the Pareto axis); and the relative L2 of the face's largest
horizontal displacement against s over 100 points of the common range of s, over the
reference's largest displacement (face_error).

Usage: vertical_cut.py MENISCUS OUTDIR [--jobs N] [--work DIR] [--dry]   (two runs at a time)
Writes OUTDIR/speed_vs_error_vertical_cut_wet.json, .md and .png (_dry with --dry).
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from footing import CASES as FOOTING_CASES, FOOTING_SETTINGS, knob  # noqa: E402
from multiscale import command_line, run_cases, run_meniscus  # noqa: E402
from report import curve_errors, curves_panel, fronts_with_floor, pareto_panel, publish, write_png, write_atomic  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MINIMUM_STEP = 0.0125  # the examples' 'minimum step': the resolution of s_c
# the footing study's rows that this study runs (its most expensive one, the reference, takes
# 43 min here): the reference, the default, one coarser notch of each knob and the noise floor
CASES = {name: FOOTING_CASES[name] for name in ("reference", "default", "inertial_number_1e-2",
                                                "relax_stress_tolerance_1e-2", "update_time_step_factor_0.3",
                                                "noise_floor")}
# the DEM footing's settings since 44328af (footing_dem_dry.prm) on the cuts, whose own are the
# footing's until then, and the one of them that halves the Newton iterations, alone
CUT_CASES = {**CASES, "combined_footing_settings": ("combined", "the footing's settings", FOOTING_SETTINGS),
             "tangent_secant": knob("tangent", "secant", "tangent")}


def one(meniscus, work, name, overrides, base):
    summary, rows = run_meniscus(meniscus, work, name, overrides, base)
    res = summary["results"]
    # s = excavated fraction + gravity factor - 1 (one of the two is at its end of [0, 1], 1)
    curve = [(float(r["excavated_fraction [-]"]) + float(r["gravity_factor [-]"]) - 1.0,
              float(r["face_max_horizontal_displacement [m]"])) for r in rows]
    s_c = res["excavated_fraction"] + res["last_converged_gravity_factor"] - 1.0
    return {"wall_s": summary["wall_time_s"], "curve": curve, "collapse_load": s_c,
            "stop_reason": res.get("stop_reason", ""), "newton_iterations": res["newton_iterations"],
            "cell_updates": res["dem_costs"]["cell_updates"]}


def main():
    meniscus, outdir, jobs, work = command_line("vertical_cut")
    dry = "--dry" in sys.argv
    variant = "dry" if dry else "wet"
    base = "examples/bvp/vertical_cut_dem_%s.prm" % variant
    t0 = time.time()
    # the reference first: it is the longest run
    done = run_cases(jobs, one, *[(n, meniscus, work, variant + "_" + n, c[2], base) for n, c in CUT_CASES.items()])
    ref = done["reference"]
    results = []
    for name, (knob_, value, _) in CUT_CASES.items():
        r = done[name]
        face_l2, _, _ = curve_errors(r["curve"], ref["curve"])
        results.append({"name": name, "knob": knob_, "value": value, "wall_s": r["wall_s"],
                        "error": abs(r["collapse_load"] - ref["collapse_load"]) / ref["collapse_load"],
                        "collapse_load": r["collapse_load"], "face_error": face_l2, "stop_reason": r["stop_reason"],
                        "newton_iterations": r["newton_iterations"], "cell_updates": r["cell_updates"],
                        "curve": r["curve"]})
    data = {"problem": "vertical cut 3 cm high on %s DEM cells, %s (72 cells of 150 grains)" % (
                "wet (w = 1 %)" if not dry else "dry", base), "variant": variant,
            "reference": "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's "
                         "other settings",
            "error_definition": "|s_c - s_c,ref| / s_c,ref (error), s_c the last load at which Newton converged (s: "
                                "excavated fraction on [0, 1], then the gravity factor), resolved to the minimum load "
                                "step %g; face_error: relative L2 of the face's largest horizontal displacement "
                                "against s over 100 points of the common range, over the reference's largest "
                                "displacement" % MINIMUM_STEP,
            "resolution": MINIMUM_STEP / ref["collapse_load"], "jobs": jobs,
            "sum_of_run_wall_s": sum(r["wall_s"] for r in results), "results": results}
    publish(data, outdir, "speed_vs_error_vertical_cut_" + variant, report, t0)


def report(data, outdir):
    stem = "speed_vs_error_vertical_cut_" + data["variant"]
    rows = data["results"]
    by = {r["name"]: r for r in rows}
    sweep = [r for r in rows if r["name"] not in ("reference", "noise_floor")]
    # an s_c equal to the reference's is an error of zero: drawn at a tenth of the resolution
    tiny = 0.1 * data["resolution"]
    floor = max(by["noise_floor"]["error"], data["resolution"])
    front, resolved = fronts_with_floor(sweep, "error", floor, tiny)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4))
    pareto_panel(ax, sweep, [r for r in sweep if r["name"] in front], floor, "noise floor or resolution",
                 "relative error of the collapse load s_c [-]",
                 "%s DEM vertical cut: each knob from the default" % data["variant"], tiny)
    curves_panel(bx, rows, {"reference", "default", "noise_floor"} | front,
                 lambda r: ([s for s, _ in r["curve"]], [1e3 * u for _, u in r["curve"]]),
                 lambda r: "%s (s_c %.4g)" % (r["name"], r["collapse_load"]))
    bx.set_xlabel("load s: excavated fraction, then gravity factor [-]")
    bx.set_ylabel("largest horizontal face displacement [mm]")
    bx.set_yscale("log")
    bx.legend(fontsize=7)
    write_png(fig, os.path.join(outdir, stem + ".png"))
    md = ["# Speed against error: the DEM fidelity of the %s DEM vertical cut" % data["variant"], "",
          data["problem"] + ". Reference: " + data["reference"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, %d runs side by side "
          "(`benchmarks/run.sh speed_vs_error_vertical_cut%s`; the runs add up to %.0f s)." % (
              data["jobs"], " --dry" if data["variant"] == "dry" else "", data["sum_of_run_wall_s"]), "",
          "Reference: s_c = %.4g in %.0f s. Default (inertial number 5e-3, relaxation 3e-3): s_c = %.4g in %.1f s, "
          "error %.4f, %s the strict Pareto front, %s the front that ignores differences below the noise floor "
          "(%.4f: the larger of the default on another packing library, %.4f, and the resolution of s_c, %.4f)." % (
              by["reference"]["collapse_load"], by["reference"]["wall_s"], by["default"]["collapse_load"],
              by["default"]["wall_s"], by["default"]["error"], "on" if "default" in front else "not on",
              "on" if "default" in resolved else "not on", floor, by["noise_floor"]["error"], data["resolution"]),
          "", "![pareto](%s.png)" % stem, "",
          "| setting | knob | value | wall_s | s_c | error of s_c | face L2 error | cell updates | Newton its | strict front | front above the floor |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append("| %s | %s | %s | %.1f | %.4g | %.4f | %.4f | %d | %d | %s | %s |" % (
            r["name"], r["knob"], r["value"], r["wall_s"], r["collapse_load"], r["error"], r["face_error"],
            r["cell_updates"], r["newton_iterations"], "yes" if r["name"] in front else "",
            "yes" if r["name"] in resolved else ""))
    write_atomic(os.path.join(outdir, stem + ".md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
