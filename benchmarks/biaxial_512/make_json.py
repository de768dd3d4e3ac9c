#!/usr/bin/env python3
"""benchmarks/results/biaxial_512.json from one real run of examples/bvp/biaxial_512.prm.

Usage: make_json.py RESULT_DIR OUTER_WALL_S OUT.json [PRM [REFERENCE.json]]
Every figure is read from the run's own summary.json and history.csv; nothing is estimated.
The JSON holds the run's curve (axial strain, axial and deviator stress, volumetric strain per
load step; history.csv's convention: compression positive). With REFERENCE.json (a JSON written
by this script for another run, whose curve it reads) it adds the errors against that run:
  peak_error     (q_peak - q_peak_ref) / q_peak_ref, q the deviator stress;
  l2_error       RMS of q - q_ref sampled every 1e-3 of axial strain over the common range,
                 over q_peak_ref (both curves linearly interpolated between their load steps);
  residual_error (q_res - q_res_ref) / q_res_ref, q_res the mean of q over axial strains
                 in [0.05, 0.10] (the softened branch), where both runs reach 0.10.
"""
import csv
import json
import sys

result_dir, outer_wall, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
prm = sys.argv[4] if len(sys.argv) > 4 else "examples/bvp/biaxial_512.prm"
reference = sys.argv[5] if len(sys.argv) > 5 else None
summary = json.load(open(result_dir + "/summary.json"))
r = summary["results"]
c = r["dem_costs"]
rows = list(csv.reader(open(result_dir + "/history.csv")))
head, data = rows[0], [list(map(float, x)) for x in rows[1:]]
axial = head.index("axial_stress [Pa]")
strain = head.index("axial_strain [-]")
peak_row = max(data, key=lambda x: x[axial])
curve = {
    "axial_strain": [x[strain] for x in data],
    "axial_stress_Pa": [x[axial] for x in data],
    "deviator_stress_Pa": [x[head.index("deviator_stress [Pa]")] for x in data],
    "volumetric_strain": [x[head.index("volumetric_strain [-]")] for x in data],
}


def at(c, e):
    """q of curve c at axial strain e, linear between load steps; None outside the curve."""
    xs, qs = c["axial_strain"], c["deviator_stress_Pa"]
    for k in range(1, len(xs)):
        if xs[k - 1] <= e <= xs[k]:
            return qs[k - 1] + (qs[k] - qs[k - 1]) * (e - xs[k - 1]) / (xs[k] - xs[k - 1])
    return None


def residual(c):
    """Mean q over [0.05, 0.10] of axial strain, or None if the run stopped before 0.10."""
    qs = [at(c, 0.05 + 1e-3 * k) for k in range(51)]
    return None if None in qs else sum(qs) / len(qs)


def errors(c, ref_json):
    ref = ref_json["curve"]
    q_ref_peak = max(ref["deviator_stress_Pa"])
    top = min(c["axial_strain"][-1], ref["axial_strain"][-1])
    samples = [1e-3 * k for k in range(1, int(top * 1e3 + 1e-9) + 1)]
    l2 = (sum((at(c, e) - at(ref, e)) ** 2 for e in samples) / len(samples)) ** 0.5 / q_ref_peak
    res, res_ref = residual(c), residual(ref)
    return {
        "reference_git_revision": ref_json.get("git_revision"),
        "reference_wall_s": ref_json.get("wall_s"),
        "peak_error": (max(c["deviator_stress_Pa"]) - q_ref_peak) / q_ref_peak,
        "l2_error": l2,
        "l2_range": [0.0, top],
        "residual_deviator_Pa": res,
        "reference_residual_deviator_Pa": res_ref,
        "residual_error": None if res is None or res_ref is None else (res - res_ref) / res_ref,
    }

