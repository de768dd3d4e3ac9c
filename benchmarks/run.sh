#!/usr/bin/env bash
# The one entry point for every benchmark:  benchmarks/run.sh NAME [args]
#   dem_throughput   particle-steps/s of the periodic cell, dry and wet, 1000 and 8000 grains
#   shear_box_throughput   particle-steps/s of the seed campaign's shear box (7307 grains), dry and wet
#   lammps_compare   the dry throughput scene in Meniscus and in LAMMPS (gran/hooke/history), same packing,
#                    Meniscus built for this CPU and for generic x86-64
#   kernel_ab REV [N] [dry|wet] [CHUNKS]  dem/ at REV against the working tree, in one process
#   viscous_limit    the stability of eq. 2's viscous friction against the time step (the limit's figures)
#   cell_image       a 400-grain cell's state as text (cell files) and as binary image (migration, checkpoints)
#   relaxation       ways of relaxing one biaxial_512 cell after an increment: DEM steps against the curve
#   fem_scaling      assembly and solve time per Newton iteration, 1e4 and 1e5 dofs, 1 and 2 ranks
#   seed_table1      the seed paper's 15-run shear-box campaign (+ periodic cell); --quick: small;
#                    --samples N: on N deposited samples, pooled
#   speed_vs_error   every fidelity knob of the cell test against its error, Pareto charts, report
#   speed_vs_error_multiscale   the knobs of the coupled wet biaxial (main job) against a reference;
#                               --refinement: the reference against each knob one notch finer
#                               --dry: the same sweep on the dry biaxial, against its own truth
#                               (--refinement --dry: the dry truth's refinement)
#   speed_vs_error_skipping     step skipping on a DEM footing: thresholds against wall time
#   speed_vs_error_rve_paths    the time step on the RVE examples' own paths (triaxial, cyclic, ...)
#   speed_vs_error_footing      the DEM fidelity knobs of the DEM footing against a refined reference
#   speed_vs_error_vertical_cut the same knobs on the wet DEM vertical cut's collapse load; --dry: the dry cut
#   speed_vs_error_paths STUDY  the same knobs on a non-monotonic path: unload_reload (the DEM footing
#                               unloaded and reloaded) or drying_wetting (the wet biaxial dried, rewetted)
#   biaxial_512      the multiscale comparison case (512 DEM cells, 100 load steps) on 2 ranks
#   biaxial_512_mass_scaling   the same case with mass scaling and relaxation windows of 50 (faster)
#   biaxial_512_surrogate      that, with the cohesive-frictional surrogate (surrogate yield ratio 0.7)
#   biaxial_512_trust_region   that, with the noise-floor bound at 0.25 and a trust region on the iterates
#   biaxial_512_trust_region_surrogate   that, with the surrogate of biaxial_512_surrogate (fastest)
#   biaxial_512_update_dt      that, with the updates at twice the time step (stops at 9.2 % here)
#   biaxial_512_threads        biaxial_512_trust_region_surrogate on 2 ranks x 2 material threads, unbound
#   biaxial_512_fast           that, with relaxations capped at 300 steps and one line-search halving
#   biaxial_512_ranks   its first load steps on 1 and on 2 ranks: parallel efficiency, time shares
# Results: benchmarks/results/NAME.json (plus whatever the benchmark prints).
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:-}"
[ -n "$name" ] || { sed -n '2,/^# Results/p' "$0"; exit 2; }
shift
scripts/setup.sh >/dev/null
mkdir -p benchmarks/results
case "$name" in
  dem_throughput) build/bin/bench_dem_throughput benchmarks/results/dem_throughput.json "$@" ;;
  shear_box_throughput) build/bin/bench_shear_box_throughput benchmarks/results/shear_box_throughput.json "$@" ;;
  kernel_ab) benchmarks/kernel_ab/run.sh "$@" ;;
  lammps_compare)
    # Debian's LAMMPS (the package lammps) is needed by this benchmark alone
    if ! command -v "${LMP:-lmp}" >/dev/null; then
      [ "$(id -u)" -eq 0 ] || { echo "lammps_compare: LAMMPS missing; install it with: sudo apt-get install lammps" >&2; exit 1; }
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends lammps >/dev/null
    fi
    build/bin/bench_lammps_compare benchmarks/results/lammps_compare.json "$@"
    # again with dem/ built for generic x86-64, as Debian builds LAMMPS: what the vector width is worth
    cmake -S . -B build-generic -DCMAKE_BUILD_TYPE=Release -DMENISCUS_NATIVE=OFF -DMENISCUS_WITH_DEALII=OFF \
      > /dev/null && cmake --build build-generic -j "$(nproc)" --target bench_lammps_compare > /dev/null
    build-generic/bin/bench_lammps_compare benchmarks/results/lammps_compare_generic.json "$@" ;;
  viscous_limit) build/bin/bench_viscous_limit benchmarks/results/viscous_limit.json ;;
  cell_image) build/bin/bench_cell_image benchmarks/results/cell_image.json ;;
  relaxation) build/bin/bench_relaxation benchmarks/results/relaxation.json ;;
  seed_table1)
    # --samples N: the campaign on N deposited samples (seeds 1, 1001, 2001, ...; the periodic
    # twin on the first only), pooled by plot_table1.py --pool.
    q=""; samples=1; args=()
    while [ $# -gt 0 ]; do
      case "$1" in
        --quick) q=_quick; args+=("$1") ;;
        --samples) [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh seed_table1: --samples '${2:-}' is not allowed: a whole number >= 1" >&2; exit 2; }
                   samples=$2; shift ;;
        *) args+=("$1") ;;
      esac
      shift
    done
    build/bin/bench_seed_table1 results/seed_table1$q "${args[@]}"
    pool=""
    for ((k = 1; k < samples; ++k)); do
      build/bin/bench_seed_table1 results/seed_table1${q}_seed$((1000 * k + 1)) "${args[@]}" --no-periodic --seed $((1000 * k + 1))
      pool+="${pool:+,}results/seed_table1${q}_seed$((1000 * k + 1))"
    done
    /usr/bin/python3 benchmarks/seed_table1/plot_table1.py results/seed_table1$q benchmarks/results seed_table1$q ${pool:+--pool "$pool"} ;;
  speed_vs_error) build/bin/bench_speed_vs_error benchmarks/results/speed_vs_error.json "$@" &&
    /usr/bin/python3 benchmarks/speed_vs_error/report.py benchmarks/results/speed_vs_error.json benchmarks/results ;;
  fem_scaling) mpiexec --allow-run-as-root --oversubscribe -np 2 build/bin/bench_fem_scaling "$@" ;;
  biaxial_512|biaxial_512_mass_scaling|biaxial_512_surrogate|biaxial_512_trust_region|biaxial_512_trust_region_surrogate|biaxial_512_update_dt|biaxial_512_threads|biaxial_512_fast)
    # one real run on 2 ranks; every figure of the JSON comes from its summary.json and history.csv
    # BIAXIAL_512_WALL_LIMIT=S: stop cleanly after the first load step ending after S seconds
    # (the JSON then says completed = false and how far it got)
    mkdir -p results; out=results/bvp/$name; prm=examples/bvp/$name.prm; t0=$(date +%s.%N)
    if [ -n "${BIAXIAL_512_WALL_LIMIT:-}" ]; then
      { cat "$prm"; echo "set maximum wall time = $BIAXIAL_512_WALL_LIMIT"; } > results/${name}_limited.prm
      prm=results/${name}_limited.prm
    fi
    # material threads need cores of their own: Open MPI would bind each rank to one
    bind=""; case $name in biaxial_512_threads|biaxial_512_fast) bind="--bind-to none" ;; esac
    mpiexec --allow-run-as-root --oversubscribe $bind -np 2 "${BUILD_DIR:-build}/bin/meniscus" bvp "$prm" "$@" \
      > results/$name.log 2>&1 || { tail -30 results/$name.log; exit 1; }
    wall=$(python3 -c "import time,sys; print(time.time() - float(sys.argv[1]))" "$t0")
    # the errors are stated against benchmarks/results/biaxial_512_reference.json (a run of the
    # case's strict settings, see the head of examples/bvp/biaxial_512.prm) when it is there
    ref=benchmarks/results/biaxial_512_reference.json; [ -f "$ref" ] || ref=""
    /usr/bin/python3 benchmarks/biaxial_512/make_json.py "$out" "$wall" benchmarks/results/$name.json "$prm" $ref ;;
  biaxial_512_ranks)
    /usr/bin/python3 benchmarks/biaxial_512/ranks.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results/biaxial_512_ranks.json "$@" ;;
  speed_vs_error_multiscale)
    /usr/bin/python3 benchmarks/speed_vs_error/multiscale.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "$@" ;;
  speed_vs_error_skipping)
    /usr/bin/python3 benchmarks/speed_vs_error/skipping.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "$@" ;;
  speed_vs_error_rve_paths)
    /usr/bin/python3 benchmarks/speed_vs_error/rve_paths.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "$@" ;;
  speed_vs_error_footing)
    /usr/bin/python3 benchmarks/speed_vs_error/footing.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "$@" ;;
  speed_vs_error_vertical_cut)
    /usr/bin/python3 benchmarks/speed_vs_error/vertical_cut.py "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "$@" ;;
  speed_vs_error_paths)
    /usr/bin/python3 benchmarks/speed_vs_error/paths.py "${1:-}" "${BUILD_DIR:-build}/bin/meniscus" benchmarks/results "${@:2}" ;;
  *) echo "unknown benchmark '$name'"; sed -n '2,/^# Results/p' "$0"; exit 2 ;;
esac
