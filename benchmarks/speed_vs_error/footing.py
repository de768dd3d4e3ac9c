#!/usr/bin/python3
"""Speed against error of the DEM fidelity knobs on the DEM footing
(examples/bvp/footing_dem_dry.prm, 96 cells of 150 grains, pushed 2 mm as in the skipping
study), whose settings (inertial number 5e-3, relaxation to 3e-3 of p) the footing variants
and the vertical cuts share. skipping.py measures step skipping at these settings; this study
measures the settings themselves.

The reference refines the example's DEM knobs: inertial number 1.25e-3 and relaxation to 1e-3
of p (the wet biaxial's truth has the same), with the example's Newton tolerance and load
steps. Each knob is changed alone from the example's default; the same packings are used
everywhere (the cells' seeds do not change). Error: relative L2 of the footing pressure
against the settlement over 100 points of the common settlement range, over the reference's
largest pressure (error); the error of the largest pressure; the error at the end of the
common range. The noise floor is the default on another packing library against the reference:
an error below it is not resolved by this one sample. A run that stops early (Newton below its minimum step) is marked incomplete and
kept off the Pareto front.

With --wet, the same study of the wet footing (footing_dem_wet.prm: the dry file at w = 1 %).

Usage: footing.py MENISCUS OUTDIR [--jobs N] [--work DIR] [--wet]   (two runs at a time by default)
Writes OUTDIR/speed_vs_error_footing.json, .md and .png (speed_vs_error_footing_wet.* with --wet).
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from multiscale import command_line, run_cases  # noqa: E402
from report import curve_errors, curves_panel, fronts_with_floor, pareto_panel, publish, write_png, write_atomic  # noqa: E402
from skipping import FOOTING_UNTIL_44328AF, one  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REFERENCE = {("DEM cells", "inertial number"): "1.25e-3", ("DEM cells", "relax stress tolerance"): "1e-3",
             ("DEM cells", "maximum relax steps"): "6000"}
# name -> (knob, value, overrides of the example's settings)
CASES = {
    "reference": ("reference", "", REFERENCE),
    "default": ("default", "", {}),
    "inertial_number_1e-2": ("inertial number", "1e-2", {("DEM cells", "inertial number"): "1e-2"}),
    "inertial_number_2.5e-3": ("inertial number", "2.5e-3", {("DEM cells", "inertial number"): "2.5e-3"}),
    "relax_stress_tolerance_1e-2": ("relax stress tolerance", "1e-2", {("DEM cells", "relax stress tolerance"): "1e-2"}),
    "relax_stress_tolerance_1e-3": ("relax stress tolerance", "1e-3", {("DEM cells", "relax stress tolerance"): "1e-3",
                                                                       ("DEM cells", "maximum relax steps"): "3000"}),
    # the updates' time step (the packings are prepared at the Numerics factor 0.1 in every run)
    "update_time_step_factor_0.2": ("update time step factor", "0.2", {("DEM cells", "update time step factor"): "0.2"}),
    "update_time_step_factor_0.3": ("update time step factor", "0.3", {("DEM cells", "update time step factor"): "0.3"}),
    "newton_tolerance_8e-2": ("Newton relative tolerance", "8e-2", {("Newton", "relative tolerance"): "8e-2"}),
    "newton_tolerance_2e-2": ("Newton relative tolerance", "2e-2", {("Newton", "relative tolerance"): "2e-2"}),
    # the default on another packing library (seeds 11, 12 instead of 1, 2): the spread of the
    # answer with the sample, below which the knobs' errors are not resolved
    "noise_floor": ("noise floor", "seed 11", {("DEM cells/Packing", "seed"): "11"}),
}


# The footing study's own cases (CASES, which the vertical cuts and the unload-reload path share,
# are those of the campaigns around the example's settings until 44328af). The example since then
# has the main job's switches (examples/bvp/biaxial_wet.prm after 44328af: secant tangent, updates
# at time-step factor 0.2 with mass scaling, relaxation windows of 50 steps) at inertial number
# 2.5e-3, its own relaxation and Newton tolerances otherwise (the rows 'combined' of
# speed_vs_error_footing_until_44328af.md chose them; extrapolation, the main job's fifth switch,
# took 1.4x the Newton iterations here, dry and wet, in the campaign around them, and was left
# out). The reference keeps its settings.
FOOTING_REFERENCE = {**FOOTING_UNTIL_44328AF, **REFERENCE}
# What the example sets since then beyond those settings (the vertical cuts measure them too).
FOOTING_SETTINGS = {
    ("DEM cells", "inertial number"): "2.5e-3",
    ("DEM cells", "tangent"): "secant",
    ("DEM cells", "update time step factor"): "0.2",
    ("DEM cells", "mass scaling"): "true",
    ("DEM cells", "relax window"): "50",
}


def knob(label, value, entry, section="DEM cells", **more):
    """One case row (knob, value, overrides) that sets one entry (and any `more` of that section)."""
    return (label, value, {(section, entry): value, **{(section, k.replace("_", " ")): v for k, v in more.items()}})


def around_main_job_switches(inertial_numbers, newton_tolerances, extrapolate, **fine_relaxation):
    """The cases of a sweep around the main job's DEM switches (secant tangent, updates at 0.2 with
    mass scaling, relaxation windows of 50): the inertial number and the relaxation tolerance one
    notch each way (the finer relaxation with `fine_relaxation`'s entries too), the updates' time
    step either way, each switch back, extrapolation set to `extrapolate`, the Newton tolerance
    either way."""
    return {
        **{"inertial_number_" + v: knob("inertial number", v, "inertial number") for v in inertial_numbers},
        "relax_stress_tolerance_1e-2": knob("relax stress tolerance", "1e-2", "relax stress tolerance"),
        "relax_stress_tolerance_1e-3": knob("relax stress tolerance", "1e-3", "relax stress tolerance", **fine_relaxation),
        "update_time_step_factor_0.1": knob("update time step factor", "0.1", "update time step factor"),
        "update_time_step_factor_0.3": knob("update time step factor", "0.3", "update time step factor"),
        "mass_scaling_false": knob("mass scaling", "false", "mass scaling"),
        "relax_window_100": knob("relax window", "100", "relax window"),
        "tangent_scaled-network": knob("tangent", "scaled-network", "tangent"),
        "extrapolate_" + extrapolate: knob("extrapolate", extrapolate, "extrapolate", section="Load stepping"),
        **{"newton_tolerance_" + v: knob("Newton relative tolerance", v, "relative tolerance", section="Newton")
           for v in newton_tolerances},
    }


FOOTING_CASES = {
    "reference": ("reference", "", FOOTING_REFERENCE),
    "default": ("default", "", {}),
    "previous_default": ("previous default", "until 44328af", FOOTING_UNTIL_44328AF),
    **around_main_job_switches(("5e-3", "1.25e-3"), ("8e-2", "2e-2"), "true", maximum_relax_steps="3000"),
    "noise_floor": CASES["noise_floor"],
}
DEFAULT_TEXT = ("inertial number 2.5e-3, relaxation 3e-3 over windows of 50, secant tangent, updates at 0.2 with "
                "mass scaling")


def loaded(curve):
    return [(s, p) for s, p in curve if s > 0]


# footing_dem_wet.prm is footing_dem_dry.prm at this water content (its only other entry is the
# output directory)
WET = {("DEM cells", "water content"): "0.01"}


def main():
    meniscus, outdir, jobs, work = command_line("footing")
    wet = "--wet" in sys.argv
    t0 = time.time()
    # the reference first: it is the longest run
    done = run_cases(jobs, one, *[(n, meniscus, work, ("wet_" if wet else "") + n, {**c[2], **(WET if wet else {})})
                                  for n, c in FOOTING_CASES.items()])
    ref = loaded(done["reference"]["curve"])
    results = []
    for name, (knob, value, _) in FOOTING_CASES.items():
        r = done[name]
        l2, peak, end = curve_errors(loaded(r["curve"]), ref)
        results.append({"name": name, "knob": knob, "value": value, "wall_s": r["wall_s"], "error": l2,
                        "peak_error": peak, "end_error": end, "final_settlement_m": r["curve"][-1][0],
                        "final_pressure_Pa": r["curve"][-1][1], "completed": r["completed"],
                        "newton_iterations": r["newton_iterations"], "cell_updates": r["costs"]["cell_updates"],
                        "curve": r["curve"]})
    data = {"problem": "strip footing on %s DEM cells, examples/bvp/footing_dem_%s.prm pushed 2 mm (96 cells of "
                       "150 grains)" % (("wet (w = 1 %)", "wet") if wet else ("dry", "dry")), "wet": wet,
            "reference": "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's "
                         "settings until 44328af otherwise (scaled-network tangent, updates at the preparation's time "
                         "step, no mass scaling, windows of 100 steps, no extrapolation)", "default_text": DEFAULT_TEXT,
            "error_definition": "relative L2 of the footing pressure against the settlement over 100 points of the "
                                "common range, over the reference's largest pressure (error); peak_error: of the "
                                "largest pressure; end_error: at the end of the common range",
            "jobs": jobs, "sum_of_run_wall_s": sum(r["wall_s"] for r in results), "results": results}
    publish(data, outdir, "speed_vs_error_footing" + ("_wet" if wet else ""), report, t0)


def report(data, outdir):
    stem = "speed_vs_error_footing" + ("_wet" if data.get("wet") else "")
    rows = data["results"]
    sweep = [r for r in rows if r["completed"] and r["name"] not in ("reference", "noise_floor")]
    floor = next(r["error"] for r in rows if r["name"] == "noise_floor")
    front, resolved = fronts_with_floor(sweep, "error", floor, 1e-4)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4))
    pareto_panel(ax, [r for r in rows if r["name"] not in ("reference", "noise_floor")],
                 [r for r in sweep if r["name"] in front], floor, "noise floor",
                 "relative L2 error of the footing pressure [-]",
                 "%s DEM footing: each knob from the default" % ("wet" if data.get("wet") else "dry"), 1e-4)
    curves_panel(bx, rows, {"reference", "default"} | front,
                 lambda r: ([1e3 * s for s, _ in loaded(r["curve"])], [p for _, p in loaded(r["curve"])]))
    bx.set_xlabel("settlement [mm]")
    bx.set_ylabel("footing pressure [Pa] (compression positive)")
    bx.legend(fontsize=7)
    write_png(fig, os.path.join(outdir, stem + ".png"))
    by = {r["name"]: r for r in rows}
    md = ["# Speed against error: the DEM fidelity of the DEM footing", "", data["problem"] + ". Reference: " +
          data["reference"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, %d runs side by side "
          "(`benchmarks/run.sh speed_vs_error_footing%s`; the runs add up to %.0f s)." % (
              data["jobs"], " --wet" if data.get("wet") else "", data["sum_of_run_wall_s"]), "",
          "Reference: %.0f s. Default (%s): %.1f s, L2 %.4f, %s the strict "
          "Pareto front, %s the front that ignores differences below the noise floor (L2 %.4f: the default on "
          "another packing library)." % (
              by["reference"]["wall_s"], data.get("default_text", "inertial number 5e-3, relaxation 3e-3"),
              by["default"]["wall_s"], by["default"]["error"],
              "on" if "default" in front else "not on", "on" if "default" in resolved else "not on", floor), "",
          "![pareto](%s.png)" % stem, "",
          "| setting | knob | value | wall_s | L2 error | peak error | end error | cell updates | Newton its | complete | strict front | front above the floor |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append("| %s | %s | %s | %.1f | %.4f | %.4f | %.4f | %d | %d | %s | %s | %s |" % (
            r["name"], r["knob"], r["value"], r["wall_s"], r["error"], r["peak_error"], r["end_error"],
            r["cell_updates"], r["newton_iterations"],
            "yes" if r["completed"] else "no (%.2g m)" % r["final_settlement_m"], "yes" if r["name"] in front else "",
            "yes" if r["name"] in resolved else ""))
    write_atomic(os.path.join(outdir, stem + ".md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
