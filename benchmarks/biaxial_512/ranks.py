#!/usr/bin/python3
"""Parallel efficiency of the comparison case from 1 to 2 ranks, and where the time goes.

Runs the first STEPS load steps of examples/bvp/biaxial_512.prm (its own settings, VTU off) on
1 rank, on 2 ranks and on 1 rank with 2 material threads (unbound), REPEAT times in turn (the
machine is shared and its load drifts), and writes OUT.json with, per run: the wall time, load
steps, Newton iterations, cell updates, the DEM wall time summed over the ranks (the work), and
the shares of the wall time spent in the DEM (busiest rank), in the assembly's wait for the
slower rank and in its communication (largest over the ranks; both are parts of the assembly),
in the linear solve and in repartitioning. Speed-up = T1 / T2 and parallel efficiency =
T1 / (2 T2) from the fastest run of each configuration. A ratio of wall times compares the same
work only if the runs computed the same thing: the counts (steps, iterations, cell updates) are
compared, and so are the histories (the step where they first differ and the largest deviator
difference are in the JSON). Each configuration repeats its own run bit for bit, and 1 rank with
2 threads must repeat the history of 1 rank with 1 (the assembly sums in cell order). 1 and 2
ranks are equal to the printed digits for the first load steps only, with no repartition in
either run: the arithmetic of the parallel assembly or solve differs in round-off
(contributions to dofs shared by the ranks are summed in another order, for one), and the
cells' chaotic response amplifies it. The DEM work summed over the ranks
(dem_work_ratio_2_over_1_ranks) shows how much slower each core computes the same cells when
both run.

Usage: ranks.py MENISCUS OUT.json [STEPS [REPEAT [WORK]]]   (STEPS = 10, REPEAT = 2 by default:
1e-3 of axial strain per step, so the runs stay before the peak, where the cost per step is
steady; WORK keeps the runs' outputs there instead of in a temporary directory)
"""
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "speed_vs_error"))
from report import write_atomic  # noqa: E402

CASE = "examples/bvp/biaxial_512.prm"
# (MPI ranks, material threads per rank), run in this order in every repetition
CONFIGURATIONS = ((1, 1), (2, 1), (1, 2))


