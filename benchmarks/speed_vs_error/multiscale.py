#!/usr/bin/python3
"""Speed against error of the multiscale problem: the main job's wet biaxial test
(examples/bvp/biaxial_wet.prm: 8 DEM cells of 200 grains at w = 1 %, 300 Pa, axial strain 2 %).

Every setting is one `meniscus bvp` run (one rank) of that file with one knob changed from the
example's own settings (the sweep is around the default). The truth (TRUTH) has the DEM
settings of the default until 44328af, which refine those of the default until 92a4325 once
more, with the scaled-network tangent instead of the secant one; the refinement study is the sequence PREVIOUS
(the main job's settings until 6460bda) -> UNTIL_92A4325 -> TRUTH and the knobs' sweeps around
the truth (AROUND_TRUTH), which give the truth's own DEM error. The same packings are
used everywhere (the cells' seeds do not change), except for the particles-per-cell knob, whose
packings differ and whose error includes that sampling.
Error: the relative error of the peak deviator (error), and the relative L2 of the deviator
q(axial strain) over the common strain range, sampled every 1e-3 and divided by the truth's
peak. A run that stops before the end of the program (Newton at the noise floor) is marked
incomplete and kept off the Pareto front; its L2 error covers the range it reached.
The naive scheme of issue 7: every Gauss point runs its cell in every Newton iteration (no
reuse of unchanged increments, no tangent answers) and every update relaxes for a fixed number
of DEM steps (tolerances 0, so 'maximum relax steps' always run).

--dry: the same sweep around the default of the dry biaxial (examples/bvp/biaxial_dry.prm, the
main job's other half: the same cells without water), the knobs of DRY_KNOBS, against a truth of
its own (TRUTH on the dry file); written to speed_vs_error_multiscale_dry.*.

Usage: multiscale.py MENISCUS OUTDIR [--jobs N] [--work DIR] [--refinement | --only K1,K2 | --dry]   (two
runs at a time by default; wall_s is each run's own wall time from its summary.json; --work re-uses
the runs DIR holds; --only: the truth, the default and the rows of those KNOBS, written to
speed_vs_error_multiscale_only.*). Writes OUTDIR/speed_vs_error_multiscale.json (each setting with wall_s and error),
speed_vs_error_multiscale.md and speed_vs_error_multiscale.png; with --refinement, only the
truth and its refinements (REFINED_TRUTH): speed_vs_error_multiscale_refinement.json, .md, .png
(with --dry too: the dry truth's, speed_vs_error_multiscale_refinement_dry.*).
"""
import concurrent.futures
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report import fronts_with_floor, publish, write_png, write_atomic  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BASE = "examples/bvp/biaxial_wet.prm"
DRY_BASE = "examples/bvp/biaxial_dry.prm"
# The truth: the DEM knobs of the default until 92a4325 (UNTIL_92A4325) refined once more, the
# inertial number halved and the relaxation tolerance divided by three, with the scaled-network tangent
# and Newton to the example's tolerance. The default from then to 44328af had the truth's DEM
# settings and the secant tangent (and, from 2026-12-21, updates at twice the truth's time step);
# after 44328af it adds mass scaling, relaxation to 3e-3 over windows of 50, Newton 1e-2 and
# extrapolation (DIFFERS_FROM_TRUTH): its distance to the truth is what these change in the
# converged path, and the truth's own DEM error is what its refinement study (AROUND_TRUTH,
# REFINED_TRUTH) shows.
TRUTH = {
    ("DEM cells", "update time step factor"): "0",  # the updates at the preparation's step (0.1)
    ("DEM cells", "inertial number"): "1.25e-3",
    ("DEM cells", "relax stress tolerance"): "1e-3",
    ("DEM cells", "maximum relax steps"): "6000",
    ("DEM cells", "tangent"): "scaled-network",
    # Pinned at the values the truth has always run with, so that a default that changes them
    # (the combinations from the default are the candidates) leaves the truth where it is.
    ("DEM cells", "mass scaling"): "false",
    ("DEM cells", "relax window"): "100",
    ("DEM cells", "relax check interval"): "0",
    ("Newton", "relative tolerance"): "2e-3",
    ("Load stepping", "extrapolate"): "false",
}
# The default's entries a report states against the truth's (truth_versus_default).
DIFFERS_FROM_TRUTH = [("DEM cells", "mass scaling"), ("DEM cells", "relax stress tolerance"),
                      ("DEM cells", "relax window"), ("Newton", "relative tolerance"), ("Load stepping", "extrapolate")]
# The main job's settings until 44328af: the truth's DEM settings with the secant tangent and the
# updates at time-step factor 0.2 (the entries today's default changes).
UNTIL_44328AF = {
    ("DEM cells", "mass scaling"): "false",
    ("DEM cells", "relax stress tolerance"): "1e-3",
    ("Newton", "relative tolerance"): "2e-3",
    ("Load stepping", "extrapolate"): "false",
    ("DEM cells", "relax window"): "100",
}

