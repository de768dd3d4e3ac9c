#!/usr/bin/python3
"""Speed against error of the time step on the RVE examples' own loading paths: triaxial
compression, unload-reload, cyclic simple shear (wet), shear after wetting and drying, and
isotropic loading and unloading (examples/rve/*.prm). The cell study (bench_speed_vs_error) measures every knob on monotonic
simple shear; these paths also unload, reverse and change water, where a coarse step could
err differently.

Each example's packing (400 grains at 300 Pa, their seed, shared by the first four; the
isotropic example's own) and two more seeds are prepared once (Packing, Material dry,
Numerics), saved, and every setting runs the
example's stages from the saved cells (Packing 'cell file', Numerics 'keep saved time step =
false'), so that the settings differ only in the time step of the loading path. A setting's
curve is the mean of its three packings. The reference is the time-step factor 0.025, and its
refinement (0.0125) shows how far it is converged. The noise floor is the example's default
factor on three other packings against the reference: errors below it are not resolved by a
three-packing ensemble.

Curve of each example (stress tension positive in history.csv; p and q compression positive):
  isotropic: the volumetric strain at the end of each of its relaxations (to 5 kPa, then to
    2 kPa), from the loaded cell (its own packing, 1 kPa, k_n = 1e4 N/m);
  triaxial, unload_reload: q against the time since the loading began (the stages are strain
    driven at fixed rates, so time is the strain path);
  cyclic_shear: the shear stress stress_xy against that time;
  wetting_drying: stress_xy against the strain_xy (gamma / 2) of its last stage (the shear after drying;
    the wetting and drying stages are relaxations at held stress, whose duration depends on
    the step).
Error: relative L2 of the mean curve against the reference's, over 100 points of the common
range, divided by the reference's largest |value|; the peak error is that of the largest
|value|, the end error that of the last point. wall_s: the mean time of one test (the stages
after the saved cell is loaded; the preparation is not part of it, as in the cell study).

Usage: rve_paths.py MENISCUS OUTDIR [--jobs N] [--work DIR]   (two runs at a time by default;
--work re-uses the runs DIR holds whose parameter files are the same; a packing's directory is
named by its preparation's entries, so a changed packing is prepared and run anew). Writes OUTDIR/speed_vs_error_rve_paths.json, .md and
speed_vs_error_rve_paths.png (one Pareto chart per example).
"""
import hashlib
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from multiscale import command_line, parameters, run_meniscus, run_cases  # noqa: E402
from report import curve_errors, mean_curve, pareto, publish, resolved_pareto, write_png, write_atomic  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EXAMPLES = ["triaxial", "unload_reload", "cyclic_shear", "wetting_drying", "isotropic"]
FACTORS = ["0.0125", "0.025", "0.05", "0.1", "0.2", "0.3", "0.4"]
REFERENCE, REFINED = "0.025", "0.0125"
SEEDS, FLOOR_SEEDS = 3, 3  # the ensemble, and the other packings of the noise floor
RVE_QUIET = {("", "progress"): "false", ("", "save final cell"): "false"}


def example_file(name):
    return os.path.join("examples", "rve", name + ".prm")


def default_factor(name):
    return parameters(open(example_file(name)).read()).get(("Numerics", "time step factor"), "0.1")


def packing_entries(example):
    """What the example's packing depends on: its Packing, its Material (dry) and Numerics."""
    entries = parameters(open(example_file(example)).read())
    keep = {k: v for k, v in entries.items() if k[0] in ("Packing", "Material", "Numerics")}
    keep[("Material", "water content")] = "0"
    return keep


def packing_tag(example):
    """Examples with the same packing share its preparation: '' for the first example's, else the
    name of the first example that has it."""
    first = next(e for e in EXAMPLES if packing_entries(e) == packing_entries(example))
    return "" if first == EXAMPLES[0] else first + "_"


def prepare(meniscus, work, example, seed):
    """The example's preparation alone (no stages, dry) with the seed shifted by `seed`, saved;
    returns the cell file."""
    entries = packing_entries(example)
    entries[("Packing", "seed")] = str(int(entries[("Packing", "seed")]) + seed)
    base = os.path.join(work, f"packing_base_{packing_tag(example)}{seed}.prm")
    text = "".join((f"subsection {sec}\nset {key} = {value}\nend\n" if sec else f"set {key} = {value}\n")
                   for (sec, key), value in sorted(entries.items()))
    write_atomic(base, "set number of stages = 0\n" + text)
    # the name carries the preparation's entries, so that a test re-used from --work DIR never
    # ran on a packing prepared otherwise (its parameter file names the cell file)
    name = f"packing_{packing_tag(example)}{seed}_{hashlib.sha1(text.encode()).hexdigest()[:10]}"
    run_meniscus(meniscus, work, name, {("", "save final cell"): "true"}, base, "rve", RVE_QUIET)
    return os.path.abspath(os.path.join(work, name, "final.cell"))