def run(meniscus, ranks, steps, work, tag, threads=1):
    out = os.path.join(work, tag)
    prm = os.path.join(work, f"{tag}.prm")
    t_end = 0.02 * steps  # pseudo-time of the case: dt = 0.02 per load step
    with open(CASE) as f, open(prm, "w") as g:
        g.write(f.read())
        g.write(f"set output directory = {out}\n")
        g.write(f"subsection Problem\n  set load program = 0:0, {t_end:g}:{t_end:g}\nend\n")
        g.write("subsection Output\n  set write vtu = false\nend\n")
        g.write(f"set material threads = {threads}\n")
    # threads need cores of their own: Open MPI binds each of up to two ranks to one core
    bind = ["--bind-to", "none"] if threads > 1 else []
    cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe"] + bind + ["-np", str(ranks), meniscus, "bvp", prm]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    if p.returncode != 0:
        sys.exit(f"ranks.py: {' '.join(cmd)} failed with exit code {p.returncode}:\n{p.stdout[-2000:]}{p.stderr[-2000:]}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    s, inside = summary["results"], summary["wall_time_s"]
    with open(os.path.join(out, "history.csv"), "rb") as f:
        history = f.read()
    timing = s["timing"]
    across = s["timing_across_ranks"]
    dem = s["dem_costs"]
    row = {
        "mpi_ranks": ranks,
        "material_threads": threads,
        "wall_s": round(wall, 2),
        "wall_s_inside_meniscus": inside,
        "load_steps": s["steps"],
        "newton_iterations": s["newton_iterations"],
        "cell_updates": dem["cell_updates"],
        "dem_wall_s_sum_over_ranks": dem["dem_wall_s_sum_over_ranks"],
        "share_in_dem_busiest_rank": dem["share_of_wall_time_in_dem_busiest_rank"],
        "share_waiting_for_the_slower_rank_max": across["assembly: wait for the slower rank, max over ranks [s]"] / inside,
        "share_in_communication_max": across["assembly: communication, max over ranks [s]"] / inside,
        "share_in_linear_solve": timing.get("linear solve [s]", 0.0) / inside,
        "share_in_repartition": timing.get("repartition and migration [s]", 0.0) / inside,
        "repartitions": s["load_balancing"]["repartitions"],
    }
    return row, history


def deviators(history):
    """The deviator column of a history.csv's bytes [Pa]."""
    lines = history.decode().splitlines()
    column = lines[0].split(",").index("deviator_stress [Pa]")
    return [float(line.split(",")[column]) for line in lines[1:]]


def main():
    if not 3 <= len(sys.argv) <= 6:
        sys.exit(__doc__)
    meniscus, out_json = sys.argv[1], sys.argv[2]
    steps = int(sys.argv[3]) if len(sys.argv) >= 4 else 10
    repeat = int(sys.argv[4]) if len(sys.argv) >= 5 else 2
    if not 1 <= steps <= 100:
        sys.exit(f"ranks.py: STEPS = {steps}; allowed: 1 to 100 (the case has 100 load steps)")
    if not 1 <= repeat <= 10:
        sys.exit(f"ranks.py: REPEAT = {repeat}; allowed: 1 to 10")

    def campaign(work):
        runs, histories = [], {}
        for k in range(repeat):
            for ranks, threads in CONFIGURATIONS:
                row, h = run(meniscus, ranks, steps, work, f"np{ranks}_t{threads}_{k}", threads)
                runs.append(row)
                histories.setdefault((ranks, threads), []).append(h)
        return runs, histories

    if len(sys.argv) == 6:
        os.makedirs(sys.argv[5], exist_ok=True)
        runs, histories = campaign(sys.argv[5])
    else:
        with tempfile.TemporaryDirectory(prefix="biaxial_512_ranks_") as work:
            runs, histories = campaign(work)
    fastest = {c: min((r for r in runs if (r["mpi_ranks"], r["material_threads"]) == c), key=lambda r: r["wall_s"])
               for c in CONFIGURATIONS}
    one, two, threaded = fastest[(1, 1)], fastest[(2, 1)], fastest[(1, 2)]
    counts = ("load_steps", "newton_iterations", "cell_updates")
    same_counts = all(r[k] == runs[0][k] for r in runs for k in counts)
    repeatable = all(h == hs[0] for hs in histories.values() for h in hs)
    q1, q2 = deviators(histories[(1, 1)][0]), deviators(histories[(2, 1)][0])
    common = min(len(q1), len(q2))
    difference = max(abs(a - b) for a, b in zip(q1[:common], q2[:common])) / max(q1[:common])
    first = next((k + 1 for k in range(common) if q1[k] != q2[k]), None)
    result = {
        "benchmark": "biaxial_512_ranks",
        "case": CASE,
        "load_steps_run": steps,
        "repetitions": repeat,
        "runs": runs,
        "speed_up": one["wall_s"] / two["wall_s"],
        "parallel_efficiency": one["wall_s"] / (2.0 * two["wall_s"]),
        "dem_work_ratio_2_over_1_ranks": two["dem_wall_s_sum_over_ranks"] / one["dem_wall_s_sum_over_ranks"],
        "thread_speed_up_1_rank_2_over_1_threads": one["wall_s"] / threaded["wall_s"],
        "thread_parallel_efficiency": one["wall_s"] / (2.0 * threaded["wall_s"]),
        "identical_history_1_rank_1_and_2_threads": histories[(1, 1)][0] == histories[(1, 2)][0],
        "same_counts_on_1_and_2_ranks": same_counts,
        "each_rank_count_repeats_bit_for_bit": repeatable,
        "identical_history_on_1_and_2_ranks": first is None,
        "first_load_step_that_differs": first,
        "largest_deviator_difference_over_peak": difference,
        "note": "speed-up and efficiency from the fastest run of each rank count (wall_s: each run's own "
                "wall time, runs one after the other on the shared 2-core machine); the shares are of "
                "the wall time inside meniscus; waiting and communication are parts of the assembly, "
                "largest over the ranks",
    }
    write_atomic(out_json, json.dumps(result, indent=1) + "\n")
    print(f"biaxial_512, first {steps} load steps, fastest of {repeat}: 1 rank {one['wall_s']:.1f} s, 2 ranks "
          f"{two['wall_s']:.1f} s; speed-up {result['speed_up']:.2f}, parallel efficiency "
          f"{result['parallel_efficiency']:.2f} (DEM work 2/1 ranks {result['dem_work_ratio_2_over_1_ranks']:.3f})")
    walls = ", ".join(f"{r['mpi_ranks']} rank(s) x {r['material_threads']} {r['wall_s']:.1f} s" for r in runs)
    print(f"  1 rank x 2 material threads {threaded['wall_s']:.1f} s: speed-up "
          f"{result['thread_speed_up_1_rank_2_over_1_threads']:.2f}, efficiency {result['thread_parallel_efficiency']:.2f}, "
          f"history identical to 1 x 1: {result['identical_history_1_rank_1_and_2_threads']}")
    print(f"  all runs: {walls}")
    print(f"  same counts: {same_counts}; each rank count repeats bit for bit: {repeatable}; histories of 1 and 2 "
          f"ranks identical through load step {common if first is None else first - 1}, largest deviator "
          f"difference {100 * difference:.3g} % of the peak")
    for r in (one, two):
        print(f"  {r['mpi_ranks']} rank(s): DEM {100 * r['share_in_dem_busiest_rank']:.1f} %, waiting "
              f"{100 * r['share_waiting_for_the_slower_rank_max']:.1f} %, communication "
              f"{100 * r['share_in_communication_max']:.2f} %, linear solve {100 * r['share_in_linear_solve']:.2f} %, "
              f"repartition {100 * r['share_in_repartition']:.1f} %")
    if not result["identical_history_1_rank_1_and_2_threads"]:
        sys.exit("ranks.py: 1 rank with 2 material threads computed another history than with 1 (it must be bitwise the same)")
    if not same_counts:
        sys.exit("ranks.py: the runs differ in steps, iterations or cell updates; their wall times do not compare the same work")


if __name__ == "__main__":
    main()
