#!/usr/bin/python3
"""Speed against error of step skipping (DEM cells 'skip strain tolerance', issue 7) on the
problem it is for: a strip footing on DEM cells (examples/bvp/footing_dem_dry.prm at its settings
until 44328af, FOOTING_UNTIL_44328AF, 96 cells of 150 grains, pushed 2 mm here instead of 5 mm to keep each run near a minute and a half), where
the strain is concentrated under the footing and the points away from it move little.

Skipping is an approximation of running the DEM, so its error is measured against the same
settings with skipping off (the reference of this study); the DEM's own fidelity error at
these settings is the business of the other studies. Error: the relative L2 of the footing
pressure over the settlement steps, divided by the reference's largest pressure (error), and
the relative error of the final pressure.

Usage: skipping.py MENISCUS OUTDIR [--jobs N] [--work DIR]
Writes OUTDIR/speed_vs_error_skipping.json, .md and .png.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from multiscale import command_line, run_meniscus, run_cases  # noqa: E402
from report import pareto, publish, write_png, write_atomic  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BASE = "examples/bvp/footing_dem_dry.prm"
COMMON = {("Footing", "final settlement"): "0.002"}
# The DEM footing's settings until 44328af (inertial number 5e-3, the scaled-network tangent, the
# updates at the preparation's time step, no mass scaling, relaxation windows of 100 steps, no
# extrapolation). This study ran at them and keeps them; footing.py measures the example's own.
FOOTING_UNTIL_44328AF = {
    ("DEM cells", "inertial number"): "5e-3",
    ("DEM cells", "tangent"): "scaled-network",
    ("DEM cells", "update time step factor"): "0",
    ("DEM cells", "mass scaling"): "false",
    ("DEM cells", "relax window"): "100",
    ("Load stepping", "extrapolate"): "false",
}


def skip(strain, error, steps="4"):
    return {("DEM cells", "skip strain tolerance"): strain, ("DEM cells", "skip error tolerance"): error,
            ("DEM cells", "maximum skipped steps"): steps}


# The cells' own strength for the surrogate: the peak friction angle of their biaxial test
# (examples/bvp/biaxial_dry.prm, 643 Pa of axial stress at 300 Pa: phi = 31.1 deg; no cohesion dry).
def surrogate(ratio, steps="4"):
    return {("DEM cells", "surrogate yield ratio"): ratio, ("DEM cells", "surrogate friction angle"): "31.1",
            ("DEM cells", "surrogate cohesion"): "0", ("DEM cells", "maximum skipped steps"): steps}


# name -> (knob, value, overrides). DEFAULT is the example's own setting (footing_dem_dry.prm sets
# no skipping and no surrogate): it is the reference of this study.
DEFAULT = "off"
CASES = {
    "off": ("reference", "off", {}),
    "error_3e-3": ("skip error tolerance", "3e-3", skip("1e-3", "3e-3")),
    "error_1e-2": ("skip error tolerance", "1e-2", skip("1e-3", "1e-2")),
    "error_3e-2": ("skip error tolerance", "3e-2", skip("1e-3", "3e-2")),
    "strain_1e-4": ("skip strain tolerance", "1e-4", skip("1e-4", "1e-2")),
    "max_skipped_8": ("maximum skipped steps", "8", skip("1e-3", "1e-2", "8")),
    "surrogate_0.3": ("surrogate yield ratio", "0.3", surrogate("0.3")),
    "surrogate_0.5": ("surrogate yield ratio", "0.5", surrogate("0.5")),
    "surrogate_0.7": ("surrogate yield ratio", "0.7", surrogate("0.7")),
    "surrogate_0.5_max8": ("surrogate yield ratio, maximum skipped steps 8", "0.5",
                           surrogate("0.5", "8")),
    "error_1e-2+surrogate_0.5": ("skip error tolerance and surrogate yield ratio", "1e-2, 0.5",
                                 {**skip("1e-3", "1e-2"), **surrogate("0.5")}),
}


def one(meniscus, work, name, overrides):
    ov = dict(COMMON)
    ov.update(overrides)
    summary, rows = run_meniscus(meniscus, work, name, ov, BASE)
    res = summary["results"]
    curve = [(float(r["settlement [m]"]), float(r["footing_pressure [Pa]"])) for r in rows]
    return {"wall_s": summary["wall_time_s"], "curve": curve, "completed": bool(res["completed"]),
            "newton_iterations": res["newton_iterations"], "costs": res["dem_costs"]}


def main():
    meniscus, outdir, jobs, work = command_line("skipping")
    t0 = time.time()
    done = run_cases(jobs, one, *[(n, meniscus, work, n, {**FOOTING_UNTIL_44328AF, **c[2]}) for n, c in CASES.items()])
    ref = done["off"]
    loaded = [(s, p) for s, p in ref["curve"] if s > 0]
    scale = max(p for _, p in loaded)
    results = []
    for name, (knob, value, _) in CASES.items():
        r = done[name]
        pushed = [(s, p) for s, p in r["curve"] if s > 0]
        n = min(len(pushed), len(loaded))
        diff = [(pushed[i][1] - loaded[i][1]) ** 2 for i in range(n)]
        c = r["costs"]
        results.append({
            "name": name, "knob": knob, "value": value, "wall_s": r["wall_s"],
            "error": (sum(diff) / n) ** 0.5 / scale,
            "final_pressure_error": abs(pushed[n - 1][1] - loaded[n - 1][1]) / loaded[n - 1][1],
            "final_pressure_Pa": pushed[-1][1], "completed": r["completed"],
            "newton_iterations": r["newton_iterations"], "cell_updates": c["cell_updates"],
            "point_steps_skipped": c.get("point_steps_skipped", 0),
            "surrogate_answers": c.get("surrogate_answers", 0),
            "forced_rechecks": c.get("skip_forced_rechecks", 0),
            "forced_recheck_error_median": c.get("skip_forced_recheck_error_median"),
            "forced_recheck_error_max": c.get("skip_forced_recheck_error_max")})
    data = {"problem": "strip footing on dry DEM cells, examples/bvp/footing_dem_dry.prm pushed 2 mm "
                       "(96 cells of 150 grains, 20 load steps)",
            "reference": "the same run with step skipping and the surrogate off",
            "error_definition": "relative L2 of the footing pressure over the settlement steps, over the "
                                "reference's largest pressure",
            "point_steps": 96 * 20, "jobs": jobs, "results": results}
    publish(data, outdir, "speed_vs_error_skipping", report, t0)


def report(data, outdir):
    rows = data["results"]
    pts = [(r["wall_s"], max(r["error"], 1e-4)) for r in rows]
    front = set(rows[i]["name"] for i in pareto(pts))
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for r, (t, e) in zip(rows, pts):
        ax.scatter([t], [e], marker="s" if r["name"] == "off" else "o", s=60 if r["name"] == "off" else 30)
        ax.annotate(r["name"], (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
    d = [(t, e) for r, (t, e) in zip(rows, pts) if r["name"] == DEFAULT]
    ax.scatter([t for t, _ in d], [e for _, e in d], s=200, facecolors="none", edgecolors="r", lw=2,
               label="the example's default (the reference: error 0, drawn at 1e-4)")
    fr = sorted(((t, e) for r, (t, e) in zip(rows, pts) if r["name"] in front))
    ax.plot([t for t, _ in fr], [e for _, e in fr], "k--", lw=0.8, label="Pareto front")
    ax.legend(fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run [s] (one rank)")
    ax.set_ylabel("relative L2 error of the footing pressure [-]")
    ax.set_title("footing on DEM cells: step skipping and surrogate, speed against error")
    write_png(fig, os.path.join(outdir, "speed_vs_error_skipping.png"))
    off = next(r for r in rows if r["name"] == "off")
    md = ["# Speed against error: step skipping and the surrogate on a footing", "", data["problem"] + ".", "",
          f"Reference: {data['reference']} ({off['wall_s']:.0f} s, {off['cell_updates']} cell updates). "
          f"Error: {data['error_definition']}. Runs two at a time on this shared 2-core machine, one rank "
          "each: compare wall times as ratios within the campaign (benchmarks/speed_vs_error/skipping.py).", "",
          "![pareto](speed_vs_error_skipping.png)", "",
          f"The example's default is `{DEFAULT}` (skipping and surrogate off): the reference itself, on the front "
          "by definition; every other setting trades its error for wall time.", "",
          "| setting | knob | value | wall_s | wall / reference | error (L2) | final pressure error | cell updates | "
          "point-steps skipped (of 1920) | surrogate answers | forced re-checks | their miss: median / max | "
          "Newton its | front |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        miss = ("" if r["forced_recheck_error_median"] is None else
                f"{r['forced_recheck_error_median']:.4f} / {r['forced_recheck_error_max']:.4f}")
        md.append(f"| {r['name']}{' (default)' if r['name'] == DEFAULT else ''} | {r['knob']} | {r['value']} | {r['wall_s']:.1f} | {r['wall_s'] / off['wall_s']:.2f} | "
                  f"{r['error']:.4f} | {r['final_pressure_error']:.4f} | {r['cell_updates']} | "
                  f"{r['point_steps_skipped']} | {r['surrogate_answers']} | {r['forced_rechecks']} | {miss} | "
                  f"{r['newton_iterations']} | "
                  f"{'yes' if r['name'] in front else ''} |")
    write_atomic(os.path.join(outdir, "speed_vs_error_skipping.md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
