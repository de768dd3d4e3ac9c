#!/usr/bin/env bash
# Installs what is missing, builds Release, and runs the main job on its built-in input:
# the multiscale plane-strain biaxial test, dry and wet (w = 1 %), at a confining pressure of
# 300 Pa, with a periodic capillary DEM cell at every Gauss point (examples/bvp/biaxial_dry.prm,
# examples/bvp/biaxial_wet.prm). Both run side by side (one core each), under 10 s each.
# Results: results/bvp/biaxial_dry/, results/bvp/biaxial_wet/, results/bvp/biaxial.png
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh
mkdir -p results/bvp
pids=()
for v in dry wet; do
  build/bin/meniscus bvp "examples/bvp/biaxial_$v.prm" > "results/bvp/biaxial_$v.log" 2>&1 &
  pids+=($!)
done
status=0
for p in "${pids[@]}"; do wait "$p" || status=1; done
for v in dry wet; do tail -n 2 "results/bvp/biaxial_$v.log"; done
[ "$status" = 0 ] || { echo "run.sh: a run failed; see results/bvp/biaxial_*.log"; exit 1; }
/usr/bin/python3 scripts/plot_biaxial.py results/bvp/biaxial.png results/bvp/biaxial_dry results/bvp/biaxial_wet
echo "run.sh: done. Curves: results/bvp/biaxial_{dry,wet}/history.csv and results/bvp/biaxial.png;"
echo "        fields per Gauss point (solid fraction, coordination, bridges, ...): results/bvp/biaxial_*/solution.pvd"
