#!/usr/bin/env bash
# Failing writes: (1) an output directory the run may not write to (tests run as root, for whom
# chmod does not stop writes, so the run is made as user nobody with setpriv): refused with
# exit 2 and a message naming the directory, every earlier output byte-identical; (2) a write
# that fails in the middle of a run (file size limit below the checkpoint size, SIGXFSZ ignored
# so that write() fails with EFBIG as on a full disk): the run stops with a non-zero exit and a
# message, leaves no temporary file, and the earlier checkpoint sets and index stay intact and
# restartable. Usage: coupled_write_faults.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
chmod 755 "$work"
sed -e "s|OUTDIR|$work/out|" -e 's/initial step = 1/initial step = 0.5/' -e 's/maximum step = 1/maximum step = 0.5/' \
    -e 's/minimum step = 0.1/minimum step = 0.05/' "$prm" > "$work/case.prm"
printf 'set checkpoint interval = 1\n' >> "$work/case.prm"
chmod 644 "$work/case.prm"
"$meniscus" bvp "$work/case.prm" > "$work/log0" 2>&1 || { cat "$work/log0"; exit 1; }
snapshot() { (cd "$work/out" && find . -type f | sort | xargs sha256sum); }
snapshot > "$work/before.sha"

# (1) not writable by the user running it
if command -v setpriv > /dev/null && [ "$(id -u)" = 0 ]; then
  # MPI needs a session directory that nobody may write: its own HOME and TMPDIR
  mkdir -p "$work/nobody" && chmod 777 "$work/nobody"
  set +e
  setpriv --reuid=nobody --regid=nogroup --clear-groups env HOME="$work/nobody" TMPDIR="$work/nobody" \
    "$meniscus" bvp "$work/case.prm" > "$work/log1" 2>&1
  rc=$?
  set -e
  [ "$rc" = 2 ] || { echo "FAIL (read-only): exit $rc, expected 2"; cat "$work/log1"; exit 1; }
  grep -q "output directory = '$work/out' is not writable" "$work/log1" \
    || { echo "FAIL (read-only): message"; cat "$work/log1"; exit 1; }
  snapshot | cmp - "$work/before.sha" || { echo "FAIL (read-only): earlier outputs changed"; exit 1; }
  echo "ok (read-only): $(grep -m1 'not writable' "$work/log1")"
else
  echo "note: not root or no setpriv; read-only case skipped"
fi

# (2) a write fails mid-run: a fresh run into the same directory whose first checkpoint
# cannot be put in place (a directory squats on its name, so the final rename fails; a file
# size limit would also stop MPI's own start-up files)
mkdir "$work/out/checkpoint-000001.0.checkpoint"
snapshot > "$work/before.sha"
set +e
"$meniscus" bvp "$work/case.prm" > "$work/log2" 2>&1
rc=$?
set -e
[ "$rc" != 0 ] || { echo "FAIL (write fails): exit 0"; cat "$work/log2"; exit 1; }
grep -q "checkpoint .*could not be written.*the previous checkpoint is intact" "$work/log2" \
  || { echo "FAIL (write fails): message"; cat "$work/log2"; exit 1; }
! ls "$work/out" | grep -q '\.tmp' || { echo "FAIL (write fails): temporary file left"; ls "$work/out"; exit 1; }
for f in checkpoint.index checkpoint-000003.0.checkpoint checkpoint-000003.history.csv \
         checkpoint-000004.0.checkpoint checkpoint-000004.history.csv summary.json; do
  grep " ./$f\$" "$work/before.sha" > "$work/one.sha"
  (cd "$work/out" && sha256sum -c --quiet "$work/one.sha") || { echo "FAIL (write fails): $f changed"; exit 1; }
done
"$meniscus" bvp "$work/case.prm" --restart > "$work/log3" 2>&1 || { cat "$work/log3"; exit 1; }
grep -q "restarting from the checkpoint at t = 2 .*step 4)" "$work/log3" || { echo "FAIL: restart"; cat "$work/log3"; exit 1; }
grep " ./history.csv\$" "$work/before.sha" > "$work/one.sha"
(cd "$work/out" && sha256sum -c --quiet "$work/one.sha") || { echo "FAIL: restored history differs"; exit 1; }
echo "ok (write fails, exit $rc): $(grep -m1 'could not be written' "$work/log2")"
