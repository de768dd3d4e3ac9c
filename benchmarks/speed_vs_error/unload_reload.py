#!/usr/bin/python3
"""Speed against error of the DEM fidelity knobs on the load-unload-reload footing
(examples/bvp/footing_dem_unload_reload.prm: the dry DEM footing's 96 cells of 150 grains pushed
to 2.5 mm, unloaded to 1.75 mm, reloaded to 4.25 mm). footing.py measures the same settings on
the monotonic push; this study measures them on the path that leaves the loading branch.

Reference and knobs as in footing.py: inertial number 1.25e-3 and relaxation to 1e-3 of p, the
example's other settings; each knob changed alone from the example's default, on the same
packings; the noise floor is the default on another packing library (seed 11). The program time
t rises along the whole path (the settlement does not), so the curves are the footing pressure
against t over the loaded part (settlement > 0). Errors, each over the reference's largest
pressure: the relative L2 over 100 points of the common range of t (error, the Pareto axis),
the pressure at the turn (t = 1.5, 2.5 mm), after the unloading (t = 1.65, 1.75 mm) and at the
end; and the relative error of the unloading secant stiffness (pressure drop over settlement
drop from the turn to the unloaded point).

Usage: unload_reload.py MENISCUS OUTDIR [--jobs N] [--work DIR]   (two runs at a time)
Writes OUTDIR/speed_vs_error_unload_reload.json, .md and .png.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from multiscale import command_line, run_cases, run_meniscus  # noqa: E402
from report import curve_errors, interpolate, pareto, pareto_panel, publish, resolved_pareto, write_atomic  # noqa: E402
from vertical_cut import CASES  # noqa: E402  (the footing study's rows: reference, coarser notches, floor)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BASE = "examples/bvp/footing_dem_unload_reload.prm"
TURN, UNLOADED = 1.5, 1.65  # program times of the turn and of the end of the unloading


def one(meniscus, work, name, overrides):
    summary, rows = run_meniscus(meniscus, work, "unload_reload_" + name, overrides, BASE)
    res = summary["results"]
    # (t, settlement [m], pressure [Pa]) of the loaded part
    path = [(float(r["program_time [-]"]), float(r["settlement [m]"]), float(r["footing_pressure [Pa]"]))
            for r in rows if float(r["settlement [m]"]) > 0]
    return {"wall_s": summary["wall_time_s"], "path": path, "completed": bool(res["completed"]),
            "newton_iterations": res["newton_iterations"], "cell_updates": res["dem_costs"]["cell_updates"]}


def at(path, t, k):
    """Column k (1 settlement, 2 pressure) of the path at program time t (linear in t)."""
    return interpolate([(p[0], p[k]) for p in path], t)


def unloading_stiffness(path):
    """Secant of the unloading branch [Pa/m]: pressure drop over settlement drop."""
    return (at(path, TURN, 2) - at(path, UNLOADED, 2)) / (at(path, TURN, 1) - at(path, UNLOADED, 1))


def main():
    meniscus, outdir, jobs, work = command_line("unload_reload")
    t0 = time.time()
    # the reference first: it is the longest run
    done = run_cases(jobs, one, *[(n, meniscus, work, n, c[2]) for n, c in CASES.items()])
    ref = done["reference"]["path"]
    ref_curve = [(t, p) for t, _, p in ref]
    scale = max(abs(p) for _, p in ref_curve)
    k_ref = unloading_stiffness(ref)
    results = []
    for name, (knob, value, _) in CASES.items():
        r = done[name]
        path = r["path"]
        l2, _, end = curve_errors([(t, p) for t, _, p in path], ref_curve)
        reached = path[-1][0] >= UNLOADED
        results.append({"name": name, "knob": knob, "value": value, "wall_s": r["wall_s"], "error": l2,
                        "turn_error": abs(at(path, TURN, 2) - at(ref, TURN, 2)) / scale if reached else None,
                        "unloaded_error": abs(at(path, UNLOADED, 2) - at(ref, UNLOADED, 2)) / scale if reached else None,
                        "end_error": end,
                        "unloading_stiffness_Pa_per_m": unloading_stiffness(path) if reached else None,
                        "unloading_stiffness_error": abs(unloading_stiffness(path) - k_ref) / k_ref if reached else None,
                        "final_program_time": path[-1][0], "final_pressure_Pa": path[-1][2],
                        "completed": r["completed"], "newton_iterations": r["newton_iterations"],
                        "cell_updates": r["cell_updates"], "path": path})
    data = {"problem": "strip footing on dry DEM cells along a load-unload-reload path, %s (96 cells of 150 grains; "
                       "2.5 mm, back to 1.75 mm, on to 4.25 mm)" % BASE,
            "reference": "inertial number 1.25e-3, relaxation to 1e-3 of p (6000 relax steps at most), the example's "
                         "other settings",
            "error_definition": "relative L2 of the footing pressure against the program time t over 100 points of "
                                "the common range of the loaded part, over the reference's largest pressure (error); "
                                "turn_error, unloaded_error, end_error: the pressure at t = 1.5 (2.5 mm), t = 1.65 "
                                "(1.75 mm) and at the end of the common range, over the same scale; "
                                "unloading_stiffness_error: relative, of the secant of the unloading branch",
            "jobs": jobs, "sum_of_run_wall_s": sum(r["wall_s"] for r in results), "results": results}
    publish(data, outdir, "speed_vs_error_unload_reload", report, t0)


def report(data, outdir):
    stem = "speed_vs_error_unload_reload"
    rows = data["results"]
    by = {r["name"]: r for r in rows}
    sweep = [r for r in rows if r["completed"] and r["name"] not in ("reference", "noise_floor")]
    pts = [(r["wall_s"], max(r["error"], 1e-4)) for r in sweep]
    floor = by["noise_floor"]["error"]
    front = set(sweep[i]["name"] for i in pareto(pts))
    resolved = set(sweep[i]["name"] for i in resolved_pareto(pts, floor))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4))
    pareto_panel(ax, [r for r in rows if r["name"] not in ("reference", "noise_floor")],
                 [r for r in sweep if r["name"] in front], floor, "noise floor",
                 "relative L2 error of the footing pressure [-]",
                 "unload-reload DEM footing: each knob from the default", 1e-4)
    for r in rows:
        if r["name"] in ("reference", "default", "noise_floor") or r["name"] in front:
            bx.plot([1e3 * s for _, s, _ in r["path"]], [p for _, _, p in r["path"]],
                    "k-" if r["name"] == "reference" else "--", lw=2 if r["name"] == "reference" else 1,
                    label=r["name"])
    bx.set_xlabel("settlement [mm]")
    bx.set_ylabel("footing pressure [Pa] (compression positive)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, stem + ".png"), dpi=120)
    plt.close(fig)

    def pct(v):
        return "-" if v is None else "%.4f" % v

    md = ["# Speed against error: the DEM fidelity of the load-unload-reload DEM footing", "",
          data["problem"] + ". Reference: " + data["reference"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, %d runs side by side "
          "(`benchmarks/run.sh speed_vs_error_unload_reload`; the runs add up to %.0f s). Runs that stopped "
          "early are kept off the fronts; their errors cover the range they reached." % (
              data["jobs"], data["sum_of_run_wall_s"]), "",
          "Reference: %.0f s, unloading secant stiffness %.4g Pa/m. Default (inertial number 5e-3, relaxation "
          "3e-3): %.1f s, L2 %.4f, %s the strict Pareto front, %s the front that ignores differences below the "
          "noise floor (L2 %.4f: the default on another packing library)." % (
              by["reference"]["wall_s"], by["reference"]["unloading_stiffness_Pa_per_m"], by["default"]["wall_s"],
              by["default"]["error"], "on" if "default" in front else "not on",
              "on" if "default" in resolved else "not on", floor), "",
          "![pareto](%s.png)" % stem, "",
          "| setting | knob | value | wall_s | L2 error | at the turn | unloaded | end | unloading stiffness error "
          "| cell updates | Newton its | complete | strict front | front above the floor |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append("| %s | %s | %s | %.1f | %.4f | %s | %s | %.4f | %s | %d | %d | %s | %s | %s |" % (
            r["name"], r["knob"], r["value"], r["wall_s"], r["error"], pct(r["turn_error"]),
            pct(r["unloaded_error"]), r["end_error"], pct(r["unloading_stiffness_error"]), r["cell_updates"],
            r["newton_iterations"], "yes" if r["completed"] else "no (t = %.4g)" % r["final_program_time"],
            "yes" if r["name"] in front else "", "yes" if r["name"] in resolved else ""))
    write_atomic(os.path.join(outdir, stem + ".md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
