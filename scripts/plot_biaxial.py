#!/usr/bin/python3
"""Axial stress and volumetric strain against axial strain of the dry and wet multiscale
biaxial tests (compression positive). Usage: plot_biaxial.py OUT.png DIR_DRY DIR_WET"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(directory):
    """(axial strain [%], axial stress [Pa], volumetric strain [%]) from the start of the
    compression, and the confining pressure [Pa] the run's summary.json gives: the axial stress
    starts at it (the specimen is confined isotropically before the platen moves)."""
    rows = list(csv.reader(open(directory + "/history.csv")))
    cols = {h.split(" ")[0]: i for i, h in enumerate(rows[0])}
    data = [list(map(float, r)) for r in rows[1:]]
    p = float(json.load(open(directory + "/summary.json"))["parameters"]["Compression test"]["confining pressure"])
    return ([0.0] + [100 * r[cols["axial_strain"]] for r in data],
            [p] + [r[cols["axial_stress"]] for r in data],
            [0.0] + [100 * r[cols["volumetric_strain"]] for r in data], p)


out, dry, wet = sys.argv[1:4]
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
pressures = set()
for label, d, style in (("dry", dry, "o-"), ("wet, w = 1 %", wet, "s-")):
    e, s, v, p = read(d)
    pressures.add(p)
    a.plot(e, s, style, label=label)
    b.plot(e, v, style, label=label)
for p in sorted(pressures):
    a.axhline(p, color="grey", lw=0.8, ls="--", label="confining pressure %g Pa" % p)
a.set_xlabel("axial strain [%]")
a.set_ylabel("axial stress [Pa] (compression positive)")
a.legend()
b.set_xlabel("axial strain [%]")
b.set_ylabel("volumetric strain [%] (compression positive)")
b.legend()
fig.suptitle("Multiscale plane-strain biaxial test: periodic DEM cell at every Gauss point")
fig.tight_layout()
fig.savefig(out + ".tmp.png", dpi=120)
os.replace(out + ".tmp.png", out)
print("wrote", out)
