#!/bin/bash
# In-process A/B of the DEM kernel: dem/ at git revision REV (side A) against the working tree
# (side B), both compiled into one program under renamed namespaces, on the throughput scene.
# The machines are shared and noisy: interleaved chunks in one process compare the two kernels
# under the same load, which separate runs of two builds cannot.
# Usage: benchmarks/kernel_ab/run.sh REV [N_GRAINS] [dry|wet] [CHUNKS]   (from the repository root)
# Writes benchmarks/results/kernel_ab_<dry|wet>_<N>.json.
set -euo pipefail
rev=${1:?usage: benchmarks/kernel_ab/run.sh REV [N_GRAINS] [dry|wet] [CHUNKS]}
n=${2:-1000}; variant=${3:-dry}; chunks=${4:-40}
root=$(git rev-parse --show-toplevel)
work=$(mktemp -d /tmp/kernel_ab.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/a" "$work/objA" "$work/objB"
git -C "$root" archive "$rev" dem | tar -x -C "$work/a"
flags="-O3 -march=native -std=c++17 -fno-math-errno -fno-trapping-math -fopenmp-simd -DNDEBUG -I/usr/include/eigen3"
build_side() { # side source_root
  for f in "$2"/dem/*.cc; do
    g++ $flags -I"$2" -Dmeniscus=m$1 -c "$f" -o "$work/obj$1/$(basename "$f" .cc).o" &
  done
  wait
  g++ $flags -I"$2" -Dmeniscus=m$1 -DSIDE=$1 -c "$root/benchmarks/kernel_ab/side.cc" -o "$work/obj$1/side.o"
}
build_side A "$work/a"
build_side B "$root"
g++ $flags "$root/benchmarks/kernel_ab/main.cc" "$work"/objA/*.o "$work"/objB/*.o -o "$work/kernel_ab"
mkdir -p "$root/benchmarks/results"
out="$root/benchmarks/results/kernel_ab_${variant}_${n}.json"
"$work/kernel_ab" "$out.tmp" "$n" "$variant" "$chunks"
mv "$out.tmp" "$out"
echo "wrote $out"
