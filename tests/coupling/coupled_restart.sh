#!/usr/bin/env bash
# Checkpoint -> restart of the whole multiscale state reproduces the uninterrupted run: a tiny
# coupled biaxial of 6 load steps of 1/3 writes a checkpoint after step 5; `--restart` must recompute
# step 6 from it and give the same history, row for row. The checkpoint's time t = 5/3 is one the
# CSV cannot print exactly (1.666666667, above t), which the restart's row filter must allow for.
# The same again with step skipping on (a point answers steps from its tangent and its cell lags
# behind by the skipped strain): that lag, and the skipping state, must survive the restart too.
# And with predictor extrapolation and the secant tangent, and with wet cells (below).
# Usage: coupled_restart.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed -e "s|OUTDIR|$work/out|" -e 's/initial step = 1/initial step = 0.3333333333333/' \
    -e 's/maximum step = 1/maximum step = 0.3333333333333/' -e 's/minimum step = 0.1/minimum step = 0.05/' \
    "$prm" > "$work/case.prm"
printf 'set checkpoint interval = 5\n' >> "$work/case.prm"
# The tiny biaxial is homogeneous: its steps of 1.3e-3 axial strain are small enough to skip
# at this tolerance, with the error gate open so that steps 5 and 6 follow skipped steps.
sed -e "s|$work/out|$work/skip|" "$work/case.prm" > "$work/skip.prm"
printf 'subsection DEM cells\nset skip strain tolerance = 3e-3\nset skip error tolerance = 1\nset maximum skipped steps = 2\nend\n' >> "$work/skip.prm"
# And with the Newton devices of biaxial_512: steps 2-5 extrapolate the previous increment,
# step 6 follows the checkpoint and must not (a restarted run has no previous increment).
sed -e "s|$work/out|$work/extra|" "$work/case.prm" > "$work/extra.prm"
printf 'subsection Load stepping\nset extrapolate = true\nend\nsubsection DEM cells\nset tangent = secant\nend\nsubsection Newton\nset stagnation tolerance = 5e-2\nend\n' >> "$work/extra.prm"
check_restart() { # prm outdir
  "$meniscus" bvp "$1" > "$work/log1" 2>&1 || { cat "$work/log1"; exit 1; }
  cp "$2/history.csv" "$work/uninterrupted.csv"
  [ "$(wc -l < "$work/uninterrupted.csv")" = 7 ] || { echo "FAIL: expected 6 steps"; cat "$work/uninterrupted.csv"; exit 1; }
  ls "$2"/checkpoint-000005.0.checkpoint "$2"/checkpoint.index > /dev/null || { echo "FAIL: no checkpoint written"; exit 1; }
  cp "$2/summary.json" "$work/uninterrupted.json"
  "$meniscus" bvp "$1" --restart > "$work/log2" 2>&1 || { cat "$work/log2"; exit 1; }
  grep -q "restarting from the checkpoint" "$work/log2" || { echo "FAIL: did not restart"; cat "$work/log2"; exit 1; }
  if ! diff "$work/uninterrupted.csv" "$2/history.csv"; then echo "FAIL: restarted history differs ($1)"; exit 1; fi
}
check_restart "$work/skip.prm" "$work/skip"
skipped=$(grep -o '"point_steps_skipped": [0-9]*' "$work/uninterrupted.json" | grep -o '[0-9]*$' || true)
[ "${skipped:-0}" -ge 4 ] || { echo "FAIL: expected skipped steps, got '${skipped:-none}'"; cat "$work/uninterrupted.json"; exit 1; }
check_restart "$work/extra.prm" "$work/extra"
check_restart "$work/case.prm" "$work/out"
# And wet (w = 1 %): every cell's bridges, with their volumes and the water account, go through
# the checkpoint. The wet cells must carry a capillary cohesion (a deviator above the dry run's),
# or this would test a dry restart twice.
sed -e "s|$work/out|$work/wet|" "$work/case.prm" > "$work/wet.prm"
printf 'subsection DEM cells\nset water content = 0.01\nend\n' >> "$work/wet.prm"
check_restart "$work/wet.prm" "$work/wet"
/usr/bin/python3 - "$work/out/history.csv" "$work/wet/history.csv" <<'PY'
import csv, sys
last = lambda f: float(list(csv.DictReader(open(f)))[-1]["deviator_stress [Pa]"])
dry, wet = last(sys.argv[1]), last(sys.argv[2])
print("deviator at the last step: dry %.1f Pa, wet %.1f Pa" % (dry, wet))
assert wet > 1.05 * dry, "the wet cells carry no capillary cohesion"
PY
# a damaged checkpoint (the only set) is refused with exit code 2, naming it
for f in "$work/out"/checkpoint-*.checkpoint; do head -c 100 "$f" > "$f.cut"; mv "$f.cut" "$f"; done
set +e; "$meniscus" bvp "$work/case.prm" --restart > "$work/log3" 2>&1; rc=$?; set -e
[ "$rc" = 2 ] || { echo "FAIL: damaged checkpoint gave exit $rc"; cat "$work/log3"; exit 1; }
grep -q "checkpoint-000005.0.checkpoint is truncated" "$work/log3" || { echo "FAIL: message"; cat "$work/log3"; exit 1; }
echo "ok: restart reproduces the uninterrupted history (plain, wet, with step skipping, with extrapolation and the secant tangent); damaged checkpoint refused"
