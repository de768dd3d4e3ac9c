#!/usr/bin/env bash
# The one entry point for every benchmark:  benchmarks/run.sh NAME [args]
#   dem_throughput   particle-steps/s of the periodic cell, dry and wet, 1000 and 8000 grains
#   fem_scaling      assembly and solve time per Newton iteration, 1e4 and 1e5 dofs, 1 and 2 ranks
#   seed_table1      the seed paper's 15-run shear-box campaign (+ periodic cell); --quick: small
#   speed_vs_error   every fidelity knob of the cell test against its error, Pareto charts, report
# Results: benchmarks/results/NAME.json (plus whatever the benchmark prints).
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:-}"
[ -n "$name" ] || { sed -n '2,7p' "$0"; exit 2; }
shift
scripts/setup.sh >/dev/null
mkdir -p benchmarks/results
case "$name" in
  dem_throughput) build/bin/bench_dem_throughput benchmarks/results/dem_throughput.json "$@" ;;
  seed_table1) q=""; for a in "$@"; do [ "$a" = --quick ] && q=_quick; done; build/bin/bench_seed_table1 results/seed_table1$q "$@" && /usr/bin/python3 benchmarks/seed_table1/plot_table1.py results/seed_table1$q benchmarks/results seed_table1$q ;;
  speed_vs_error) build/bin/bench_speed_vs_error benchmarks/results/speed_vs_error.json "$@" &&
    /usr/bin/python3 benchmarks/speed_vs_error/report.py benchmarks/results/speed_vs_error.json benchmarks/results ;;
  fem_scaling) mpiexec --allow-run-as-root --oversubscribe -np 2 build/bin/bench_fem_scaling "$@" ;;
  *) echo "unknown benchmark '$name'"; sed -n '2,7p' "$0"; exit 2 ;;
esac
