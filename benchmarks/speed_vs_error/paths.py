#!/usr/bin/python3
"""Speed against error of the DEM fidelity knobs on the multiscale examples whose loading path
is not monotonic:
  unload_reload   examples/bvp/footing_dem_unload_reload.prm: the dry DEM footing's 96 cells of
                  150 grains pushed to 2.5 mm, unloaded to 1.75 mm, reloaded to 4.25 mm
                  (footing.py measures the same settings on the monotonic push);
  drying_wetting  examples/bvp/biaxial_drying_wetting.prm: the wet biaxial's 8 cells of 200
                  grains compressed to 1 %, dried out and wetted back at held loads, compressed on.

Each knob is changed alone from the example's default, on the same packings; the reference
refines the DEM knobs (inertial number 1.25e-3, relaxation to 1e-3 of p, as the footing's and the
wet biaxial's references); the noise floor is the default on another packing library (seed 11).
The program time t rises along the whole path (the settlement, the strain do not), so each
curve is the example's response (footing pressure, deviator) against t. Errors, each over the
reference's largest response: the relative L2 over 100 points of the common range of t (error,
the Pareto axis), the response at the study's named points of the path and at the end; for the
footing also the relative error of the unloading secant stiffness (pressure drop over
settlement drop along the unloading).

Usage: paths.py STUDY MENISCUS OUTDIR [--jobs N] [--work DIR]   (two runs at a time)
Writes OUTDIR/speed_vs_error_STUDY.json, .md and .png.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from footing import FOOTING_CASES as FOOTING_STUDY_CASES, REFERENCE, around_main_job_switches, knob  # noqa: E402
from multiscale import command_line, run_cases, run_meniscus  # noqa: E402
from report import (curve_errors, curves_panel, fronts_with_floor, interpolate, pareto_panel, publish,  # noqa: E402
                    write_png, write_atomic)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REFERENCE_TEXT = "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's other settings"


# The drying-wetting example's settings until 44328af: inertial number 2.5e-3 (5e-3 until the
# second campaign of 2026-12-21), relaxation to the default 1e-2 over windows of 100 steps with
# at most 500, the scaled-network tangent, updates at the preparation's time step, Newton 5e-3.
DRYING_WETTING_UNTIL_44328AF = {
    ("DEM cells", "inertial number"): "2.5e-3",
    ("DEM cells", "tangent"): "scaled-network",
    ("DEM cells", "update time step factor"): "0",
    ("DEM cells", "mass scaling"): "false",
    ("DEM cells", "relax stress tolerance"): "1e-2",
    ("DEM cells", "relax window"): "100",
    ("DEM cells", "maximum relax steps"): "500",
    ("Newton", "relative tolerance"): "5e-3",
    ("Load stepping", "extrapolate"): "false",
    ("Newton", "stagnation tolerance"): "0",
    ("Newton", "maximum iterate strain"): "0",
}
# Its reference: those settings refined (inertial number 1.25e-3, relaxation to 1e-3 of p), as
# in the campaigns before 44328af, so that every stored run keeps its reference.
DRYING_WETTING_REFERENCE = {**DRYING_WETTING_UNTIL_44328AF, **REFERENCE}

# The example's knobs since 44328af, when it took the main job's DEM and Newton settings (the rows
# 'combined' of the second campaign, speed_vs_error_drying_wetting_second_campaign.md): one notch
# each way of each, each switch off, the Newton tolerance either way.
DRYING_WETTING_CASES = {
    "reference": ("reference", "", DRYING_WETTING_REFERENCE),
    "default": ("default", "", {}),
    "previous_default": ("previous default", "until 44328af", DRYING_WETTING_UNTIL_44328AF),
    **around_main_job_switches(("2.5e-3", "6.25e-4"), ("5e-3", "3e-2"), "false"),
    "stagnation_tolerance_0": knob("Newton stagnation tolerance", "0", "stagnation tolerance", section="Newton"),
    "maximum_iterate_strain_0": knob("Newton maximum iterate strain", "0", "maximum iterate strain", section="Newton"),
    "noise_floor": ("noise floor", "seed 11", {("DEM cells/Packing", "seed"): "11"}),
}

STUDIES = {
    "unload_reload": {
        "base": "examples/bvp/footing_dem_unload_reload.prm",
        "title": "load-unload-reload DEM footing",
        "problem": "strip footing on dry DEM cells along a load-unload-reload path, "
                   "examples/bvp/footing_dem_unload_reload.prm (96 cells of 150 grains; 2.5 mm, back to 1.75 mm, "
                   "on to 4.25 mm)",
        "default_text": "inertial number 2.5e-3, relaxation 3e-3 over windows of 50, secant tangent, updates at 0.2 "
                        "with mass scaling",
        "reference_text": "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's "
                          "settings until 44328af otherwise (scaled-network tangent, updates at the preparation's "
                          "time step, no mass scaling, windows of 100 steps)",
        # the monotonic footing's cases, around the settings the example shares with it since
        # 44328af (the reference and the former default at the settings before; the campaign around
        # those is speed_vs_error_unload_reload_until_44328af.md)
        "cases": FOOTING_STUDY_CASES,
        "response": ("footing_pressure [Pa]", "footing pressure [Pa] (compression positive)", "footing pressure"),
        "abscissa": ("settlement [m]", 1e3, "settlement [mm]"),
        "loaded": "settlement [m]",  # the rows where this is > 0 (the first unit of t holds the layer)
        "points": [("turn", 1.5, "t = 1.5, 2.5 mm"), ("unloaded", 1.65, "t = 1.65, 1.75 mm")],
        # the secant of the unloading branch, between these named points
        "stiffness": ("turn", "unloaded"),
    },
    "drying_wetting": {
        "base": "examples/bvp/biaxial_drying_wetting.prm",
        "title": "drying-wetting DEM biaxial",
        "problem": "plane-strain biaxial on wet DEM cells compressed to 1 %, dried out and wetted back to w = 1 % "
                   "at held loads, compressed on to 2 %, examples/bvp/biaxial_drying_wetting.prm (8 cells of 200 "
                   "grains, 300 Pa)",
        "default_text": "the main job's DEM settings: inertial number 1.25e-3, secant tangent, updates at 0.2 with "
                        "mass scaling, relaxation 3e-3 over windows of 50, Newton 1e-2, extrapolation; stagnation "
                        "accepted below 5e-2, iterates bounded at a strain of 0.05",
        "reference_text": "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's "
                          "settings until 44328af otherwise (scaled-network tangent, updates at the preparation's "
                          "time step, no mass scaling, windows of 100 steps, Newton 5e-3, no extrapolation, no "
                          "stagnation acceptance or iterate bound)",
        "cases": DRYING_WETTING_CASES,
        "response": ("deviator_stress [Pa]", "deviator q = sigma_1 - sigma_3 [Pa] (compression positive)", "deviator"),
        "abscissa": ("program_time [-]", 1.0, "program time t [-] (compress, dry, wet, compress)"),
        "loaded": "load_time [-]",
        "points": [("compressed", 1.0, "t = 1, 1 % axial strain"), ("dried", 2.0, "t = 2, w = 0"),
                   ("rewetted", 3.0, "t = 3, w = 1 % again")],
        "stiffness": None,
    },
}


def one(meniscus, work, name, overrides, spec, study):
    summary, rows = run_meniscus(meniscus, work, study + "_" + name, overrides, spec["base"])
    res = summary["results"]
    # (t, abscissa of the chart, response) of the loaded part
    column, scale, _ = spec["abscissa"]
    path = [(float(r["program_time [-]"]), scale * float(r[column]), float(r[spec["response"][0]]))
            for r in rows if float(r[spec["loaded"]]) > 0]
    return {"wall_s": summary["wall_time_s"], "path": path, "completed": bool(res["completed"]),
            "newton_iterations": res["newton_iterations"], "cell_updates": res["dem_costs"]["cell_updates"]}


def at(path, t, k=2):
    """Column k (1 the chart's abscissa, 2 the response) of the path at program time t (linear in t)."""
    return interpolate([(p[0], p[k]) for p in path], t)


def secant(path, spec):
    """Response drop over abscissa drop between the two named points of spec['stiffness']."""
    t = {name: time_ for name, time_, _ in spec["points"]}
    a, b = (t[n] for n in spec["stiffness"])
    return (at(path, a) - at(path, b)) / (at(path, a, 1) - at(path, b, 1))


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in STUDIES:
        sys.exit("usage: paths.py STUDY MENISCUS OUTDIR [--jobs N] [--work DIR]; STUDY one of " + ", ".join(STUDIES))
    study = sys.argv.pop(1)
    spec = STUDIES[study]
    meniscus, outdir, jobs, work = command_line(study)
    t0 = time.time()
    # the reference first: it is the longest run
    done = run_cases(jobs, one, *[(n, meniscus, work, n, c[2], spec, study) for n, c in spec["cases"].items()])
    ref = done["reference"]["path"]
    ref_curve = [(t, y) for t, _, y in ref]
    scale = max(abs(y) for _, y in ref_curve)
    results = []
    for name, (knob_, value, _) in spec["cases"].items():
        r = done[name]
        path = r["path"]
        l2, _, end = curve_errors([(t, y) for t, _, y in path], ref_curve)
        row = {"name": name, "knob": knob_, "value": value, "wall_s": r["wall_s"], "error": l2}
        for point, t, _ in spec["points"]:
            row[point + "_error"] = abs(at(path, t) - at(ref, t)) / scale if path[-1][0] >= t else None
        row["end_error"] = end
        if spec["stiffness"]:
            reached = path[-1][0] >= max(t for p, t, _ in spec["points"] if p in spec["stiffness"])
            # the chart's abscissa is the settlement in mm: back to Pa/m
            row["unloading_stiffness_Pa_per_m"] = secant(path, spec) * spec["abscissa"][1] if reached else None
            row["unloading_stiffness_error"] = abs(secant(path, spec) / secant(ref, spec) - 1) if reached else None
        row.update({"final_program_time": path[-1][0], "final_response": path[-1][2], "completed": r["completed"],
                    "newton_iterations": r["newton_iterations"], "cell_updates": r["cell_updates"], "path": path})
        results.append(row)
    data = {"study": study, "problem": spec["problem"], "reference": spec.get("reference_text", REFERENCE_TEXT),
            "error_definition": "relative L2 of the %s against the program time t over 100 points of the common "
                                "range, over the reference's largest value (error); <point>_error and end_error: "
                                "at the named points (%s) and at the end of the common range, over the same scale%s" % (
                                    spec["response"][2], "; ".join("%s: %s" % (p, d) for p, _, d in spec["points"]),
                                    "; unloading_stiffness_error: relative, of the secant of the unloading branch"
                                    if spec["stiffness"] else ""),
            "jobs": jobs, "sum_of_run_wall_s": sum(r["wall_s"] for r in results), "results": results}
    publish(data, outdir, "speed_vs_error_" + study, report, t0)


def report(data, outdir):
    study = data["study"]
    spec, stem = STUDIES[study], "speed_vs_error_" + study
    rows = data["results"]
    by = {r["name"]: r for r in rows}
    sweep = [r for r in rows if r["completed"] and r["name"] not in ("reference", "noise_floor")]
    floor = by["noise_floor"]["error"]
    front, resolved = fronts_with_floor(sweep, "error", floor, 1e-4)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4))
    pareto_panel(ax, [r for r in rows if r["name"] not in ("reference", "noise_floor")],
                 [r for r in sweep if r["name"] in front], floor, "noise floor",
                 "relative L2 error of the %s [-]" % spec["response"][2],
                 "%s: each knob from the default" % spec["title"], 1e-4)
    curves_panel(bx, rows, {"reference", "default", "noise_floor"} | front,
                 lambda r: ([x for _, x, _ in r["path"]], [y for _, _, y in r["path"]]))
    bx.set_xlabel(spec["abscissa"][2])
    bx.set_ylabel(spec["response"][1])
    bx.legend(fontsize=7)
    write_png(fig, os.path.join(outdir, stem + ".png"))

    def fmt(v):
        return "-" if v is None else "%.4f" % v

    stiffness = bool(spec["stiffness"])
    md = ["# Speed against error: the DEM fidelity of the " + spec["title"], "",
          data["problem"] + ". Reference: " + data["reference"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, %d runs side by side "
          "(`benchmarks/run.sh speed_vs_error_paths %s`; the runs add up to %.0f s). Runs that stopped early are "
          "kept off the fronts; their errors cover the range they reached." % (
              data["jobs"], study, data["sum_of_run_wall_s"]), "",
          "Reference: %.0f s%s. Default (%s): %.1f s, L2 %.4f, %s the strict Pareto front, %s the front that "
          "ignores differences below the noise floor (L2 %.4f: the default on another packing library)." % (
              by["reference"]["wall_s"],
              ", unloading secant stiffness %.4g Pa/m" % by["reference"]["unloading_stiffness_Pa_per_m"] if stiffness else "",
              spec["default_text"], by["default"]["wall_s"], by["default"]["error"],
              "on" if "default" in front else "not on", "on" if "default" in resolved else "not on", floor), "",
          "![pareto](%s.png)" % stem, "",
          "| setting | knob | value | wall_s | L2 error | " + " | ".join("at '%s'" % p for p, _, _ in spec["points"]) +
          " | end |" + (" unloading stiffness error |" if stiffness else "") +
          " cell updates | Newton its | complete | strict front | front above the floor |",
          "|---" * (11 + len(spec["points"]) + stiffness) + "|"]
    for r in rows:
        md.append("| %s | %s | %s | %.1f | %.4f | %s | %.4f |%s %d | %d | %s | %s | %s |" % (
            r["name"], r["knob"], r["value"], r["wall_s"], r["error"],
            " | ".join(fmt(r[p + "_error"]) for p, _, _ in spec["points"]), r["end_error"],
            " %s |" % fmt(r["unloading_stiffness_error"]) if stiffness else "", r["cell_updates"],
            r["newton_iterations"], "yes" if r["completed"] else "no (t = %.4g)" % r["final_program_time"],
            "yes" if r["name"] in front else "", "yes" if r["name"] in resolved else ""))
    write_atomic(os.path.join(outdir, stem + ".md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
