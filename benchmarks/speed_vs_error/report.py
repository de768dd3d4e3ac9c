#!/usr/bin/python3
"""Speed-against-error report of benchmarks/results/speed_vs_error.json.

Writes, next to the JSON: speed_vs_error_<problem>.png (a Pareto chart per problem: wall time
of one cell test against its error, every setting, the default marked, the Pareto front drawn),
speed_vs_error_<problem>_curves.png (the reference's tau(gamma), its refinements' and the
default's) and speed_vs_error.md (the tables, the noise floor, which settings are on the front,
the refinement of the reference).
Usage: report.py RESULTS.json OUTDIR
"""
import json
import os
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def write_atomic(path, text):
    """Write text to path through a temporary file and a rename: never a half-written file."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def publish(data, outdir, stem, report, t0):
    """OUTDIR/STEM.json (atomically), then report(data, outdir) for the Markdown and charts."""
    os.makedirs(outdir, exist_ok=True)
    path = os.path.join(outdir, stem + ".json")
    write_atomic(path, json.dumps(data, indent=1))
    report(data, outdir)
    print(f"wrote {path} ({time.time() - t0:.0f} s)")


def interpolate(c, x):
    """y of the piecewise linear curve c [(x, y), ...] (x rising) at x, held beyond its ends."""
    for (x0, y0), (x1, y1) in zip(c, c[1:]):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y1
    return c[-1][1] if x >= c[-1][0] else c[0][1]


def mean_curve(curves, n=100):
    """The mean of curves on n points of their common x range (x rising along each curve: the
    time, or the monotonic shear strain of the last stage)."""
    lo = max(c[0][0] for c in curves)
    hi = min(c[-1][0] for c in curves)
    xs = [lo + (hi - lo) * k / (n - 1) for k in range(n)]
    return [(x, sum(interpolate(c, x) for c in curves) / len(curves)) for x in xs]


def curve_errors(c, ref):
    """(L2, peak, end) errors of curve c against ref over 100 points of their common x range,
    each over the largest |y| of ref: the RMS difference, that of the largest |y|, the last point's."""
    scale = max(abs(y) for _, y in ref)
    lo, hi = max(c[0][0], ref[0][0]), min(c[-1][0], ref[-1][0])
    xs = [lo + (hi - lo) * k / 99 for k in range(100)]
    d = [interpolate(c, x) - interpolate(ref, x) for x in xs]
    l2 = (sum(v * v for v in d) / len(d)) ** 0.5 / scale
    peak = abs(max(abs(y) for _, y in c) - scale) / scale
    return l2, peak, abs(d[-1]) / scale


