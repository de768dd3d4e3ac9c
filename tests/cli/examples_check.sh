#!/usr/bin/env bash
# Every shipped parameter file (examples/bvp, examples/rve, examples/shear_box) reads without
# error under 'meniscus <command> FILE --check': entry names, allowed values, includes. The
# multiscale examples take minutes to hours, so no test runs them whole; this catches one that
# no longer parses (a renamed entry, a value outside its new range) before a user does. A file
# with a misspelt entry must fail the same check, or the check proves nothing.
# Usage: examples_check.sh meniscus project_dir   (includes are resolved from project_dir)
set -eu
meniscus="$1"; cd "$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
n=0
for pair in bvp:bvp rve:rve shear_box:shear-box; do
  dir=${pair%%:*}; cmd=${pair#*:}
  for e in examples/$dir/*.prm; do
    "$meniscus" "$cmd" "$e" --check > "$work/out" 2>&1 || { echo "FAIL: $cmd $e"; cat "$work/out"; exit 1; }
    grep -q "reads without error" "$work/out" || { echo "FAIL: $cmd $e: no confirmation"; cat "$work/out"; exit 1; }
    n=$((n + 1))
  done
done
[ "$n" -ge 31 ] || { echo "FAIL: checked $n files, expected the 31 shipped"; exit 1; }
# the check must see a misspelt entry (exit 2, bad input, naming the entry) and run nothing
printf 'include examples/bvp/biaxial_dry.prm\nset output directory = %s/never\nsubsection DEM cells\n  set inertial numbr = 1e-3\nend\n' \
  "$work" > "$work/typo.prm"
rc=0; "$meniscus" bvp "$work/typo.prm" --check > "$work/out" 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: a misspelt entry gave exit $rc, expected 2"; cat "$work/out"; exit 1; }
grep -q "inertial numbr" "$work/out" || { echo "FAIL: the error does not name the entry"; cat "$work/out"; exit 1; }
[ ! -e "$work/never" ] || { echo "FAIL: --check wrote output"; exit 1; }
echo "ok: $n example files read without error; a misspelt entry is refused"
