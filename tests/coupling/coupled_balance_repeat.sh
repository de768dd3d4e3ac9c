#!/usr/bin/env bash
# Load balancing by DEM work is deterministic: the same two-rank run (the case of
# balance_case.sh), checking the balance by the cells' work (steps x (grains + interacting
# pairs)) after every step, twice. Both runs must measure the same imbalances, make the same
# decisions and give the same load-displacement history bit for bit. (Here the wet half costs
# 7-10 % more, less than one of the 4 mesh cells per rank that p4est could move, so the cut
# stays.) Balancing by measured wall time, the earlier cost, sees other imbalances in each run
# and cuts the mesh where its own timings say; past a peak the cells' chaos turns the round-off
# of another cut into other results (biaxial_512: 17 cut-backs and 2690 s in one run, none and
# 1363 s in the next, same build and settings).
# Usage: coupled_balance_repeat.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
. "$(dirname "$0")/balance_case.sh"
for run in a b; do
  make_case "$prm" "$work/$run" > "$work/$run.prm"
  mpiexec --allow-run-as-root --oversubscribe -np 2 "$meniscus" bvp "$work/$run.prm" > "$work/log_$run" 2>&1 ||
    { cat "$work/log_$run"; exit 1; }
  grep "load balance" "$work/log_$run" > "$work/balance_$run" || { echo "FAIL: no balance check"; cat "$work/log_$run"; exit 1; }
done
cat "$work/balance_a"
cmp "$work/balance_a" "$work/balance_b" || { echo "FAIL: the two runs balanced differently"; diff "$work/balance_a" "$work/balance_b"; exit 1; }
cmp "$work/a/history.csv" "$work/b/history.csv" || { echo "FAIL: the two runs differ"; exit 1; }
echo "ok: the same partitions and the same history bit for bit"
