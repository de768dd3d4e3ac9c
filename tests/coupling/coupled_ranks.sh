#!/usr/bin/env bash
# The same tiny coupled biaxial (2 elements, 8 DEM cells) on 1 and 2 MPI ranks: the cells do not
# know their rank (packings chosen by position), so the histories agree to the solver and
# Newton tolerances. Usage: coupled_ranks.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
for n in 1 2; do
  sed -e "s|OUTDIR|$work/out$n|" -e 's/cells high         = 1/cells high         = 2/' "$prm" > "$work/case$n.prm"
  mpiexec --allow-run-as-root --oversubscribe -np $n "$meniscus" bvp "$work/case$n.prm" > "$work/log$n" 2>&1 \
    || { cat "$work/log$n"; exit 1; }
done
/usr/bin/env python3 - "$work/out1/history.csv" "$work/out2/history.csv" <<'PY'
import csv, sys
a = [list(map(float, r)) for r in list(csv.reader(open(sys.argv[1])))[1:]]
b = [list(map(float, r)) for r in list(csv.reader(open(sys.argv[2])))[1:]]
assert len(a) == len(b) and a, "different number of steps: %d vs %d" % (len(a), len(b))
worst = 0.0
for ra, rb in zip(a, b):
    for x, y in zip(ra[2:], rb[2:]):
        worst = max(worst, abs(x - y) / max(abs(x), 1.0))
print("largest relative difference 1 vs 2 ranks:", worst)
# Newton stops at 1e-2 of the internal force: two runs that differ only by round-off in the
# assembly order may stop at different iterates; 1e-3 of the stresses bounds that.
assert worst < 1e-3, worst
print("ok")
PY
# The parallel part of the assemblies is timed per rank (summary.json, timing_across_ranks): on
# one rank both ends are the same number, and on either the waiting and the communication fit
# in the run's wall time.
/usr/bin/env python3 - "$work/out1/summary.json" "$work/out2/summary.json" <<'PY'
import json, sys
for n, path in enumerate(sys.argv[1:], start=1):
    s = json.load(open(path))
    t, wall = s["results"]["timing_across_ranks"], s["wall_time_s"]
    for part in ("assembly: wait for the slower rank", "assembly: communication"):
        lo, hi = t[part + ", min over ranks [s]"], t[part + ", max over ranks [s]"]
        assert 0.0 <= lo <= hi < wall, (n, part, lo, hi, wall)
        if n == 1:
            assert lo == hi, (part, lo, hi)
    assert t["assembly: communication, max over ranks [s]"] > 0.0
    assert t["assembly: wait for the slower rank, max over ranks [s]"] > 0.0  # the barrier is timed
print("timing across ranks ok")
PY