# The main job's DEM settings from 6460bda to 92a4325 (the entries of UNTIL_44328AF as they were then).
UNTIL_92A4325 = {
    **UNTIL_44328AF,
    ("DEM cells", "update time step factor"): "0",  # the updates at the preparation's step (0.1)
    ("DEM cells", "inertial number"): "2.5e-3",
    ("DEM cells", "relax stress tolerance"): "3e-3",
    ("DEM cells", "maximum relax steps"): "3000",
    ("DEM cells", "tangent"): "scaled-network",
}
# The main job's settings until 6460bda (the 'default' of the first campaign).
PREVIOUS = {
    **UNTIL_44328AF,
    ("DEM cells", "update time step factor"): "0",  # the updates at the preparation's step (0.1)
    ("DEM cells", "inertial number"): "5e-3",
    ("DEM cells", "relax stress tolerance"): "1e-2",
    ("DEM cells", "maximum relax steps"): "500",
    ("DEM cells", "tangent"): "scaled-network",
    ("Newton", "relative tolerance"): "5e-3",
    ("Load stepping", "maximum step"): "0.2",
    ("Load stepping", "initial step"): "0.2",
    ("Load stepping", "minimum step"): "0.02",
}


def step(v):
    return {("Load stepping", "maximum step"): v, ("Load stepping", "initial step"): v,
            ("Load stepping", "minimum step"): str(float(v) / 10)}


# The parameter entry a knob sets (the knobs set one entry; load_step and skip_strain_tolerance more).
ENTRY = {
    "inertial_number": ("DEM cells", "inertial number"),
    "relax_stress_tolerance": ("DEM cells", "relax stress tolerance"),
    # the updates' time step (the default's is 0.2 since 2026-12-21, the truth's 0.1); until
    # 2026-12-21 this knob set the Numerics 'time step factor', which also prepares the packings
    # (other samples): the committed rows of 2026-12-16 are of that kind
    "time_step_factor": ("DEM cells", "update time step factor"),
    "newton_tolerance": ("Newton", "relative tolerance"),
    "tangent": ("DEM cells", "tangent"),
    "stagnation_tolerance": ("Newton", "stagnation tolerance"),
    "extrapolate": ("Load stepping", "extrapolate"),
    "tangent_answer_tolerance": ("DEM cells", "tangent answer tolerance"),
    "reuse_unchanged_increment": ("DEM cells", "reuse unchanged increment"),
    # every grain given the heaviest grain's mass during an update (the time step sqrt(m_max/m_min)
    # longer; the equilibrium does not depend on the masses, the dynamic path to it does), and the
    # relaxation checked over shorter windows: benchmarks/run.sh relaxation measures both on one cell
    "mass_scaling": ("DEM cells", "mass scaling"),
    "relax_window": ("DEM cells", "relax window"),
    # the same criterion (the change over a whole window) tested more often than once per window
    "relax_check_interval": ("DEM cells", "relax check interval"),
    "particles_per_cell": ("DEM cells/Packing", "number of grains"),
    # the default on another packing library (seed 11 instead of 1): the spread of the sampling
    # of 8 cells, the floor under any error a numerical knob can be resolved at
    "noise_floor": ("DEM cells/Packing", "seed"),
    # k_n [N/m]; stiffness number kappa = k_n / (p <D>) = 2020 at the default's 1000 N/m (the
    # packings are prepared with it, so, as for the cell size, they differ from the default's)
    "stiffness_number": ("DEM cells/Material", "normal stiffness"),
}


def setting(knob, value):
    """The overrides that set a knob to a value."""
    if knob == "load_step":
        return step(value)
    if knob == "skip_strain_tolerance":
        return {("DEM cells", "skip strain tolerance"): value, ("DEM cells", "skip error tolerance"): "1e-2"}
    if knob == "noise_floor":  # shown as seed_11, set as the seed 11
        return {ENTRY[knob]: value.removeprefix("seed_")}
    return {ENTRY[knob]: value}


# knob -> the values swept from the default (each the other side of the default's value, or both)
SWEPT = {
    "inertial_number": ("2.5e-3", "5e-3"),
    "relax_stress_tolerance": ("1e-3", "1e-2"),
    "time_step_factor": ("0.3", "0.1", "0.05"),
    "newton_tolerance": ("2e-3", "5e-3", "3e-2"),
    "load_step": ("0.2", "0.05"),
    "tangent": ("network", "perturbation", "scaled-network"),
    "stagnation_tolerance": ("1e-2",),
    "extrapolate": ("false",),
    "tangent_answer_tolerance": ("1e-5", "1e-4"),
    "reuse_unchanged_increment": ("false",),
    "skip_strain_tolerance": ("1e-3",),
    "mass_scaling": ("false",),
    "relax_window": ("100", "25"),
    "relax_check_interval": ("10",),
    "particles_per_cell": ("100", "400"),
    "noise_floor": ("seed_11",),
    "stiffness_number": ("300", "3000"),
}

