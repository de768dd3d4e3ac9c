#!/usr/bin/env bash
# Bad input is refused with exit code 2 and a message naming the file, line/entry and value;
# nothing earlier is overwritten. Usage: cli_errors.sh path/to/meniscus
set -u
meniscus="$1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
expect() { # expect CODE PATTERN -- command...
  local code="$1" pattern="$2"; shift 3
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" != "$code" ]; then echo "FAIL (exit $rc, want $code): $*"; echo "$out"; fails=$((fails+1)); return; fi
  if ! grep -qE -- "$pattern" <<<"$out"; then echo "FAIL (message lacks /$pattern/): $*"; echo "$out"; fails=$((fails+1)); return; fi
  echo "ok: $* -> $rc"
}
p() { printf '%b' "$2" > "$work/$1"; echo "$work/$1"; }

expect 0 "rve" -- "$meniscus" --help
expect 0 "meniscus [0-9]" -- "$meniscus" --version
# The revision in --version and summary.json is the checkout's at the last build
# (cmake/git_revision.cmake): a configure-time one went stale after later commits.
if rev=$(git -C "$(dirname "$0")" describe --always --dirty 2>/dev/null); then
  expect 0 "^meniscus [0-9.]+ \($rev\)$" -- "$meniscus" --version
fi
expect 2 "known commands: rve" -- "$meniscus" nosuchcommand x.prm
expect 0 "number of grains" -- "$meniscus" rve --print-parameters
expect 0 "Allowed: " -- "$meniscus" rve --print-parameters
expect 2 "does not exist" -- "$meniscus" rve "$work/missing.prm"
expect 2 "extension" -- "$meniscus" rve "$(p bad.txt 'x')"
expect 2 "Line <3>.*numbr of grains" -- "$meniscus" rve "$(p misspelt.prm 'set output directory = x\nsubsection Packing\n  set numbr of grains = 100\nend\n')"
expect 2 "abc.*|number of grains" -- "$meniscus" rve "$(p type.prm 'subsection Packing\n  set number of grains = abc\nend\n')"
expect 2 "density" -- "$meniscus" rve "$(p nan.prm 'subsection Material\n  set density = nan\nend\n')"
expect 2 "density" -- "$meniscus" rve "$(p inf.prm 'subsection Material\n  set density = inf\nend\n')"
expect 2 "normal stiffness" -- "$meniscus" rve "$(p neg.prm 'subsection Material\n  set normal stiffness = -1e4\nend\n')"
expect 2 "minimum diameter" -- "$meniscus" rve "$(p diam.prm 'subsection Packing\n  set minimum diameter = 0.003\nend\n')"
expect 2 "time step factor" -- "$meniscus" rve "$(p dt.prm 'subsection Numerics\n  set time step factor = 0.8\nend\n')"
# the viscous friction's own limit (dt <= m_min / (14 gamma_t)), known once the grains are
expect 2 "visc.prm': time step factor = 0.1 .* viscous friction .*tangential viscosity <= [0-9.e-]+ N s/m" -- "$meniscus" rve "$(p visc.prm "set output directory = $work/visc\nset number of stages = 0\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Material\n  set tangential law = viscous-coulomb\n  set tangential viscosity = 0.5\nend\n")"
expect 2 "cell file.*cannot be opened" -- "$meniscus" rve "$(p cell.prm "set output directory = $work/out\nset number of stages = 0\nsubsection Packing\n  set cell file = $work/none.cell\nend\n")"
expect 2 "not a Meniscus cell file" -- "$meniscus" rve "$(p cell2.prm "set output directory = $work/out\nset number of stages = 0\nsubsection Packing\n  set cell file = $work/type.prm\nend\n")"
expect 2 "Stage 1|strain path" -- "$meniscus" rve "$(p path.prm "set output directory = $work/out\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Stage 1\n  set type = path\n  set path file = $work/nofile.csv\nend\n")"
expect 2 "syntax|Line <1>" -- "$meniscus" rve "$(p syntax.prm 'this is not a parameter line\n')"
# a failed run leaves an earlier summary intact
mkdir -p "$work/keep" && echo '{"earlier": true}' > "$work/keep/summary.json"
expect 2 "initial solid fraction|cannot insert" -- "$meniscus" rve "$(p keep.prm "set output directory = $work/keep\nset number of stages = 0\nsubsection Packing\n  set number of grains = 300\n  set initial solid fraction = 0.45\n  set minimum diameter = 0.001\n  set maximum diameter = 0.001\nend\n")"
if ! grep -q earlier "$work/keep/summary.json"; then echo "FAIL: earlier summary.json overwritten"; fails=$((fails+1)); fi

