#!/usr/bin/env bash
# Fault: `kill -9` in the middle of a multiscale run, then `--restart`. A tiny coupled biaxial
# (1 element, 4 DEM cells) of 12 load steps writes a checkpoint after every step; it is killed
# once the checkpoint index names two complete sets, restarted, and its final load-displacement
# history must equal, byte for byte, that of the same run left alone (one rank: the same cells
# see the same increments in the same order, and the DEM is deterministic).
# Usage: coupled_kill_restart.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
# pid 0 until the run starts: 'kill -9 0' would kill the whole process group (ctest included).
work=$(mktemp -d); trap 'if [ "$pid" -gt 0 ]; then kill -9 $pid 2>/dev/null || true; fi; rm -rf "$work"' EXIT
pid=0
make_case() { # $1 output directory
  sed -e "s|OUTDIR|$1|" -e 's/initial step = 1/initial step = 0.1666666666667/' \
      -e 's/maximum step = 1/maximum step = 0.1666666666667/' -e 's/minimum step = 0.1/minimum step = 0.02/' \
      -e 's/final axial strain = 0.004/final axial strain = 0.012/' "$prm"
  printf 'set checkpoint interval = 1\n'
}
make_case "$work/ref" > "$work/ref.prm"
make_case "$work/out" > "$work/case.prm"
"$meniscus" bvp "$work/ref.prm" > "$work/ref.log" 2>&1 || { cat "$work/ref.log"; exit 1; }
# 12 load steps, more if Newton cut back: the restarted run must reproduce them all.
steps=$(($(wc -l < "$work/ref/history.csv") - 1))
[ "$steps" -ge 12 ] || { echo "FAIL: expected at least 12 steps"; cat "$work/ref/history.csv"; exit 1; }

"$meniscus" bvp "$work/case.prm" > "$work/run1.log" 2>&1 &
pid=$!
# wait until the index names a latest and a previous set, the latest at step >= 3
for _ in $(seq 1 3000); do
  if [ -f "$work/out/checkpoint.index" ] && grep -q '^previous' "$work/out/checkpoint.index" \
     && [ "$(awk '/^latest/ {print $2}' "$work/out/checkpoint.index")" -ge 3 ]; then break; fi
  kill -0 $pid 2>/dev/null || break
  sleep 0.05
done
if ! kill -9 $pid 2>/dev/null; then echo "FAIL: the run ended before it could be killed"; cat "$work/run1.log"; exit 1; fi
wait $pid 2>/dev/null || true
rows_at_kill=$(($(wc -l < "$work/out/history.csv") - 1))
latest=$(awk '/^latest/ {print $2}' "$work/out/checkpoint.index")
echo "killed after $rows_at_kill converged steps; latest checkpoint at step $latest"
[ "$rows_at_kill" -lt "$steps" ] || { echo "FAIL: the run had finished"; exit 1; }

"$meniscus" bvp "$work/case.prm" --restart > "$work/run2.log" 2>&1 || { cat "$work/run2.log"; exit 1; }
grep -q "restarting from the checkpoint" "$work/run2.log" || { echo "FAIL: did not restart"; cat "$work/run2.log"; exit 1; }
if ! cmp "$work/ref/history.csv" "$work/out/history.csv"; then
  echo "FAIL: history after kill -9 and restart differs from the uninterrupted run"
  diff "$work/ref/history.csv" "$work/out/history.csv" || true
  exit 1
fi
echo "ok: killed at step $rows_at_kill, restarted from step $latest, identical history ($steps steps)"