# knob -> list of (value shown, overrides of the default)
KNOBS = {knob: [(v, setting(knob, v)) for v in values] for knob, values in SWEPT.items()}
KNOBS.update({
    "previous_default": [("", PREVIOUS), ("until_92a4325", UNTIL_92A4325), ("until_44328af", UNTIL_44328AF)],
    # Cheap knobs together (errors of separate knobs need not add up), from the default until
    # 92a4325 (the campaign that found the secant tangent; those runs are kept as they were) ...
    "combined": [(v, {**UNTIL_92A4325, **o}) for v, o in [
        ("relax_3e-2+newton_1e-2", {("DEM cells", "relax stress tolerance"): "3e-2",
                                    ("Newton", "relative tolerance"): "1e-2"}),
        ("relax_3e-2+newton_1e-2+step_0.2", {("DEM cells", "relax stress tolerance"): "3e-2",
                                             ("Newton", "relative tolerance"): "1e-2", **step("0.2")}),
        # the three Newton devices of the biaxial_512 case together
        ("secant+stagnation_1e-2+extrapolate", {("DEM cells", "tangent"): "secant",
                                                ("Newton", "stagnation tolerance"): "1e-2",
                                                ("Load stepping", "extrapolate"): "true"}),
        ("relax_3e-2+newton_1e-2+secant+extrapolate", {("DEM cells", "relax stress tolerance"): "3e-2",
                                                        ("Newton", "relative tolerance"): "1e-2",
                                                        ("DEM cells", "tangent"): "secant",
                                                        ("Load stepping", "extrapolate"): "true"})]],
    # ... and from the default until 44328af (these found today's default: the last is it)
    "combined_from_default": [(v, {**UNTIL_44328AF, **o}) for v, o in [
        ("relax_3e-3+newton_1e-2+extrapolate", {("DEM cells", "relax stress tolerance"): "3e-3",
                                                ("Newton", "relative tolerance"): "1e-2",
                                                ("Load stepping", "extrapolate"): "true"}),
        ("mass_scaling+relax_window_50", {("DEM cells", "mass scaling"): "true",
                                          ("DEM cells", "relax window"): "50"}),
        ("mass_scaling+relax_window_50+check_10", {("DEM cells", "mass scaling"): "true",
                                                   ("DEM cells", "relax window"): "50",
                                                   ("DEM cells", "relax check interval"): "10"}),
        ("mass_scaling+relax_3e-3+newton_1e-2+extrapolate", {("DEM cells", "mass scaling"): "true",
                                                             ("DEM cells", "relax stress tolerance"): "3e-3",
                                                             ("Newton", "relative tolerance"): "1e-2",
                                                             ("Load stepping", "extrapolate"): "true"})]],
    # at the DEM fidelity of the default until 92a4325, coarser than today's: the naive runs are
    # the cheaper for it, and the speed-up over them a lower bound
    "naive": [(v, {**UNTIL_92A4325,
                   ("DEM cells", "reuse unchanged increment"): "false",
                   ("DEM cells", "relax stress tolerance"): "0",
                   ("DEM cells", "relax unbalanced force tolerance"): "0",
                   ("DEM cells", "maximum relax steps"): v}) for v in ("1000", "3000")],
})


# The knobs of the dry study (--dry): the numerical knobs of the wet sweep around the default, its
# combinations from the default until 44328af (whether the wet study's fastest settings hold dry
# too) with the former defaults, and the noise floor. The wet study's other combinations and its
# naive scheme are not repeated; nor is the sweep around the truth, whose DEM settings are those
# of the default until 44328af.
DRY_KNOBS = ["inertial_number", "relax_stress_tolerance", "time_step_factor", "newton_tolerance", "load_step",
             "tangent", "stagnation_tolerance", "extrapolate", "tangent_answer_tolerance",
             "reuse_unchanged_increment", "skip_strain_tolerance", "mass_scaling", "relax_window",
             "relax_check_interval", "previous_default", "combined_from_default", "noise_floor"]

# Knobs that change the packings (another sample, not a numerical error): shown, kept off the fronts.
SAMPLING_KNOBS = ("particles_per_cell", "stiffness_number", "noise_floor")


# The issue's sweep: each knob changed alone with the others at the reference (TRUTH). The
# knobs TRUTH refines are swept back to the default's value and beyond; the others as above.
AROUND_TRUTH = {
    "inertial_number": ["2.5e-3", "5e-3"],
    "relax_stress_tolerance": ["3e-3", "1e-2"],
    "time_step_factor": ["0.2"],
    "newton_tolerance": ["1e-2"],
    "load_step": ["0.2"],
    "tangent": ["network", "secant"],
    "extrapolate": ["true"],
    "stagnation_tolerance": ["1e-2"],
    "tangent_answer_tolerance": ["1e-5"],
    "skip_strain_tolerance": ["1e-3"],
    "mass_scaling": ["true"],
    "relax_window": ["50"],
}


# The refinement study of the truth itself: each DEM and load-stepping knob one notch finer than
# the truth's, the others at the truth's. The truth's distance to these runs is its own error in
# that knob (the sweeps above only show how the error falls toward it). Newton is not refined:
# the cells' relaxation noise (~1e-3 of p) is what bounds its tolerance (biaxial_wet.prm).
REFINED_TRUTH = {
    "inertial_number": ("6.25e-4", {("DEM cells", "inertial number"): "6.25e-4"}),
    "relax_stress_tolerance": ("3e-4", {("DEM cells", "relax stress tolerance"): "3e-4",
                                        ("DEM cells", "maximum relax steps"): "18000"}),
    # the updates' time step ('update time step factor'; the Numerics one also prepares the
    # packings). The relaxation window and its cap are counted in DEM steps: the finer step keeps
    # them in physical time (twice the steps), or the refinement would also relax the cells less.
    "time_step_factor": ("0.05", {("DEM cells", "update time step factor"): "0.05",
                                  ("DEM cells", "relax window"): "200", ("DEM cells", "maximum relax steps"): "12000"}),
    # not a refinement: the Numerics time step factor also prepares the packing library, so this
    # run has other packings (the sampling of 8 cells, not a numerical error)
    "preparation_time_step_factor": ("0.05", {("DEM cells/Numerics", "time step factor"): "0.05"}),
    "load_step": ("0.05", step("0.05")),
}