j = {
    "case": prm,
    "command": "mpiexec -np %d --allow-run-as-root --oversubscribe%s meniscus bvp %s"
    % (r["mpi_ranks"], " --bind-to none" if r.get("material_threads", 1) > 1 else "", prm),
    "git_revision": summary.get("git_revision"),
    "mpi_ranks": r["mpi_ranks"],
    "material_threads": r.get("material_threads", 1),
    "completed": r["completed"],
    "stop_reason": r["stop_reason"],
    "wall_s": outer_wall,
    "wall_s_inside_meniscus": summary["wall_time_s"],
    "load_steps": r["steps"],
    "cutbacks": r["cutbacks"],
    "newton_iterations": r["newton_iterations"],
    "cell_updates": c["cell_updates"],
    "material_point_updates": c["material_point_updates"],
    "updates_reused": c["updates_reused"],
    "updates_answered_from_tangent": c["updates_answered_from_tangent"],
    "exact_rechecks": c["exact_rechecks"],
    "failed_rechecks": c["failed_rechecks"],
    "steps_accepted_at_stagnation": r.get("steps_accepted_at_stagnation", 0),
    "largest_accepted_residual": r.get("largest_accepted_residual", 0.0),
    "failed_material_updates": r.get("failed_material_updates", 0),
    "peak_axial_stress_Pa": peak_row[axial],
    "axial_strain_at_peak": peak_row[strain],
    "final_axial_strain": data[-1][strain] if data else 0.0,
    "wall_s_per_load_step_median": c["wall_s_per_load_step_median"],
    "wall_s_per_load_step_max": c["wall_s_per_load_step_max"],
    "wall_s_per_newton_iteration_median": c["wall_s_per_newton_iteration_median"],
    "wall_s_per_newton_iteration_max": c["wall_s_per_newton_iteration_max"],
    "cell_update_wall_s_median": c["cell_update_wall_s_median"],
    "cell_update_wall_s_max": c["cell_update_wall_s_max"],
    "dem_steps_per_update_median": c["dem_steps_per_update_median"],
    "dem_steps_per_update_max": c["dem_steps_per_update_max"],
    # where the DEM steps go (summary.json from 2026-12-16 on; None for older runs)
    **{k: c.get(k) for k in ("dem_steps_per_update_mean", "dem_steps_per_update_p90",
                             "share_of_dem_steps_in_relaxation", "share_of_dem_steps_in_longest_tenth_of_updates",
                             "share_of_updates_unrelaxed",
                             "cell_update_wall_s_mean")},
    "share_of_wall_time_in_dem_busiest_rank": c["share_of_wall_time_in_dem_busiest_rank"],
    "switches": {
        "reuse_unchanged_increment": c["reuse_unchanged_increment"],
        "tangent_answer_tolerance": c["tangent_answer_tolerance"],
        "load_balancing": r.get("load_balancing", {}),
    },
    "newton_iterations_per_step": r["newton_iterations"] / max(1, r["steps"]),
    "timing": r["timing"],
    "peak_deviator_stress_Pa": max(curve["deviator_stress_Pa"]) if data else 0.0,
    "residual_deviator_stress_Pa": residual(curve) if data else None,
    "target": "100 load steps in under 600 s on 2 cores",
    "target_met": bool(r["completed"] and r["steps"] >= 100 and outer_wall < 600),
}
across = r.get("timing_across_ranks")
if across:
    # measured per rank since 2026-12-15 (the timing sections are the slowest rank's)
    inside = summary["wall_time_s"]
    j["share_of_wall_time_waiting_for_the_slower_rank_max"] = across["assembly: wait for the slower rank, max over ranks [s]"] / inside
    j["share_of_wall_time_in_communication_max"] = across["assembly: communication, max over ranks [s]"] / inside
    j["share_of_wall_time_in_linear_solve"] = r["timing"].get("linear solve [s]", 0.0) / inside
    j["timing_across_ranks"] = across
j["parallel_efficiency_in"] = "benchmarks/results/biaxial_512_ranks.json (benchmarks/run.sh biaxial_512_ranks)"
if reference:
    ref_json = json.load(open(reference))
    j["reference"] = reference
    j["error_against_reference"] = errors(curve, ref_json)
j["curve"] = curve
with open(out + ".tmp", "w") as f:
    json.dump(j, f, indent=2)
    f.write("\n")
import os
os.replace(out + ".tmp", out)
print(json.dumps({k: j[k] for k in ("wall_s", "load_steps", "newton_iterations", "cell_updates",
                                     "peak_axial_stress_Pa", "completed", "target_met")}, indent=1))
if reference:
    print(json.dumps(j["error_against_reference"], indent=1))
