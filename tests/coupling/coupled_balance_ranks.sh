#!/usr/bin/env bash
# Cost-based load balancing: a coupled biaxial of 1 x 8 Q1 elements (32 DEM cells of 150
# grains), the top half wet (w = 1 %, its cells run the capillary code), 3 load steps, on one
# rank and on two ranks repartitioning by the measured cell costs after every step (threshold 1:
# whatever the imbalance). Checks:
#  - the two-rank run checked the balance after every step and no partition it kept has a
#    higher imbalance of the measured costs than the one it replaced (the DEM work of the cells),
#    and once the imbalance reaches 1.2 some repartition moves cells, so that what follows runs
#    on cell states that migrated between ranks (coupled_balance_repeat.sh checks that the
#    balancing repeats bit for bit). The DEM work of this case's wet and dry cells differs
#    little (fewer steps at the wet cells' higher pressure offset their bridges), so its
#    imbalance often stays below 1.2 and nothing moves: that cells move with their states under
#    a real cost contrast is tested deterministically by the fem test
#    Parallel.CostWeightedRepartitionMovesCellsWithTheirPlasticStates (fem_parallel_2_ranks);
#  - 1 and 2 ranks give the same load-displacement history to 1e-3 of the stresses (not
#    bitwise: the assembly sums shared dofs in another order, a round-off difference that the
#    DEM cells amplify up to the Newton tolerance, 1e-2 of the internal force; see
#    coupled_ranks.sh);
#  - a checkpoint written under a cost-weighted partition (set 2) restarts: on 2 ranks the same weighted
#    partition is recreated and the last step is reproduced bit for bit; on 1 rank (the files
#    are partition-independent) to 1e-3.
# Usage: coupled_balance_ranks.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
mpirun() { mpiexec --allow-run-as-root --oversubscribe "$@"; }
. "$(dirname "$0")/balance_case.sh"
make_case "$prm" "$work/one" > "$work/one.prm"
make_case "$prm" "$work/two" > "$work/two.prm"
# The tiny case's own final strain (0.004), not make_case's 0.006: there the third step, at the
# cells' peak, sits at a DEM noise floor above the 1e-2 tolerance on 1 and on 2 ranks alike
# (found 2026-12-15: both runs stopped after 2 steps), and this test is about balancing.
for f in one two; do printf 'subsection Compression test\n  set final axial strain = 0.004\nend\n' >> "$work/$f.prm"; done
"$meniscus" bvp "$work/one.prm" > "$work/log1" 2>&1 || { cat "$work/log1"; exit 1; }
mpirun -np 2 "$meniscus" bvp "$work/two.prm" > "$work/log2" 2>&1 || { cat "$work/log2"; exit 1; }
grep "load balance" "$work/log2" || { echo "FAIL: no repartition on 2 ranks"; cat "$work/log2"; exit 1; }
compare() { # $1 $2 histories, $3 tolerance (relative to max(|x|, 1 Pa)); prints the largest difference
  /usr/bin/env python3 - "$1" "$2" "$3" <<'PY'
import csv, sys
a = [list(map(float, r)) for r in list(csv.reader(open(sys.argv[1])))[1:]]
b = [list(map(float, r)) for r in list(csv.reader(open(sys.argv[2])))[1:]]
assert len(a) == len(b) == 3, "steps: %d vs %d" % (len(a), len(b))
worst = max(abs(x - y) / max(abs(x), 1.0) for ra, rb in zip(a, b) for x, y in zip(ra[2:], rb[2:]))
print("largest relative difference:", worst)
assert worst <= float(sys.argv[3]), worst
PY
}
/usr/bin/env python3 - "$work/log2" "$work/two/summary.json" <<'PY'
import json, re, sys
moved, worst_before = [], 1.0
for line in open(sys.argv[1]):
    m = re.search(r"imbalance of the measured cell costs ([0-9.e+-]+) -> ([0-9.e+-]+) \(cells per rank ([0-9>/-]+)", line)
    if m:
        before, after = float(m.group(1)), float(m.group(2))
        worst_before = max(worst_before, before)
        counts = [c.split("->") for c in m.group(3).split("/")]
        if any(x != y for x, y in counts):
            moved.append(line.strip())
            assert after < before, "a repartition moved cells without lowering the imbalance: " + line
        assert after <= before * (1 + 1e-9), line
lb = json.load(open(sys.argv[2]))["results"]["load_balancing"]
print("repartitions:", lb["repartitions"], "| events:", lb["events"])
assert lb["repartitions"] == 3, "expected a balance check after each of the 3 steps"
print("moving repartitions:", len(moved), "| largest imbalance found:", worst_before)
# At an imbalance of 1.2 one rank holds 60 % of the work in its 4 mesh cells; handing one of
# them (15 % of the work on average) to the other rank balances better, so the weighted
# partition must move it, and the comparisons below then run on migrated cell states
# (measured: 1.27 -> 1.03 at the third check, 4->3 / 4->5 mesh cells).
if worst_before >= 1.2:
    assert moved, "imbalance %g but no repartition moved a cell" % worst_before
PY
compare "$work/one/history.csv" "$work/two/history.csv" 1e-3

# restart from the set before the last (written after a repartition) on 2 ranks: bitwise
cp -r "$work/two" "$work/two_restart"
sed -i "s|$work/two|$work/two_restart|" "$work/two.prm"
printf 'meniscus checkpoint index 1\nlatest 2 2\n' > "$work/two_restart/checkpoint.index"
mpirun -np 2 "$meniscus" bvp "$work/two.prm" --restart > "$work/log3" 2>&1 || { cat "$work/log3"; exit 1; }
grep -q "restarting from the checkpoint at t = 1.33.*step 2)" "$work/log3" || { echo "FAIL: restart"; cat "$work/log3"; exit 1; }
cmp "$work/two/history.csv" "$work/two_restart/history.csv" || { echo "FAIL: 2-rank restart after repartition differs"; exit 1; }
echo "ok: 2-rank restart after a repartition reproduces the last step bit for bit"
# the same checkpoint on 1 rank
cp -r "$work/two" "$work/one_restart"
sed -e "s|$work/two_restart|$work/one_restart|" "$work/two.prm" > "$work/one_restart.prm"
printf 'meniscus checkpoint index 1\nlatest 2 2\n' > "$work/one_restart/checkpoint.index"
"$meniscus" bvp "$work/one_restart.prm" --restart > "$work/log4" 2>&1 || { cat "$work/log4"; exit 1; }
compare "$work/two/history.csv" "$work/one_restart/history.csv" 1e-3
echo "ok"
