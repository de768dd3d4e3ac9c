#!/usr/bin/env bash
# Per-Gauss-point output and packing snapshots of a tiny coupled biaxial (one Q1 element, 2 x 2
# Gauss points, each a DEM cell of 150 grains; 2 load steps):
# - solution_gauss_points_00002.vtu holds the 4 quadrature points at their reference positions,
#   each with its own fields, and the mesh VTU's cell value of every field is their mean;
# - the snapshots of the two points asked for, at steps 0 and 2, hold the 150 grains of the
#   nearest Gauss point's cell with their centroid on that point, and the cell moved between
#   the two steps.
# Usage: coupled_output.sh meniscus prm
set -eu
meniscus="$1"; prm="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed "s|OUTDIR|$work/out|" "$prm" > "$work/case.prm"
cat >> "$work/case.prm" <<'PRM'
subsection Output
  set snapshot points = 0.005, 0.02; 0.04, 0.09
  set snapshot steps  = 0, 2
end
PRM
"$meniscus" bvp "$work/case.prm" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
/usr/bin/python3 - "$work/out" <<'PY'
import base64, math, struct, sys, zlib
import xml.etree.ElementTree as ET
d = sys.argv[1]

def arrays(path, section):
    """Name -> list of values of the DataArrays under `section` (deal.II's zlib/base64 or ascii)."""
    piece = ET.parse(path).getroot().find("UnstructuredGrid/Piece")
    out = {}
    for a in piece.find(section).findall("DataArray"):
        if a.get("format") == "ascii":
            vals = [float(v) for v in (a.text or "").split()]
        else:
            text = "".join(a.text.split())
            n_blocks = struct.unpack("<I", base64.b64decode(text[:8] + "====")[:4])[0]
            head = ((3 + n_blocks) * 4 + 2) // 3 * 4
            raw = zlib.decompress(base64.b64decode(text[head:]))
            code = {"Float32": "f", "Float64": "d", "Int32": "i", "UInt8": "B"}[a.get("type")]
            vals = list(struct.unpack("<%d%s" % (len(raw) // struct.calcsize(code), code), raw))
        out[a.get("Name", "points")] = (vals, int(a.get("NumberOfComponents", "1")))
    return out

gp_points = arrays(d + "/solution_gauss_points_00002.vtu", "Points")["points"][0]
gp = arrays(d + "/solution_gauss_points_00002.vtu", "PointData")
mesh = arrays(d + "/solution_00002.vtu", "PointData")
xy = [(gp_points[3 * k], gp_points[3 * k + 1]) for k in range(len(gp_points) // 3)]
print("Gauss points:", xy)
assert len(xy) == 4, "expected 4 quadrature points, got %d" % len(xy)
# 2-point Gauss rule on the half specimen [0, 0.025] x [0, 0.1] (symmetry plane x = 0)
g = 1 / math.sqrt(3)
expected = sorted((0.0125 * (1 + sx * g), 0.05 * (1 + sy * g)) for sx in (-1, 1) for sy in (-1, 1))
for (x, y), (ex, ey) in zip(sorted(xy), expected):
    assert abs(x - ex) < 1e-7 and abs(y - ey) < 1e-7, "Gauss point (%g, %g), expected (%g, %g)" % (x, y, ex, ey)
for name in ("stress_yy_Pa_tension_positive", "strain_yy", "coordination", "solid_fraction", "dem_steps", "relax_steps"):
    assert name in gp, "field %s missing from the Gauss-point VTU: %s" % (name, sorted(gp))
    vals = gp[name][0]
    cell = mesh[name][0]
    # deal.II writes cell data as point data, once per vertex of the patch: all the cell's value
    mean = sum(vals) / len(vals)
    print(name, "points", vals, "mesh", cell[0])
    assert all(math.isfinite(v) for v in vals)
    assert abs(cell[0] - mean) <= 1e-5 * max(abs(mean), 1e-30), "%s: mesh %g against mean of points %g" % (name, cell[0], mean)
# the relaxation is part of each update's DEM steps: at least one window, at most all of them
assert all(0 < r <= n for r, n in zip(gp["relax_steps"][0], gp["dem_steps"][0])), "relax_steps not within dem_steps"
s = gp["stress_yy_Pa_tension_positive"][0]
assert max(s) > min(s), "the four points carry the same stress: not their own values"

for k, (px, py) in enumerate([(0.005, 0.02), (0.04, 0.09)]):  # the second lies outside the mesh
    near = min(xy, key=lambda q: math.hypot(q[0] - px, q[1] - py))
    cents = []
    for step in (0, 2):
        f = "%s/snapshot_%02d_grains_%05d.vtu" % (d, k, step)
        pts = arrays(f, "Points")["position"][0]
        r = arrays(f, "PointData")["radius"][0]
        n = len(pts) // 3
        assert n == 150 and len(r) == 150, "%s: %d grains" % (f, n)
        assert all(0.4e-3 - 1e-12 <= v <= 1.25e-3 + 1e-12 for v in r), "radii outside the packing's range"
        c = [sum(pts[3 * i + a] for i in range(n)) / n for a in range(3)]
        print(f, "centroid", c, "nearest Gauss point", near)
        assert abs(c[0] - near[0]) < 1e-7 and abs(c[1] - near[1]) < 1e-7 and abs(c[2]) < 1e-7
        cents.append(pts)
        net = arrays("%s/snapshot_%02d_network_%05d.vtu" % (d, k, step), "CellData")
        assert len(net["kind"][0]) > 150, "the network of a jammed cell has more contacts than grains"
        # dry cells: no capillary force; once loaded (the preparation is frictionless), their
        # Cundall-Strack springs carry tangential forces
        assert all(f == 0.0 for f in net["capillary_force"][0])
        ft = net["tangential_spring_force"][0]
        assert all(f >= 0.0 for f in ft)
        assert step == 0 or max(ft) > 0.0, "no tangential spring force in a loaded cell"
    moved = max(abs(a - b) for a, b in zip(*cents))
    assert moved > 0, "snapshot %d: the cell did not change between steps 0 and 2" % k
print("ok")
PY