def around_truth_cases():
    """(name, knob, value, overrides) of the sweep with the others at the reference."""
    cases = []
    for knob, values in AROUND_TRUTH.items():
        for value in values:
            ov = setting(knob, value)
            merged = dict(TRUTH)
            merged.update(ov)
            cases.append((f"ref_{knob}_{value}", "ref:" + knob, value, merged))
    return cases


# What every study run of a bvp file sets beyond its knobs: no VTU, no progress lines.
BVP_QUIET = {("Output", "vtu interval"): "0", ("Output", "verbose"): "false"}


def prm_text(outdir, overrides, base=BASE, quiet=BVP_QUIET):
    """The base file, then the output directory, `quiet` and the overrides appended (a later
    'set' of an entry wins)."""
    text = open(base).read()
    extra = {("", "output directory"): outdir, **quiet}
    extra.update(overrides)
    for (section, entry), value in extra.items():
        parts = [p for p in section.split("/") if p]
        text += "".join(f"subsection {p}\n" for p in parts) + f"set {entry} = {value}\n" + "end\n" * len(parts)
    return text


def parameters(text):
    """The entries a parameter file sets, {(subsection path, entry): value}; a later 'set' of an
    entry wins, comments and layout do not count."""
    path, entries = [], {}
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line.startswith("subsection "):
            path.append(" ".join(line.split()[1:]))
        elif line == "end":
            path.pop()
        elif line.startswith("set "):
            entry, _, value = line[4:].partition("=")
            entries[("/".join(path), " ".join(entry.split()))] = value.strip()
    return entries


_defaults = {}


def effective_parameters(meniscus, text, command="bvp"):
    """Every parameter the run uses: the program's defaults ('meniscus COMMAND --print-parameters')
    with the file's entries over them. Two files that differ in comments, or in entries set to
    the default's value, describe the same run."""
    if (meniscus, command) not in _defaults:
        p = subprocess.run([meniscus, command, "--print-parameters"], capture_output=True, text=True, check=True)
        _defaults[meniscus, command] = parameters(p.stdout)
    return {**_defaults[meniscus, command], **parameters(text)}


