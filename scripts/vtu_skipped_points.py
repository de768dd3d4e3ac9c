#!/usr/bin/python3
"""Where the skipped steps of a DEM bvp run are: the median |strain_xy| of the output points with
skipped_steps > 0 against those with none, read from the VTU pieces of one output step (the
deal.II pieces `solution_NNNNN.RRRR.vtu` of `meniscus bvp`; their fields are per output vertex).

Usage: vtu_skipped_points.py PIECE.vtu [PIECE.vtu ...]
Reads the binary, zlib-compressed Float32 arrays deal.II writes (one compressed block per array:
a 16-byte header of uint32 counts, base64-encoded on its own, then the base64 data); anything
else is refused.
"""
import base64
import re
import statistics
import struct
import sys
import zlib


def arrays(path):
    text = open(path).read()
    if 'compressor="vtkZLibDataCompressor"' not in text:
        sys.exit(f"{path}: not a zlib-compressed VTU piece")
    out = {}
    pattern = r'<DataArray type="Float32"(?: NumberOfComponents="\d+")? Name="([^"]+)" format="binary">\s*([^<]*)<'
    for name, body in re.findall(pattern, text):
        body = body.strip()
        blocks, _, _, _ = struct.unpack("<4I", base64.b64decode(body[:24]))
        if blocks != 1:
            sys.exit(f"{path}: array {name} has {blocks} compressed blocks; this reader takes one")
        data = zlib.decompress(base64.b64decode(body[24:]))
        out[name] = struct.unpack(f"<{len(data) // 4}f", data)
    return out


fields = {}
for piece in sys.argv[1:]:
    for name, values in arrays(piece).items():
        fields.setdefault(name, []).extend(values)
points = list(zip(fields["skipped_steps"], fields["strain_xy"]))
skipped = [abs(e) for k, e in points if k > 0]
never = [abs(e) for k, e in points if k == 0]
print(f"output points: {len(points)}; with skipped steps: {len(skipped)}; without: {len(never)}")
if skipped:
    print(f"median |strain_xy| where skipped_steps > 0: {statistics.median(skipped):.4g}")
if never:
    print(f"median |strain_xy| where skipped_steps = 0: {statistics.median(never):.4g}")
