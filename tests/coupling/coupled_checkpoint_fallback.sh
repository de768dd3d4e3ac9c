#!/usr/bin/env bash
# Checkpoint faults: (1) a damaged newest checkpoint (one flipped payload byte) is detected by
# its checksum and the previous one is used, reproducing the uninterrupted history; (2) the same
# for a truncated newest checkpoint; (3) a checkpoint of another format version is refused with
# exit code 2 and a message naming the file and both versions; (4) with both sets damaged the
# restart is refused with exit 2. Usage: coupled_checkpoint_fallback.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed -e "s|OUTDIR|$work/out|" -e 's/initial step = 1/initial step = 0.5/' -e 's/maximum step = 1/maximum step = 0.5/' \
    -e 's/minimum step = 0.1/minimum step = 0.05/' "$prm" > "$work/case.prm"
printf 'set checkpoint interval = 1\n' >> "$work/case.prm"
"$meniscus" bvp "$work/case.prm" > "$work/log0" 2>&1 || { cat "$work/log0"; exit 1; }
cp "$work/out/history.csv" "$work/uninterrupted.csv"
[ "$(wc -l < "$work/uninterrupted.csv")" = 5 ] || { echo "FAIL: expected 4 steps"; exit 1; }
grep -q '^latest 4 1$' "$work/out/checkpoint.index" && grep -q '^previous 3 1$' "$work/out/checkpoint.index" \
  || { echo "FAIL: index does not name sets 4 and 3"; cat "$work/out/checkpoint.index"; exit 1; }
[ ! -e "$work/out/checkpoint-000002.0.checkpoint" ] || { echo "FAIL: set 2 was not removed"; exit 1; }
cp -r "$work/out" "$work/pristine"
newest="$work/out/checkpoint-000004.0.checkpoint"

restore() { rm -rf "$work/out"; cp -r "$work/pristine" "$work/out"; }
expect_fallback() { # $1 label, $2 expected message fragment
  set +e; "$meniscus" bvp "$work/case.prm" --restart > "$work/log" 2>&1; rc=$?; set -e
  [ "$rc" = 0 ] || { echo "FAIL ($1): exit $rc"; cat "$work/log"; exit 1; }
  grep -q "$2" "$work/log" || { echo "FAIL ($1): no message '$2'"; cat "$work/log"; exit 1; }
  grep -q "falling back to the previous checkpoint" "$work/log" || { echo "FAIL ($1): no fallback"; cat "$work/log"; exit 1; }
  grep -q "restarting from the checkpoint at t = 1.5 .*step 3)" "$work/log" || { echo "FAIL ($1): not from set 3"; cat "$work/log"; exit 1; }
  cmp "$work/uninterrupted.csv" "$work/out/history.csv" || { echo "FAIL ($1): history differs"; exit 1; }
  echo "ok ($1): $(grep -m1 'checkpoint file' "$work/log")"
}

# (1) one byte flipped in the middle of the payload
python3 - "$newest" <<'PY'
import sys
p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[len(b) // 2] ^= 0x5A; open(p, "wb").write(b)
PY
expect_fallback damaged "is damaged (checksum mismatch)"

# (2) truncated (as a full disk would leave it if the write were not atomic)
restore
head -c 50000 "$newest" > "$newest.cut" && mv "$newest.cut" "$newest"
expect_fallback truncated "is truncated"

# (3) another format version: refused, exit 2, no fallback
restore
python3 - "$newest" <<'PY'
import struct, sys
p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[8:12] = struct.pack("<I", 1); open(p, "wb").write(b)
PY
set +e; "$meniscus" bvp "$work/case.prm" --restart > "$work/log" 2>&1; rc=$?; set -e
[ "$rc" = 2 ] || { echo "FAIL (version): exit $rc, expected 2"; cat "$work/log"; exit 1; }
grep -q "checkpoint-000004.0.checkpoint has format version 1; this build reads version" "$work/log" \
  || { echo "FAIL (version): message"; cat "$work/log"; exit 1; }
cmp "$work/pristine/history.csv" "$work/out/history.csv" || { echo "FAIL (version): history.csv was touched"; exit 1; }
echo "ok (version): $(grep -m1 'format version' "$work/log")"

# (4) both sets damaged: nothing usable, exit 2 naming both
restore
for f in "$work/out"/checkpoint-00000[34].0.checkpoint; do head -c 100 "$f" > "$f.cut"; mv "$f.cut" "$f"; done
set +e; "$meniscus" bvp "$work/case.prm" --restart > "$work/log" 2>&1; rc=$?; set -e
[ "$rc" = 2 ] || { echo "FAIL (both): exit $rc, expected 2"; cat "$work/log"; exit 1; }
grep -q "no usable checkpoint" "$work/log" || { echo "FAIL (both): message"; cat "$work/log"; exit 1; }
echo "ok (both damaged): refused with exit 2"
