#!/usr/bin/env bash
# The tiny coupled biaxial (2 elements, 8 DEM cells) on one rank with 'material threads' = 1 and
# 2: the assembly sums the points' answers in cell order whatever thread computed them, so the
# histories must agree bitwise. Usage: coupled_threads.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
for n in 1 2; do
  sed -e "s|OUTDIR|$work/out$n|" -e 's/cells high         = 1/cells high         = 2/' "$prm" > "$work/case$n.prm"
  # 17 significant digits: every double of the history reads back exactly, so cmp is bitwise
  printf 'set material threads = %s\nsubsection Output\n  set history digits = 17\nend\n' "$n" >> "$work/case$n.prm"
  # Unbound, so that the two threads may use two cores.
  mpiexec --allow-run-as-root --oversubscribe --bind-to none -np 1 "$meniscus" bvp "$work/case$n.prm" \
    > "$work/log$n" 2>&1 || { cat "$work/log$n"; exit 1; }
done
cmp "$work/out1/history.csv" "$work/out2/history.csv" || { diff "$work/out1/history.csv" "$work/out2/history.csv"; exit 1; }
/usr/bin/env python3 - "$work/out1/summary.json" "$work/out2/summary.json" <<'PY'
import json, sys
for n, path in enumerate(sys.argv[1:], start=1):
    r = json.load(open(path))["results"]
    assert r["material_threads"] == n, (n, r["material_threads"])
    idle = r["timing_across_ranks"]["assembly: material threads idle, summed over threads, max over ranks [s]"]
    assert idle >= 0.0 and (n > 1 or idle == 0.0), (n, idle)
    assert r["steps"] >= 2, r["steps"]
print("histories bitwise equal with 1 and 2 material threads; summaries ok")
PY
