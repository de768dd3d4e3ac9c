#!/usr/bin/env bash
# Checkpoint -> restart of the whole multiscale state reproduces the uninterrupted run: a tiny
# coupled biaxial of 6 load steps of 1/3 writes a checkpoint after step 5; `--restart` must recompute
# step 6 from it and give the same history, row for row. The checkpoint's time t = 5/3 is one the
# CSV cannot print exactly (1.666666667, above t), which the restart's row filter must allow for.
# Usage: coupled_restart.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed -e "s|OUTDIR|$work/out|" -e 's/initial step = 1/initial step = 0.3333333333333/' \
    -e 's/maximum step = 1/maximum step = 0.3333333333333/' -e 's/minimum step = 0.1/minimum step = 0.05/' \
    "$prm" > "$work/case.prm"
printf 'set checkpoint interval = 5\n' >> "$work/case.prm"
"$meniscus" bvp "$work/case.prm" > "$work/log1" 2>&1 || { cat "$work/log1"; exit 1; }
cp "$work/out/history.csv" "$work/uninterrupted.csv"
[ "$(wc -l < "$work/uninterrupted.csv")" = 7 ] || { echo "FAIL: expected 6 steps"; cat "$work/uninterrupted.csv"; exit 1; }
ls "$work/out"/checkpoint-000005.0.checkpoint "$work/out"/checkpoint.index > /dev/null || { echo "FAIL: no checkpoint written"; exit 1; }
"$meniscus" bvp "$work/case.prm" --restart > "$work/log2" 2>&1 || { cat "$work/log2"; exit 1; }
grep -q "restarting from the checkpoint" "$work/log2" || { echo "FAIL: did not restart"; cat "$work/log2"; exit 1; }
if ! diff "$work/uninterrupted.csv" "$work/out/history.csv"; then echo "FAIL: restarted history differs"; exit 1; fi
# a damaged checkpoint (the only set) is refused with exit code 2, naming it
for f in "$work/out"/checkpoint-*.checkpoint; do head -c 100 "$f" > "$f.cut"; mv "$f.cut" "$f"; done
set +e; "$meniscus" bvp "$work/case.prm" --restart > "$work/log3" 2>&1; rc=$?; set -e
[ "$rc" = 2 ] || { echo "FAIL: damaged checkpoint gave exit $rc"; cat "$work/log3"; exit 1; }
grep -q "checkpoint-000005.0.checkpoint is truncated" "$work/log3" || { echo "FAIL: message"; cat "$work/log3"; exit 1; }
echo "ok: restart reproduces the uninterrupted history; damaged checkpoint refused"