# --- Robustness campaign (issue 8): damaged input files, each refused with exit 2 and a message
# naming the file, the line, the value and what is allowed; an earlier run's outputs in the
# same output directory stay byte for byte what they were.
earlier="$work/earlier"
mkdir -p "$earlier"
for f in summary.json history.csv final.cell final_spheres.txt; do echo "earlier $f" > "$earlier/$f"; done
(cd "$earlier" && md5sum summary.json history.csv final.cell final_spheres.txt) > "$work/earlier.md5"
small="set output directory = $earlier\nset progress = false\nsubsection Packing\n  set number of grains = 20\n"
# A real cell file and sphere list to damage, from a tiny run of its own.
good="$work/good"
expect 0 "rve: " -- "$meniscus" rve "$(p good.prm "set output directory = $good\nset progress = false\nset number of stages = 0\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Material\n  set water content = 0.01\nend\n")"
cell="$good/final.cell"; spheres="$good/final_spheres.txt"
nostage="set number of stages = 0\n"
with_cell() { p "$1" "${nostage}${small}  set cell file = $2\nend\n"; }
with_spheres() { p "$1" "${nostage}${small}  set sphere file = $2\nend\n"; }
: > "$work/empty.cell"
expect 2 "empty.cell.*line 1.*empty" -- "$meniscus" rve "$(with_cell c1.prm "$work/empty.cell")"
head -n "$(( $(wc -l < "$cell") / 2 ))" "$cell" > "$work/truncated.cell"
expect 2 "truncated.cell', line [0-9]+: .*(truncated|ends before)" -- "$meniscus" rve "$(with_cell c2.prm "$work/truncated.cell")"
sed '8s/^[^ ]*/0x1.8p-4garbage/' "$cell" > "$work/corrupt.cell"
expect 2 "corrupt.cell', line 8: cannot read radius from '0x1.8p-4garbage' \(allowed: a finite number\)" -- "$meniscus" rve "$(with_cell c3.prm "$work/corrupt.cell")"
sed '9s/^[^ ]*/-0x1p-10/' "$cell" > "$work/negative.cell"
expect 2 "negative.cell', line 9: grain 1: radius -0.0009765625 m .* must be positive" -- "$meniscus" rve "$(with_cell c4.prm "$work/negative.cell")"
sed '1s/meniscus-cell 2/meniscus-cell 3/' "$cell" > "$work/v3.cell"
expect 2 "v3.cell', line 1: format version 3 is not supported \(this build reads version 2\)" -- "$meniscus" rve "$(with_cell c5.prm "$work/v3.cell")"
sed 's/^grains 20$/grains 2000000/' "$cell" > "$work/count.cell"
expect 2 "count.cell', line 7: declares 2000000 grains, more than the file can hold" -- "$meniscus" rve "$(with_cell c6.prm "$work/count.cell")"
{ cat "$cell"; cat "$cell"; } > "$work/twice.cell"
expect 2 "twice.cell', line [0-9]+: unexpected text after 'end'" -- "$meniscus" rve "$(with_cell c7.prm "$work/twice.cell")"
sed 's/^pairs \([0-9]*\) 1$/pairs \1 0/' "$cell" > "$work/flag.cell"
expect 2 "flag.cell', line [0-9]+: bridge flag 0 contradicts the capillary flag 1" -- "$meniscus" rve "$(with_cell c8.prm "$work/flag.cell")"
: > "$work/empty.txt"
expect 2 "sphere list '.*empty.txt' holds 0 sphere" -- "$meniscus" rve "$(with_spheres s1.prm "$work/empty.txt")"
head -n 5 "$spheres" > "$work/trunc.txt"; tail -n 1 "$spheres" | cut -d' ' -f1-2 >> "$work/trunc.txt"
expect 2 "trunc.txt', line 6: 2 numbers, expected 4 or 5: 'x y z r' \[m\] or 'x y z r rho'" -- "$meniscus" rve "$(with_spheres s2.prm "$work/trunc.txt")"
sed '4s/ [^ ]*$/ 1e-3abc/' "$spheres" > "$work/corrupt.txt"
expect 2 "corrupt.txt', line 4: '1e-3abc' is not a finite number" -- "$meniscus" rve "$(with_spheres s3.prm "$work/corrupt.txt")"
sed '5s/ [^ ]*$/ -0.0007/' "$spheres" > "$work/negative.txt"
expect 2 "negative.txt', line 5: radius r = -0.000700 m is not allowed \(must be > 0 m\)" -- "$meniscus" rve "$(with_spheres s4.prm "$work/negative.txt")"
sed '1s/^# cell .*/# cell 0 0 0 0 0 0 0 0 0/' "$spheres" > "$work/singular.txt"
expect 2 "singular.txt', line 1: the cell matrix is singular" -- "$meniscus" rve "$(with_spheres s5.prm "$work/singular.txt")"
printf '0 0 0 0.001\n0.0005 0 0 0.001\n' > "$work/thin.txt"
expect 2 "sphere list '.*thin.txt': periodic cell too thin" -- "$meniscus" rve "$(with_spheres s6.prm "$work/thin.txt")"
printf '0.001\nabc\n' > "$work/diameters.txt"
expect 2 "diameter list '.*diameters.txt', line 2: 'abc' is not a finite number" -- "$meniscus" rve "$(p d1.prm "${nostage}${small}  set size distribution = list\n  set diameter file = $work/diameters.txt\nend\n")"
printf '0 0.01 0 0 0 0 0 0 0\n0 1e30 0 0 0 0 0 0 0\n' > "$work/absurd.csv"
expect 2 "absurd.csv', line 2: increment component 1000000000000000019884624838656.000000 is not allowed \(\|component\| <= 1" -- "$meniscus" rve "$(p path2.prm "${small}end\nsubsection Stage 1\n  set type = path\n  set path file = $work/absurd.csv\nend\n")"
expect 2 "Stage 1': velocity gradient = 0 is not allowed for a load stage" -- "$meniscus" rve "$(p load0.prm "${small}end\nsubsection Stage 1\n  set type = load\nend\n")"
if ! (cd "$earlier" && md5sum -c --quiet "$work/earlier.md5"); then echo "FAIL: an earlier output was overwritten by a refused run"; fails=$((fails+1)); fi
# Water beyond the pendular range: a warning with the reason (the run goes on), also in summary.json.
expect 0 "warning: subsection 'Material', water content = 0.08 is above 0.05, the end of the pendular regime: bridges merge" -- "$meniscus" rve "$(p wet.prm "set output directory = $work/wet\nset progress = false\nset number of stages = 0\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Material\n  set water content = 0.08\nend\n")"
grep -q '"message": "subsection .Material., water content = 0.08 is above 0.05' "$work/wet/summary.json" || { echo "FAIL: pendular warning missing from summary.json"; fails=$((fails+1)); }
expect 0 "rve: " -- "$meniscus" rve "$(p dry_ok.prm "set output directory = $work/wet2\nset progress = false\nset number of stages = 0\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Material\n  set water content = 0.05\nend\n")"
if grep -q "pendular" "$work/wet2/summary.json"; then echo "FAIL: warning at w = 0.05, inside the pendular range"; fails=$((fails+1)); fi
# A mesh file that does not parse (bvp): bad input naming the file; an earlier summary stays.
printf '$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\nnot numbers\n' > "$work/bad.msh"
mkdir -p "$work/mesh_out" && echo '{"earlier": true}' > "$work/mesh_out/summary.json"
expect 2 "mesh file = '$work/bad.msh' is not a Gmsh mesh this reader accepts" -- "$meniscus" bvp "$(p badmesh.prm "set output directory = $work/mesh_out\nsubsection Problem\n  set mesh file = $work/bad.msh\nend\n")"
grep -q earlier "$work/mesh_out/summary.json" || { echo "FAIL: earlier summary.json overwritten by a refused mesh"; fails=$((fails+1)); }
# An iteration budget without the bound it accepts under would do nothing: refused.
expect 2 "accept after iterations = 1 needs a stagnation tolerance > 0" -- "$meniscus" bvp "$(p budget.prm "set output directory = $work/lp\nsubsection Newton\n  set accept after iterations = 1\nend\n")"
# The load program (bvp): each refusal names the parameter, the value and what is allowed.
expect 2 "load program = '0:0, 1:1, 1:2': pseudo-times must increase strictly" -- "$meniscus" bvp "$(p lp1.prm "set output directory = $work/lp\nsubsection Problem\n  set load program = 0:0, 1:1, 1:2\nend\n")"
expect 2 "load program = '0:0, 1:3': load time 3 is outside the problem's program \\[0, 2\\]" -- "$meniscus" bvp "$(p lp2.prm "set output directory = $work/lp\nsubsection Problem\n  set load program = 0:0, 1:3\nend\n")"
expect 2 "'1-2' is not a pair t:s of two numbers" -- "$meniscus" bvp "$(p lp3.prm "set output directory = $work/lp\nsubsection Problem\n  set load program = 0:0, 1-2\nend\n")"
expect 2 "must start at 0:0" -- "$meniscus" bvp "$(p lp4.prm "set output directory = $work/lp\nsubsection Problem\n  set load program = 0:1, 1:2\nend\n")"
expect 2 "water content = '0.01 - 0.02\\*t' evaluates to -[0-9.e-]+ at a Gauss point at t = [0-9.]+; allowed: 0 <= w <= 1" -- "$meniscus" bvp "$(p lp5.prm "set output directory = $work/lp\nsubsection Problem\n  set load program = 0:0, 1:1\nend\nsubsection Material\n  set material = dem\nend\nsubsection DEM cells\n  set water content = 0.01 - 0.02*t\n  subsection Packing\n    set number of grains = 30\n  end\nend\n")"
# The surrogate at a yield ratio of 1 would answer on the yield surface itself.
expect 2 "surrogate yield ratio = 1; allowed: 0 \\(off\\) or 0 < ratio < 1" -- "$meniscus" bvp "$(p surr.prm "set output directory = $work/lp\nsubsection Material\n  set material = dem\nend\nsubsection DEM cells\n  set surrogate yield ratio = 1\nend\n")"
# Snapshot points (bvp): a bad coordinate, a point of the wrong dimension, a closed-form material.
expect 2 "snapshot points = '0.01, abc': 'abc' is not a finite number" -- "$meniscus" bvp "$(p snap1.prm "set output directory = $work/lp\nsubsection Material\n  set material = dem\nend\nsubsection Output\n  set snapshot points = 0.01, abc\n  set snapshot steps = 1\nend\n")"
expect 2 "snapshot points: a point with 3 coordinates in a 2D problem" -- "$meniscus" bvp "$(p snap2.prm "set output directory = $work/lp\nsubsection Material\n  set material = dem\nend\nsubsection Output\n  set snapshot points = 0.01, 0.02, 0\n  set snapshot steps = 1\nend\n")"
expect 2 "snapshot points are given with material = drucker-prager; allowed: only with material = dem" -- "$meniscus" bvp "$(p snap3.prm "set output directory = $work/lp\nsubsection Output\n  set snapshot points = 0.01, 0.02\n  set snapshot steps = 1\nend\n")"
expect 2 "snapshot points = '0.01, 0.02' with no snapshot steps" -- "$meniscus" bvp "$(p snap4.prm "set output directory = $work/lp\nsubsection Material\n  set material = dem\nend\nsubsection Output\n  set snapshot points = 0.01, 0.02\nend\n")"
# The shear box (meniscus shear-box): misspelt entry, value out of range, diameters in the wrong
# order; each refusal names the entry and the value, and an earlier summary stays.
expect 0 "normal stress" -- "$meniscus" shear-box --print-parameters
mkdir -p "$work/box" && echo '{"earlier": true}' > "$work/box/summary.json"
expect 2 "Line <3>.*normal stres" -- "$meniscus" shear-box "$(p box1.prm "set output directory = $work/box\nsubsection Shear box\n  set normal stres = 300\nend\n")"
expect 2 "^        normal stress$" -- "$meniscus" shear-box "$(p box2.prm "set output directory = $work/box\nsubsection Shear box\n  set normal stress = -300\nend\n")"
expect 2 "minimum diameter = 0.003000 m exceeds maximum diameter = 0.002500 m" -- "$meniscus" shear-box "$(p box3.prm "set output directory = $work/box\nsubsection Shear box\n  set minimum diameter = 0.003\nend\n")"
grep -q earlier "$work/box/summary.json" || { echo "FAIL: earlier shear-box summary.json overwritten by a refused run"; fails=$((fails+1)); }

echo "$fails failure(s)"
[ "$fails" = 0 ]