def curve(example, summary, rows):
    """The example's response: (x, y) over its loading path (see the module's docstring)."""
    stages = summary["results"]["stages"]
    if example == "isotropic":
        # relaxations to stress targets: the volumetric strain at the end of each, from the loaded cell
        tr = [sum(st["strain"][k] for k in (0, 4, 8)) for st in stages]
        return [(float(k), tr[k] - tr[0]) for k in range(1, len(stages))]
    stage = [int(float(r["stage [-]"])) for r in rows]
    if example == "wetting_drying":
        return [(float(r["strain_xy [-]"]), float(r["stress_xy [Pa]"]))
                for r, k in zip(rows, stage) if k == len(stages) - 1]
    first = next(k for k, st in enumerate(stages) if st["label"] not in ("prepare", "wet"))
    # the loading starts where the stage before it ended (its last history row)
    start = [r for r, k in zip(rows, stage) if k < first][-1]
    t0 = float(start["time [s]"])
    y = "stress_xy [Pa]" if example == "cyclic_shear" else "q [Pa]"
    return [(0.0, float(start[y]))] + [(float(r["time [s]"]) - t0, float(r[y])) for r, k in zip(rows, stage) if k >= first]


def one(meniscus, work, example, cell_file, factor, seed):
    summary, rows = run_meniscus(meniscus, work, f"{example}_dt{factor}_{seed}",
                            {("Packing", "cell file"): cell_file, ("Numerics", "keep saved time step"): "false",
                             ("Numerics", "time step factor"): factor}, example_file(example), "rve", RVE_QUIET)
    stages = summary["results"]["stages"]
    return {"wall_s": sum(s["wall_s"] for s in stages if s["label"] != "prepare"),
            "curve": curve(example, summary, rows), "steps": summary["results"]["time_steps"]}


def main():
    meniscus, outdir, jobs, work = command_line("rve_paths")
    t0 = time.time()
    groups = {packing_tag(e): e for e in reversed(EXAMPLES)}  # one preparation per distinct packing
    cells = run_cases(jobs, prepare, *[((t, s), meniscus, work, e, s) for t, e in groups.items()
                                       for s in range(SEEDS + FLOOR_SEEDS)])
    tests = []
    for e in EXAMPLES:
        cell = {s: cells[packing_tag(e), s] for s in range(SEEDS + FLOOR_SEEDS)}
        for s in range(SEEDS):
            tests += [(f"{e}/{f}/{s}", meniscus, work, e, cell[s], f, s) for f in FACTORS]
        for s in range(SEEDS, SEEDS + FLOOR_SEEDS):
            tests.append((f"{e}/floor/{s}", meniscus, work, e, cell[s], default_factor(e), s))
    # the longest first, so that the pool does not end on one long run
    tests.sort(key=lambda a: -(1.0 / float(a[5])) * (4 if a[3] == "cyclic_shear" else 1))
    done = run_cases(jobs, one, *tests)
    data = {"problem": "the RVE examples' own loading paths (examples/rve): the time-step factor of the loading "
                       "stages, every setting on the same three saved packings",
            "error_definition": "relative L2 of the mean curve of three packings against the reference's over the "
                                "common range, over the reference's largest |value| (error); peak_error: of the "
                                "largest |value|; end_error: of the last point",
            "reference": "time step factor %s; its refinement %s" % (REFERENCE, REFINED),
            "noise_floor": "the example's default factor on three other packings against the reference",
            "jobs": jobs, "examples": {}}
    for e in EXAMPLES:
        runs = {f: [done[f"{e}/{f}/{s}"] for s in range(SEEDS)] for f in FACTORS}
        runs["floor"] = [done[f"{e}/floor/{s}"] for s in range(SEEDS, SEEDS + FLOOR_SEEDS)]
        means = {k: mean_curve([r["curve"] for r in v]) for k, v in runs.items()}
        ref = means[REFERENCE]
        rows = []
        for k, v in runs.items():
            if k == REFERENCE:
                continue
            l2, peak, end = curve_errors(means[k], ref)
            rows.append({"setting": "noise_floor" if k == "floor" else "time_step_factor", "time_step_factor":
                         float(default_factor(e) if k == "floor" else k), "wall_s": sum(r["wall_s"] for r in v) / len(v),
                         "error": l2, "peak_error": peak, "end_error": end, "steps": [r["steps"] for r in v],
                         "curve": means[k]})
        floor = next(r["error"] for r in rows if r["setting"] == "noise_floor")
        sweep = [r for r in rows if r["setting"] == "time_step_factor" and r["time_step_factor"] != float(REFINED)]
        pts = [(r["wall_s"], r["error"]) for r in sweep]
        strict, resolved = pareto(pts), resolved_pareto(pts, floor)
        for i, r in enumerate(sweep):
            r["on_front"], r["on_resolved_front"] = i in strict, i in resolved
        data["examples"][e] = {"file": example_file(e), "default_time_step_factor": float(default_factor(e)),
                               "reference_wall_s": sum(r["wall_s"] for r in runs[REFERENCE]) / SEEDS,
                               "reference_curve": ref, "noise_floor": floor, "results": rows}
    data["sum_of_test_wall_s"] = sum(r["wall_s"] for r in done.values())
    publish(data, outdir, "speed_vs_error_rve_paths", report, t0)


