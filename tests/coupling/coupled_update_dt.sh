#!/usr/bin/env bash
# 'update time step factor' (DEM cells) changes how the Gauss-point updates are integrated, not
# the sample: (1) set to the preparation's own factor (0.1) it reproduces the default run bit for
# bit; (2) at 0.2, with the strain cap raised with it, the run starts from the same packings
# (the same initial out-of-balance, computed before any update) and its updates take fewer DEM
# steps. Usage: coupled_update_dt.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
run() { # name, extra DEM-cells lines
  sed "s|OUTDIR|$work/$1|" "$prm" > "$work/$1.prm"
  printf 'subsection DEM cells\n%b\nend\n' "$2" >> "$work/$1.prm"
  "$meniscus" bvp "$work/$1.prm" > "$work/$1.log" 2>&1 || { cat "$work/$1.log"; exit 1; }
  grep -q "reached the end of the load program" "$work/$1.log" || { echo "FAIL: $1 did not complete"; cat "$work/$1.log"; exit 1; }
}
run default ""
run same "  set update time step factor = 0.1"
run double "  set update time step factor = 0.2\n  set maximum strain per step = 2e-5"
cmp "$work/default/history.csv" "$work/same/history.csv" || { echo "FAIL: factor 0.1 (the preparation's) changed the run"; exit 1; }
balance() { grep "initial state is out of balance" "$work/$1.log"; }
[ "$(balance default)" = "$(balance double)" ] || { echo "FAIL: other packings at factor 0.2: $(balance default) / $(balance double)"; exit 1; }
/usr/bin/env python3 - "$work" <<'PY'
import json, sys
mean = {k: json.load(open("%s/%s/summary.json" % (sys.argv[1], k)))["results"]["dem_costs"]["dem_steps_per_update_mean"]
        for k in ("default", "double")}
print("mean DEM steps per update:", mean)
assert mean["double"] < mean["default"], "the doubled time step did not shorten the updates"
print("ok")
PY
