#!/usr/bin/env python3
"""Where the DEM work of a multiscale run sits, from its Gauss-point VTU output.

Usage: gauss_point_work.py RESULT_DIR STEP [STEP ...]   (STEP as in the file names, e.g. 00020)

For each output step, reads the 'dem_steps' field (DEM steps of each point's last update) of
RESULT_DIR/solution_gauss_points_STEP*.vtu, every rank's piece, and prints the share of the
DEM steps run by the tenth of the points with the longest last update. The pieces are
deal.II's binary VTU: base64, zlib-compressed, behind a 16-byte header per array.
"""
import base64
import glob
import re
import struct
import sys
import zlib

TYPES = {"Float32": "f", "Float64": "d", "Int32": "i", "Int64": "q", "UInt8": "B"}


def arrays(path):
    text = open(path).read()
    out = {}
    header = len(base64.b64encode(b"\0" * 16))
    for m in re.finditer(r"<DataArray([^>]*)>([^<]*)</DataArray>", text):
        name = re.search(r'Name="([^"]*)"', m.group(1))
        if not name:
            continue
        kind = TYPES[re.search(r'type="([^"]*)"', m.group(1)).group(1)]
        raw = zlib.decompress(base64.b64decode(m.group(2).strip()[header:]))
        out[name.group(1)] = struct.unpack("<%d%s" % (len(raw) // struct.calcsize(kind), kind), raw)
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    for step in sys.argv[2:]:
        pieces = sorted(glob.glob("%s/solution_gauss_points_%s*.vtu" % (sys.argv[1], step)))
        if not pieces:
            sys.exit("%s: no solution_gauss_points_%s*.vtu in %s" % (sys.argv[0], step, sys.argv[1]))
        steps = sorted((s for p in pieces for s in arrays(p)["dem_steps"]), reverse=True)
        tenth = -(-len(steps) // 10)
        print("step %s: %d points, the longest tenth (%d) ran %.1f %% of the %d DEM steps"
              % (step, len(steps), tenth, 100.0 * sum(steps[:tenth]) / max(sum(steps), 1), sum(steps)))


if __name__ == "__main__":
    main()
