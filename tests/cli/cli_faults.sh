#!/usr/bin/env bash
# Failing writes of `meniscus rve` (issue 8): an output directory that cannot be created, one that
# is not writable, and a write that fails in the middle of the run (the file-size limit stands in
# for a full disk). Each is reported with a message naming the path, ends with a non-zero exit,
# and leaves the outputs that existed before it complete and intact.
# Usage: cli_faults.sh path/to/meniscus
set -u
meniscus="$1"
work=$(mktemp -d)
chmod 755 "$work" # readable by the unprivileged user of the third case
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
p() { printf '%b' "$2" > "$work/$1"; chmod 644 "$work/$1"; echo "$work/$1"; }
run_in() { # parameter file of a small dry run (about 1 s) writing into $1
  p "$2" "set output directory = $1\nset progress = false\nset output interval = 20\nset number of stages = 1\nsubsection Packing\n  set number of grains = 30\nend\nsubsection Stage 1\n  set type = load\n  set velocity gradient = 0,1,0, 0,0,0, 0,0,0\n  set strain amount = 0.02\nend\n"
}
intact() { # intact DIR LABEL: the earlier outputs are unchanged and no temporary file is left
  if ! (cd "$1" && md5sum -c --quiet "$work/$2.md5"); then echo "FAIL ($2): an earlier output changed"; fails=$((fails+1)); fi
  if ls "$1" | grep -q '\.tmp\.'; then echo "FAIL ($2): a temporary file was left behind"; fails=$((fails+1)); fi
}

# A complete earlier run, whose outputs must survive every failure below.
out="$work/out"
expect 0 "rve: " -- "$meniscus" rve "$(run_in "$out" first.prm)"
(cd "$out" && md5sum summary.json history.csv final.cell final_spheres.txt) > "$work/out.md5"

# 1. The output directory lies under a regular file: it cannot be created.
: > "$work/file"
expect 2 "output directory = '$work/file/out' cannot be created: Not a directory" -- "$meniscus" rve "$(run_in "$work/file/out" a.prm)"
# 2. Under /proc, where nothing can be created.
expect 2 "output directory = '/proc/meniscus_out' cannot be created" -- "$meniscus" rve "$(run_in /proc/meniscus_out b.prm)"

# 3. Not writable: the earlier outputs belong to root (mode 755) and the run is unprivileged.
#    (Tests run as root, for whom permission bits do not block writes.)
as_nobody=(setpriv --reuid=nobody --regid=nogroup --clear-groups)
if command -v setpriv >/dev/null && [ "$(id -u)" = 0 ] && id nobody >/dev/null 2>&1 \
   && "${as_nobody[@]}" "$meniscus" --version >/dev/null 2>&1; then
  expect 2 "output directory = '$out' is not writable" -- "${as_nobody[@]}" "$meniscus" rve "$(run_in "$out" c.prm)"
  intact "$out" out
else
  echo "skip: read-only directory case (needs root, setpriv, and a build that user nobody can run)"
fi

# 4. A write fails in the middle of the run, as on a full disk: once the run has written its
#    first history.csv, its file-size limit is lowered (prlimit) to just above that size, with
#    SIGXFSZ ignored so that the next write fails with EFBIG instead of killing the process.
#    (The limit cannot be set before the start: MPI initialisation writes files of its own.)
#    history.csv is rewritten atomically every 200 rows, so the next rewrite fails. The run must
#    stop with exit 1 naming the file, history.csv on disk must be the last complete one (every
#    row as wide as the header), and the other earlier outputs unchanged.
mid="$work/mid"
expect 0 "rve: " -- "$meniscus" rve "$(run_in "$mid" d.prm)"
(cd "$mid" && md5sum summary.json final.cell final_spheres.txt) > "$work/mid.md5"
long=$(p long.prm "set output directory = $mid\nset progress = false\nset output interval = 10\nset number of stages = 1\nsubsection Packing\n  set number of grains = 200\nend\nsubsection Stage 1\n  set type = load\n  set velocity gradient = 0,1,0, 0,0,0, 0,0,0\n  set strain amount = 0.05\nend\n")
if command -v prlimit >/dev/null; then
  inode=$(stat -c %i "$mid/history.csv")
  (trap '' XFSZ; exec "$meniscus" rve "$long") > "$work/mid.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 1200); do
    [ "$(stat -c %i "$mid/history.csv" 2>/dev/null)" != "$inode" ] && break
    sleep 0.05
  done
  if ! prlimit --pid "$pid" --fsize=$(( $(stat -c %s "$mid/history.csv") + 4096 )); then
    wait "$pid"
    echo "FAIL: prlimit could not lower the file-size limit of the run"; fails=$((fails+1))
  fi
  wait "$pid"; rc=$?
  if [ "$rc" != 1 ] || ! grep -qE "run failed: writing '$mid/history.csv' failed \(disk full\?\); the previous file is intact" "$work/mid.log"; then
    echo "FAIL (exit $rc, want 1 and a message naming history.csv): failing write in the middle of the run"; cat "$work/mid.log"; fails=$((fails+1))
  else
    echo "ok: failing write in the middle of the run -> $rc: $(cat "$work/mid.log")"
  fi
  intact "$mid" mid
  if ! awk -F, 'NR == 1 { n = NF } NF != n { bad = 1 } END { exit bad || NR < 2 }' "$mid/history.csv"; then
    echo "FAIL: history.csv is not a complete table after the failed write"; fails=$((fails+1))
  fi
else
  echo "skip: failing write in the middle of the run (needs prlimit)"
fi

echo "$fails failure(s)"
[ "$fails" = 0 ]
