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
expect 2 "cell file.*cannot be opened" -- "$meniscus" rve "$(p cell.prm "set output directory = $work/out\nsubsection Packing\n  set cell file = $work/none.cell\nend\n")"
expect 2 "not a Meniscus cell file" -- "$meniscus" rve "$(p cell2.prm "set output directory = $work/out\nsubsection Packing\n  set cell file = $work/type.prm\nend\n")"
expect 2 "Stage 1|strain path" -- "$meniscus" rve "$(p path.prm "set output directory = $work/out\nsubsection Packing\n  set number of grains = 20\nend\nsubsection Stage 1\n  set type = path\n  set path file = $work/nofile.csv\nend\n")"
expect 2 "syntax|Line <1>" -- "$meniscus" rve "$(p syntax.prm 'this is not a parameter line\n')"
# a failed run leaves an earlier summary intact
mkdir -p "$work/keep" && echo '{"earlier": true}' > "$work/keep/summary.json"
expect 2 "initial solid fraction|cannot insert" -- "$meniscus" rve "$(p keep.prm "set output directory = $work/keep\nsubsection Packing\n  set number of grains = 300\n  set initial solid fraction = 0.45\n  set minimum diameter = 0.001\n  set maximum diameter = 0.001\nend\n")"
if ! grep -q earlier "$work/keep/summary.json"; then echo "FAIL: earlier summary.json overwritten"; fails=$((fails+1)); fi
echo "$fails failure(s)"
[ "$fails" = 0 ]