def run_meniscus(meniscus, work, name, overrides, base=BASE, command="bvp", quiet=BVP_QUIET):
    """One run (meniscus COMMAND) of BASE with the overrides, in WORK/NAME, skipped if WORK
    already holds its complete results for the same effective parameters (re-analysis; a build
    with other defaults is not detected). Returns (summary, history rows)."""
    out = os.path.join(work, name)
    prm = out + ".prm"
    text = prm_text(out, overrides, base, quiet)
    summary_file = os.path.join(out, "summary.json")
    same = (os.path.exists(summary_file) and os.path.exists(prm) and
            effective_parameters(meniscus, open(prm).read(), command) == effective_parameters(meniscus, text, command))
    if not same:
        # the old results go first: a run that fails must not leave them beside its parameters
        if os.path.exists(summary_file):
            os.remove(summary_file)
        with open(prm, "w") as f:
            f.write(text)
        p = subprocess.run([meniscus, command, prm], capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{name}: meniscus {command} failed ({p.returncode}):\n{p.stdout[-2000:]}{p.stderr[-2000:]}")
    return json.load(open(summary_file)), list(csv.DictReader(open(os.path.join(out, "history.csv"))))


def run(meniscus, work, name, overrides, base=BASE):
    summary, rows = run_meniscus(meniscus, work, name, overrides, base)
    curve = [(float(r["axial_strain [-]"]), float(r["deviator_stress [Pa]"])) for r in rows]
    results = summary["results"]
    return {"name": name, "wall_s": summary["wall_time_s"], "curve": curve, "completed": bool(results["completed"]),
            "newton_iterations": results["newton_iterations"], "steps": results["steps"],
            "cutbacks": results["cutbacks"]}


def interpolate(curve, x):
    pts = [(0.0, 0.0)] + curve
    x = min(x, pts[-1][0])  # a sample a rounding error past the end
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y1
    return None


def errors(curve, ref):
    peak_ref = max(q for _, q in ref)
    end = min(curve[-1][0], ref[-1][0])
    xs = [k * 1e-3 for k in range(1, int(end / 1e-3 + 1e-9) + 1)]
    diff = [(interpolate(curve, x) - interpolate(ref, x)) ** 2 for x in xs]
    l2 = (sum(diff) / len(diff)) ** 0.5 / peak_ref if diff else float("nan")
    # the deviator at the end of the common range: the residual strength of the test (2 %)
    final = abs(interpolate(curve, end) - interpolate(ref, end)) / peak_ref
    return l2, abs(max(q for _, q in curve) - peak_ref) / peak_ref, final


def command_line(study):
    """MENISCUS OUTDIR [--jobs N] [--work DIR] -> (meniscus, outdir, jobs, work). --work DIR: run
    there, and re-use the runs it already holds (same parameter file)."""
    meniscus, outdir = sys.argv[1], sys.argv[2]
    jobs = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv else 2
    work = sys.argv[sys.argv.index("--work") + 1] if "--work" in sys.argv else tempfile.mkdtemp(
        prefix=f"speed_vs_error_{study}.")
    os.makedirs(work, exist_ok=True)
    return meniscus, outdir, jobs, work


def run_cases(jobs, fn, *args_of_name):
    """{name: fn(*args)} for each (name, *args) of args_of_name, `jobs` calls at a time."""
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {a[0]: pool.submit(fn, *a[1:]) for a in args_of_name}
        return {name: f.result() for name, f in futures.items()}


def variant(dry):
    """(base file, run-name tag, label) of the wet or the dry biaxial: the dry runs carry their
    own names, so that one --work directory can hold both studies."""
    return (DRY_BASE, "dry_", "dry") if dry else (BASE, "", "wet")


def refinement(meniscus, outdir, jobs, work, dry=False):
    """The truth against each of its refinements (REFINED_TRUTH), on the same packings; writes
    speed_vs_error_multiscale_refinement(_dry).json, .md and a chart of the curves. dry: the
    truth of the dry study (the same settings on the dry biaxial)."""
    cases = [("truth", "truth", "", TRUTH)] + [
        (f"refined_{knob}_{value}", "refined:" + knob, value, {**TRUTH, **ov}) for knob, (value, ov) in REFINED_TRUTH.items()]
    base, tag, label = variant(dry)
    prefix = "speed_vs_error_multiscale_refinement" + ("_dry" if dry else "")
    t0 = time.time()
    done = run_cases(jobs, run, *[(name, meniscus, work, tag + name, ov, base) for name, _, _, ov in cases])
    truth = done["truth"]
    truth_peak_strain = max(truth["curve"], key=lambda p: p[1])[0]
    rows = []
    for name, knob, value, _ in cases[1:]:
        r = done[name]
        # the truth's error, measured against the finer run (the finer run is the reference here)
        l2, peak, final = errors(truth["curve"], r["curve"])
        # A finer run that stopped early has a peak to compare with only if it got past the
        # truth's peak and its own largest deviator is not where it stopped; its L2 and end
        # errors cover the range it reached.
        q = [v for _, v in r["curve"]]
        peaked = r["completed"] or (r["curve"][-1][0] > truth_peak_strain and q.index(max(q)) < len(q) - 1)
        rows.append({"name": name, "knob": knob, "value": value, "wall_s": r["wall_s"],
                     "truth_peak_error": peak if peaked else None, "truth_l2_error": l2, "truth_final_error": final,
                     "peak_deviator_Pa": max(q), "completed": r["completed"],
                     "final_axial_strain": r["curve"][-1][0], "steps": r["steps"], "cutbacks": r["cutbacks"],
                     "newton_iterations": r["newton_iterations"], "curve": r["curve"]})
    data = {"problem": "refinement of the truth of speed_vs_error_multiscale%s (examples/bvp/biaxial_%s.prm with "
                       "the truth's settings): each knob one notch finer, the others at the truth's" % (
                           " --dry" if dry else "", label), "label": label,
            "error_definition": "the truth's errors against each finer run: relative error of the peak deviator "
                                "(truth_peak_error), relative L2 of q(axial strain) over the common range over the "
                                "finer run's peak (truth_l2_error), the deviator at the end of the common range "
                                "(truth_final_error)",
            "truth": {"wall_s": truth["wall_s"], "peak_deviator_Pa": max(q for _, q in truth["curve"]),
                      "completed": truth["completed"], "steps": truth["steps"], "curve": truth["curve"]},
            "jobs": jobs, "sum_of_run_wall_s": truth["wall_s"] + sum(r["wall_s"] for r in rows), "results": rows}
    publish(data, outdir, prefix, lambda d, o: refinement_report(d, o, prefix), t0)


def refinement_report(data, outdir, prefix="speed_vs_error_multiscale_refinement"):
    truth, rows, jobs = data["truth"], data["results"], data["jobs"]
    label = data.get("label", "wet")  # the refinement stored before --dry is of the wet truth
    truth_peak_strain = max(truth["curve"], key=lambda p: p[1])[0]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(*zip(*truth["curve"]), "k-", lw=2, label="truth")
    for r in rows:
        ax.plot(*zip(*r["curve"]), "--", lw=1, label="%s %s" % (r["knob"], r["value"]))
    ax.set_xlabel("axial strain [-] (compression positive)")
    ax.set_ylabel("deviator q = sigma_1 - sigma_3 [Pa] (compression positive)")
    ax.set_title(label + " biaxial (8 DEM cells): the truth and its refinements")
    ax.legend(fontsize=7)
    write_png(fig, os.path.join(outdir, prefix + ".png"))
    md = ["# Refinement of the multiscale truth" + (" (dry)" if label == "dry" else ""), "", data["problem"] + ".", "",
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, %d runs side by side "
          "(benchmarks/speed_vs_error/multiscale.py --refinement%s)." % (jobs, " --dry" if label == "dry" else ""), "",
          "Truth: peak deviator %.1f Pa at %.4g axial strain, %.0f s. A finer run that stopped early (Newton "
          "could not meet its tolerance and the step fell below the minimum) has its peak compared only if it "
          "got past the truth's peak and turned down." % (
              data["truth"]["peak_deviator_Pa"], truth_peak_strain, truth["wall_s"]), "",
          "![refinement](%s.png)" % prefix, "",
          "| finer knob | value | wall_s | its peak q [Pa] | truth's peak error | truth's L2 error | truth's end error | steps | complete |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['knob'][len('refined:'):]} | {r['value']} | {r['wall_s']:.0f} | {r['peak_deviator_Pa']:.1f} | "
                  f"{'-' if r['truth_peak_error'] is None else format(r['truth_peak_error'], '.4f')} | {r['truth_l2_error']:.4f} | {r['truth_final_error']:.4f} | {r['steps']} | "
                  f"{'yes' if r['completed'] else 'no (' + format(r['final_axial_strain'], '.4f') + ')'} |")
    write_atomic(os.path.join(outdir, prefix + ".md"), "\n".join(md) + "\n")


def main():
    meniscus, outdir, jobs, work = command_line("multiscale")
    if "--refinement" in sys.argv:
        if "--only" in sys.argv:
            sys.exit("--refinement and --only: choose one (--refinement runs the truth's refinements)")
        return refinement(meniscus, outdir, jobs, work, dry="--dry" in sys.argv)
    dry = "--dry" in sys.argv
    if dry and "--only" in sys.argv:
        sys.exit("--dry and --only: choose one (--dry runs the knobs of DRY_KNOBS)")
    cases = [("truth", "truth", "", TRUTH), ("default", "default", "", {})]
    for knob, values in KNOBS.items():
        if dry and knob not in DRY_KNOBS:
            continue
        for value, overrides in values:
            cases.append((f"{knob}_{value}", knob, value, overrides))
    if not dry:
        cases += around_truth_cases()
    # --only K1,K2: the truth, the default and those knobs' rows alone, in one campaign of their
    # own (speed_vs_error_multiscale_only.*), so that their errors and times compare with each
    # other and not with runs of another build or hour
    only = sys.argv[sys.argv.index("--only") + 1].split(",") if "--only" in sys.argv else None
    if only:
        unknown = [k for k in only if k not in KNOBS]
        if unknown:
            sys.exit(f"--only: unknown knob(s) {', '.join(unknown)}; allowed: {', '.join(KNOBS)}")
        cases = [c for c in cases if c[1] in ("truth", "default") or c[1].removeprefix("ref:") in only]
    prefix = "speed_vs_error_multiscale" + ("_only" if only else "") + ("_dry" if dry else "")
    base, tag, label = variant(dry)
    t0 = time.time()
    done = run_cases(jobs, run, *[(name, meniscus, work, tag + name, ov, base) for name, _, _, ov in cases])
    ref = done["truth"]["curve"]
    peak_ref = max(q for _, q in ref)
    results = []
    for name, knob, value, _ in cases:
        r = done[name]
        l2, peak, final = errors(r["curve"], ref)
        results.append({"name": name, "knob": knob, "value": value, "wall_s": r["wall_s"], "error": peak,
                        "peak_error": peak, "l2_error": l2, "final_error": final,
                        "peak_deviator_Pa": max(q for _, q in r["curve"]),
                        "peak_axial_strain": max(r["curve"], key=lambda p: p[1])[0],
                        "completed": r["completed"], "final_axial_strain": r["curve"][-1][0],
                        "steps": r["steps"], "cutbacks": r["cutbacks"], "newton_iterations": r["newton_iterations"]})
    by = {r["name"]: r for r in results}
    fastest_ok = min((r for r in results if r["knob"] not in ("truth", "naive", *SAMPLING_KNOBS)
                      and r["completed"] and r["peak_error"] <= 0.02), key=lambda r: r["wall_s"], default=None)
    naive = by.get("naive_3000")
    problem = ("dry biaxial, examples/bvp/biaxial_dry.prm (8 DEM cells of 200 grains, w = 0, 300 Pa)" if dry else
               "wet biaxial, examples/bvp/biaxial_wet.prm (8 DEM cells of 200 grains, w = 1 %, 300 Pa)")
    data = {"problem": problem, "label": label,
            "error_definition": "relative error of the peak deviator against the truth run (error); relative L2 "
                                "of q(axial strain) over the common range, sampled every 1e-3, over the truth's peak (l2_error); "
                                "the deviator's error at the end of the common range, over the truth's peak (final_error: the "
                                "residual strength at 2 % for a complete run)",
            "truth_peak_deviator_Pa": peak_ref, "jobs": jobs,
            "sum_of_run_wall_s": sum(r["wall_s"] for r in results),
            "speedup_at_2pct_over_naive": (naive["wall_s"] / fastest_ok["wall_s"]) if fastest_ok and naive else None,
            "fastest_within_2pct": fastest_ok["name"] if fastest_ok else None, "only": only, "results": results}
    # what the report says of the default's updates is read from the default's own run (the
    # campaigns stored before 2026-12-21 do not carry it: their default ran at the truth's 0.1)
    default_prm = effective_parameters(meniscus, open(os.path.join(work, tag + "default.prm")).read())
    data["default_update_time_step_factor"] = default_prm[("DEM cells", "update time step factor")]
    # the entries in which the default differs from the truth beyond the tangent and the updates'
    # time step (the campaigns stored before these were written had the truth's values there)
    if default_prm[("DEM cells", "mass scaling")] == "true":
        data["default_settings"] = {f"{s}/{e}": default_prm[s, e] for s, e in DIFFERS_FROM_TRUTH}
    publish(data, outdir, prefix, lambda d, o: report(d, o, prefix), t0)


def chart(rows, numeric, front, title, path):
    fig, ax = plt.subplots(figsize=(6.8, 4.8))
    knobs = sorted({r["knob"] for r in rows})
    markers = {k: "osD^v<>phH*XdP8"[i % 15] for i, k in enumerate(knobs)}  # repeats: colours differ
    for k in knobs:
        ks = [r for r in rows if r["knob"] == k]
        ax.scatter([r["wall_s"] for r in ks], [max(r["peak_error"], 1e-4) for r in ks], marker=markers[k],
                   label=k, s=90 if k == "default" else 30)
        for r in ks:
            label = r["value"] + ("" if r["completed"] else " (stopped)")
            if label:
                ax.annotate(label, (r["wall_s"], max(r["peak_error"], 1e-4)), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    fr = sorted((r for r in numeric if r["name"] in front), key=lambda r: r["wall_s"])
    ax.plot([r["wall_s"] for r in fr], [max(r["peak_error"], 1e-4) for r in fr], "k--", lw=0.8, label="Pareto front")
    ax.axhline(0.02, color="grey", lw=0.6, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run [s] (one rank)")
    ax.set_ylabel("relative error of the peak deviator [-]")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    write_png(fig, path)


def same_answer(r):
    """Runs whose answers agree in every figure are one computation whatever their settings say
    (a switch that never acted, or the default met again in another sweep): their wall times
    differ by the machine's noise only."""
    return (r["peak_deviator_Pa"], r["l2_error"], r["final_error"], r["steps"], r["newton_iterations"])


def fronts(rows, floor=None):
    """Pareto fronts (peak error, L2 error) over the numerical knobs of complete runs (the
    SAMPLING_KNOBS change the packings, so they are shown but kept off the front), and with the
    noise-floor row `floor` the same fronts ignoring differences below its errors (else None).
    Runs of one computation (same_answer) stand at the fastest of their wall times, so that timing
    noise between them decides nothing."""
    numeric = [r for r in rows if r["knob"] not in SAMPLING_KNOBS and r["completed"]]
    fastest = {}
    for r in numeric:
        fastest[same_answer(r)] = min(fastest.get(same_answer(r), r["wall_s"]), r["wall_s"])
    wall = [fastest[same_answer(r)] for r in numeric]
    front, resolved = fronts_with_floor(numeric, "peak_error", floor and floor["peak_error"], 1e-4, wall)
    front_l2, resolved_l2 = fronts_with_floor(numeric, "l2_error", floor and floor["l2_error"], 1e-4, wall)
    return numeric, front, front_l2, resolved, resolved_l2


def table(rows, front, front_l2):
    md = ["| setting | knob | value | wall_s | peak error | L2 error | end error | peak q [Pa] | steps | cut-backs | Newton its | complete | front (peak) | front (L2) |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['name']} | {r['knob']} | {r['value']} | {r['wall_s']:.1f} | {r['peak_error']:.4f} | "
                  f"{r['l2_error']:.4f} | {r['final_error']:.4f} | {r['peak_deviator_Pa']:.1f} | {r['steps']} | {r['cutbacks']} | "
                  f"{r['newton_iterations']} | {'yes' if r['completed'] else 'no (' + format(r['final_axial_strain'], '.4f') + ')'} | "
                  f"{'yes' if r['name'] in front else ''} | {'yes' if r['name'] in front_l2 else ''} |")
    return md


def truth_versus_default(data):
    """What the truth is, said against the default the campaign ran."""
    updates = data.get("default_update_time_step_factor")
    settings = data.get("default_settings")
    if not settings:  # the default until 44328af: the truth's DEM settings, another tangent
        return ("The truth has the default's DEM settings (a refinement of the DEM settings "
                "used until 92a4325, previous_default_until_92a4325" + (
                    "; its updates at the preparation's time step 0.1, the default's at time-step factor %s" % updates
                    if updates not in (None, "0") else "") + ") with the scaled-network tangent instead of the "
                "secant one: the default's error is what its tangent changes in the converged path")
    s = {k.split("/")[-1]: v for k, v in settings.items()}
    return ("The truth (a refinement of the DEM settings used until 92a4325, previous_default_until_92a4325) has the "
            "scaled-network tangent, updates at the preparation's time step 0.1, relaxation to %s of p over windows "
            "of %s steps, no mass scaling, Newton %s and no extrapolation; the default until 44328af "
            "(previous_default_until_44328af) differed from it in its tangent (secant) and updates (0.2) only. The "
            "default has the secant tangent, updates at time-step factor %s, mass scaling %s, relaxation to %s over "
            "windows of %s, Newton %s, extrapolation %s: its error is what these change in the converged path" % (
                TRUTH["DEM cells", "relax stress tolerance"], TRUTH["DEM cells", "relax window"],
                TRUTH["Newton", "relative tolerance"], updates, s["mass scaling"], s["relax stress tolerance"],
                s["relax window"], s["relative tolerance"], s["extrapolate"]))


def report(data, outdir, prefix="speed_vs_error_multiscale"):
    # around the default (what a user changes from the example) and around the reference
    rows = [r for r in data["results"] if r["knob"] != "truth" and not r["knob"].startswith("ref:")]
    ref_rows = [r for r in data["results"] if r["knob"] == "truth" or r["knob"].startswith("ref:")]
    label = data.get("label", "wet")  # the JSONs written before --dry are all of the wet biaxial
    by = {r["name"]: r for r in data["results"]}
    floor = by.get("noise_floor_seed_11")
    numeric, front, front_l2, resolved, resolved_l2 = fronts(rows, floor)
    chart(rows, numeric, front, label + " biaxial (8 DEM cells): each knob from the default",
          os.path.join(outdir, prefix + ".png"))
    ref_numeric, ref_front, ref_front_l2, _, _ = fronts(ref_rows)
    if len(ref_rows) > 1:
        chart(ref_rows, ref_numeric, ref_front, label + " biaxial (8 DEM cells): each knob from the reference",
              os.path.join(outdir, prefix + "_reference.png"))
    md = ["# Speed against error: the multiscale %s biaxial" % label + (", knobs %s alone" % ", ".join(data["only"])
                                                                 if data.get("only") else ""), "", data["problem"] + ".", "",
          *(["A campaign of its own (`--only %s`): the truth, the default and these knobs, run together; the "
             "full study is [speed_vs_error_multiscale.md](speed_vs_error_multiscale.md)." % ",".join(data["only"]), ""]
            if data.get("only") else []),
          "Error: " + data["error_definition"] + ". wall_s: one run on one rank, two runs side by side on this "
          "shared 2-core machine (ratios within the campaign are what counts). Each knob is changed alone from "
          "the example's default. " + truth_versus_default(data) + ", and the truth's own "
          + ("DEM error is what the sweep around it (second table) shows" if label == "wet" else
             "DEM error is what its refinement on this file shows (--refinement --dry; the sweep around the "
             "truth is run on the wet biaxial, whose truth has the same DEM settings)") + " (benchmarks/speed_vs_error/multiscale.py). "
          "Runs whose answers agree in every figure (a switch that never acted) are one computation and stand on "
          "the fronts at the fastest of their wall times.",
          "", f"Truth: peak deviator {data['truth_peak_deviator_Pa']:.1f} Pa, {by['truth']['wall_s']:.0f} s. "
          f"Default: peak {by['default']['peak_deviator_Pa']:.1f} Pa ({100 * by['default']['peak_error']:.2f} %, "
          f"L2 {100 * by['default']['l2_error']:.2f} %), {by['default']['wall_s']:.0f} s, "
          f"{'on' if 'default' in front else 'not on'} the Pareto front of the peak error, "
          f"{'on' if 'default' in front_l2 else 'not on'} that of the L2 error.", ""]
    t = by["truth"]
    if not t["completed"]:
        md += [f"The truth stopped at an axial strain of {t['final_axial_strain']:g} (Newton could not meet its "
               f"tolerance and the step fell below the minimum): the L2 and end errors cover [0, "
               f"{t['final_axial_strain']:g}]"
               + (f"; its peak, at {t['peak_axial_strain']:g}, is inside that range." if "peak_axial_strain" in t
                  else "."), ""]
    if floor:
        md += [f"Noise floor (the default on packing seed 11 instead of 1, another sample of 8 cells): peak "
               f"{floor['peak_deviator_Pa']:.1f} Pa, {100 * floor['peak_error']:.2f} % from the truth (L2 "
               f"{100 * floor['l2_error']:.2f} %): a knob whose error is below this is not resolved by this "
               f"problem. On the fronts that ignore differences below the floor, the default is "
               f"{'on' if 'default' in resolved else 'not on'} that of the peak error and "
               f"{'on' if 'default' in resolved_l2 else 'not on'} that of the L2 error.", ""]
    n = by.get("naive_3000", {})
    md += [] if not n else [f"Naive scheme (every point runs DEM in every Newton iteration, a fixed 3000 relaxation steps, the "
           f"DEM fidelity of the default until 92a4325 otherwise, coarser than today's): {n['wall_s']:.0f} s, peak error {100 * n['peak_error']:.1f} %"
           + ("." if n["completed"] else f", and it stopped at an axial strain of {n['final_axial_strain']:g} "
              "(its step fell below the minimum) instead of 0.02.")]
    if data["fastest_within_2pct"] and n:
        f = by[data["fastest_within_2pct"]]
        md += [f"Fastest complete setting within 2 % of the truth's peak: {f['name']}, {f['wall_s']:.1f} s, "
               f"{data['speedup_at_2pct_over_naive']:.1f}x less wall time than the naive scheme"
               + ("." if n["completed"] else " took to where it stopped (a lower bound of the speed-up).")]
    md += ["", "## Each knob changed from the example's default", "",
           "![pareto](%s.png)" % prefix, ""]
    md += table([by["truth"]] + rows, front, front_l2)
    if len(ref_rows) > 1:
        md += ["", "## Each knob changed with the others at the reference", "",
               "The same knobs, each changed alone from the truth's settings (the sweep the issue asks for): "
               "the error of one knob without the default's other approximations.", "",
               "![pareto](%s_reference.png)" % prefix, ""]
        md += table(ref_rows, ref_front, ref_front_l2)
    refined = "speed_vs_error_multiscale_refinement" + ("_dry" if label == "dry" else "") + ".md"
    if os.path.exists(os.path.join(outdir, refined)):
        md += ["", "The truth against each knob one notch finer (its own error, `--refinement%s`): [%s](%s)." % (
            " --dry" if label == "dry" else "", refined, refined)]
    write_atomic(os.path.join(outdir, prefix + ".md"), "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