def pareto(points):
    """Indices of the points no other point beats in both wall time and error."""
    front = []
    for i, (t, e) in enumerate(points):
        dominated = any(
            (t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i
        )
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def resolved_pareto(points, floor):
    """Indices of the points that no other point beats by more than the noise floor: a point is
    dominated only by one at most as slow whose error is lower by more than `floor` (differences
    below the floor are not resolved by the ensemble, so they rank nothing)."""
    return sorted((i for i, (t, e) in enumerate(points)
                   if not any(t2 <= t and e2 < e - floor for j, (t2, e2) in enumerate(points) if j != i)),
                  key=lambda i: points[i][0])


def fronts_with_floor(rows, key, floor, tiny, wall=None):
    """(strict front, front above the floor): the names of the rows on the Pareto front of wall
    time against their `key` error (counted no lower than tiny), and of the rows no other beats by
    more than `floor` (resolved_pareto; None without a floor). wall: the times to rank by, one per
    row (by default each row's wall_s)."""
    pts = [(w, max(r[key], tiny)) for w, r in zip(wall or [r["wall_s"] for r in rows], rows)]
    front = {rows[i]["name"] for i in pareto(pts)}
    return front, None if floor is None else {rows[i]["name"] for i in resolved_pareto(pts, floor)}


def write_png(fig, path, dpi=120):
    """The studies' charts: laid out, written as PNG, closed."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def curves_panel(ax, rows, shown, xy, label=lambda r: r["name"]):
    """The curves of the rows named in `shown`, in row order: the reference solid, the others
    dashed; xy(row) -> (xs, ys)."""
    for r in rows:
        if r["name"] in shown:
            xs, ys = xy(r)
            ref = r["name"] == "reference"
            ax.plot(xs, ys, "k-" if ref else "--", lw=2 if ref else 1, label=label(r))


def pareto_panel(ax, drawn, front_rows, floor, floor_label, ylabel, title, tiny):
    """One study's speed-against-error chart on ax: every drawn row (the default as a red star),
    the front through front_rows, the noise floor; errors below `tiny` are drawn at it (log axes)."""
    for r in drawn:
        style = dict(marker="*", s=140, color="r", zorder=3) if r["name"] == "default" else dict(marker="o", s=30)
        ax.scatter([r["wall_s"]], [max(r["error"], tiny)], label=r["name"], **style)
    fr = sorted(front_rows, key=lambda r: r["wall_s"])
    ax.plot([r["wall_s"] for r in fr], [max(r["error"], tiny) for r in fr], "-", color="0.5", lw=0.8)
    ax.axhline(floor, color="0.6", ls=":", label=floor_label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of one run [s] (one rank)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=6)


def plot_curves(rows, prob, outdir, d_gamma=0.0025):
    """tau(gamma) of the reference, of its refinements and of the default: the curves the errors
    are measured on."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for r in rows:
        if r["knob"] == "reference":
            style = dict(color="k", lw=2.0, label="reference")
        elif r["knob"].startswith("refined:"):
            style = dict(lw=1.0, ls="--", label="%s %g" % (r["knob"], r["value"]))
        elif r["knob"] == "default":
            style = dict(color="r", lw=1.2, label="default setting")
        else:
            continue
        tau = r.get("tau_Pa", [])
        ax.plot([(k + 1) * d_gamma for k in range(len(tau))], tau, **style)
    return save_chart(fig, ax, "shear strain gamma [-]", "shear stress tau [Pa] (mean of 3 packings)", prob,
                      outdir, "speed_vs_error_%s_curves.png" % prob)


def save_chart(fig, ax, xlabel, ylabel, prob, outdir, png):
    """Labels, title and legend of a chart of problem `prob`, written to OUTDIR/png; returns png."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title("simple shear at 300 Pa, %s" % prob)
    ax.legend(fontsize=7)
    write_png(fig, os.path.join(outdir, png))
    return png


def main():
    data = json.load(open(sys.argv[1]))
    outdir = sys.argv[2]
    rows = data["results"]
    problems = sorted({r["problem"] for r in rows}, key=lambda p: (p != "dry", p))
    md = ["# Speed against error: the cell test", "", data["scene"] + ".", "",
          "Error: " + data["error_definition"] + ". Every setting is the mean curve of three packings; "
          "wall_s is the cost of one cell test on one core of this shared 2-core machine (%d tests at a time; "
          "the whole campaign took %.0f s)." % (data.get("jobs", 1), data.get("campaign_wall_s", float("nan"))), ""]
    for prob in problems:
        # A point that is its own reference (the largest cell) has error 0 by definition.
        sel = [r for r in rows if r["problem"] == prob and r["knob"] not in ("reference", "noise_floor")
               and not r["knob"].startswith("refined:") and r["error"] > 0.0]
        refined = [r for r in rows if r["problem"] == prob and r["knob"].startswith("refined:")]
        floor = [r for r in rows if r["problem"] == prob and r["knob"] == "noise_floor"]
        ref = [r for r in rows if r["problem"] == prob and r["knob"] == "reference"]
        # Cell size is measured against another reference (the largest cell): it goes on the
        # chart with its own marker, but the Pareto front is over the numerical knobs only.
        numeric = [r for r in sel if r["knob"] != "particles_per_cell"]
        pts = [(r["wall_s"], max(r["error"], 1e-4)) for r in numeric]
        front = pareto(pts)
        resolved = resolved_pareto(pts, floor[0]["error"]) if floor else front
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        knobs = sorted({r["knob"] for r in sel})
        markers = dict(zip(knobs, "osD^v<>p"))
        for k in knobs:
            ks = [r for r in sel if r["knob"] == k]
            ax.scatter([r["wall_s"] for r in ks], [max(r["error"], 1e-4) for r in ks], marker=markers[k], label=k)
            for r in ks:
                if k != "default":
                    ax.annotate("%g" % r["value"], (r["wall_s"], max(r["error"], 1e-4)), fontsize=7,
                                xytext=(3, 3), textcoords="offset points")
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=0.8, label="Pareto front")
        d = [r for r in sel if r["knob"] == "default"]
        if d:
            ax.scatter([d[0]["wall_s"]], [d[0]["error"]], s=160, facecolors="none", edgecolors="r", lw=2,
                       label="default setting")
        if floor:
            ax.axhline(floor[0]["error"], color="gray", lw=1, ls=":", label="noise floor (3 packings)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        png = save_chart(fig, ax, "wall time of one cell test [s]", "relative L2 error of tau(gamma) [-]", prob,
                         outdir, "speed_vs_error_%s.png" % prob)

        curves_png = plot_curves([r for r in rows if r["problem"] == prob], prob, outdir)
        md += ["## %s" % prob, "", "![%s](%s)" % (prob, png), "", "![%s curves](%s)" % (prob, curves_png), ""]
        if ref:
            md.append("Reference: peak tau %.1f Pa, residual tau %.1f Pa, %.1f s per cell test." %
                      (ref[0]["peak_tau_Pa"], ref[0]["residual_tau_Pa"], ref[0]["wall_s"]))
        if floor:
            md.append("Noise floor (default setting, three other packings, against the default's three): "
                      "L2 %.3f, peak %.3f, residual %.3f." %
                      (floor[0]["error"], floor[0]["error_peak"], floor[0]["error_residual"]))
        if refined:
            md += ["", "Refinement of the reference (each knob one notch finer than the reference, the others at it, "
                   "against the reference): the reference's own error in that knob. Differences below the noise "
                   "floor are not resolved.", "",
                   "| knob | value | wall_s | L2 | peak | residual | peak tau [Pa] |", "|---|---|---|---|---|---|---|"]
            for r in refined:
                md.append("| %s | %g | %.2f | %.3f | %.3f | %.3f | %.1f |" % (
                    r["knob"][len("refined:"):], r["value"], r["wall_s"], r["error"], r["error_peak"],
                    r["error_residual"], r["peak_tau_Pa"]))
        if floor:
            above = [r for r in numeric if r["error"] > floor[0]["error"]]
            md += ["", "Above the noise floor of %.3f in L2: %s. The stiffness-number rows run packings "
                   "prepared with their own stiffness, so their errors include the sampling of other packings "
                   "(near the floor even without any numerical error), as the particles-per-cell rows do." % (
                       floor[0]["error"], ", ".join("%s %g (%.3f)" % (r["knob"], r["value"], r["error"]) for r in above)
                       if above else "none")]
        md += ["", "Pareto: no other setting is both at most as fast and of lower L2 error. Pareto (resolved): no "
               "other setting is at most as slow with an L2 error lower by more than the noise floor.", "",
               "| knob | value | wall_s | L2 error | peak error | residual error | peak tau [Pa] | Pareto | Pareto (resolved) |",
               "|---|---|---|---|---|---|---|---|---|"]
        on_front = {id(numeric[i]) for i in front}
        on_resolved = {id(numeric[i]) for i in resolved}
        for r in sel:
            other = "(vs largest cell)" if r["knob"] == "particles_per_cell" else ""
            md.append("| %s%s%s | %g | %.2f | %.3f | %.3f | %.3f | %.1f | %s | %s |" % (
                r["knob"], " (default value)" if r["default"] and r["knob"] != "default" else "",
                " (*)" if "wall_s_from" in r else "", r["value"], r["wall_s"], r["error"],
                r["error_peak"], r["error_residual"], r["peak_tau_Pa"],
                "yes" if id(r) in on_front else other, "yes" if id(r) in on_resolved else other))
        if any("wall_s_from" in r for r in sel):
            md += ["", "(*) wall_s from " + next(r["wall_s_from"] for r in sel if "wall_s_from" in r) + "."]
        md.append("")
    path = os.path.join(outdir, "speed_vs_error.md")
    write_atomic(path, "\n".join(md) + "\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