def report(data, outdir):
    fig, axes = plt.subplots(2, len(EXAMPLES), figsize=(4.0 * len(EXAMPLES), 7.6))
    md = ["# Speed against error: the time step on the RVE examples' paths", "",
          data["problem"] + ". Reference: " + data["reference"] + "; noise floor: " + data["noise_floor"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one test (one of three packings), %d tests side by side "
          "(`benchmarks/run.sh speed_vs_error_rve_paths`; the tests add up to %.0f s)." % (
              data["jobs"], data["sum_of_test_wall_s"]), "",
          "![charts](speed_vs_error_rve_paths.png)", ""]
    for col, (e, d) in enumerate(data["examples"].items()):
        rows = d["results"]
        sweep = [r for r in rows if r["setting"] == "time_step_factor" and "on_front" in r]
        ax = axes[0][col]
        ax.plot([r["wall_s"] for r in sweep], [r["error"] for r in sweep], "o", color="0.4")
        for r in sweep:
            ax.annotate("%g" % r["time_step_factor"], (r["wall_s"], r["error"]), fontsize=7)
        front = sorted((r for r in sweep if r["on_front"]), key=lambda r: r["wall_s"])
        ax.plot([r["wall_s"] for r in front], [r["error"] for r in front], "-", color="C0", label="Pareto front")
        dflt = [r for r in sweep if r["time_step_factor"] == d["default_time_step_factor"]]
        ax.plot([r["wall_s"] for r in dflt], [r["error"] for r in dflt], "r*", ms=12, label="example's default")
        ax.axhline(d["noise_floor"], color="0.6", ls=":", label="noise floor")
        ax.set_xscale("log")
        ax.set_xlabel("wall time of one test [s]")
        ax.set_ylabel("relative L2 error [-]")
        ax.set_title(e)
        ax.legend(fontsize=7)
        ax = axes[1][col]
        mark = "o" if e == "isotropic" else None  # two stage ends, not a curve
        ax.plot(*zip(*d["reference_curve"]), "k-", lw=2, marker=mark, label="reference %s" % data["reference"].split(";")[0])
        for r in rows:
            if r["setting"] == "time_step_factor" and r["time_step_factor"] in (d["default_time_step_factor"], 0.3, 0.0125):
                ax.plot(*zip(*r["curve"]), "--", lw=1, marker=mark, label="factor %g" % r["time_step_factor"])
        ax.set_xlabel({"wetting_drying": "strain_xy of the last stage [-] (gamma / 2)",
                       "isotropic": "end of stage"}.get(e, "time since loading began [s]"))
        ax.set_ylabel({"cyclic_shear": "stress_xy [Pa] (tension positive)", "wetting_drying": "stress_xy [Pa] (tension positive)",
                       "isotropic": "volumetric strain [-] (extension positive)"}.get(e, "q [Pa] (compression positive)")
                      + ", mean of 3")
        ax.legend(fontsize=7)
        md += ["## " + e, "", "`%s`, default time-step factor %g; reference %.1f s per test; noise floor L2 %.3f." % (
                   d["file"], d["default_time_step_factor"], d["reference_wall_s"], d["noise_floor"]), "",
               "| setting | time-step factor | wall_s | L2 error | peak error | end error | strict front | front above the floor |",
               "|---|---|---|---|---|---|---|---|"]
        for r in sorted(rows, key=lambda r: (r["setting"] != "time_step_factor", r["time_step_factor"])):
            default = " (default)" if r["setting"] == "time_step_factor" and r["time_step_factor"] == d["default_time_step_factor"] else ""
            md.append("| %s%s | %g | %.2f | %.4f | %.4f | %.4f | %s | %s |" % (
                r["setting"] if r["time_step_factor"] != float(REFINED) or r["setting"] == "noise_floor" else "refinement of the reference",
                default, r["time_step_factor"], r["wall_s"], r["error"], r["peak_error"], r["end_error"],
                "yes" if r.get("on_front") else ("-" if "on_front" not in r else "no"),
                "yes" if r.get("on_resolved_front") else ("-" if "on_resolved_front" not in r else "no")))
        md.append("")
    write_png(fig, os.path.join(outdir, "speed_vs_error_rve_paths.png"), dpi=110)
    write_atomic(os.path.join(outdir, "speed_vs_error_rve_paths.md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
