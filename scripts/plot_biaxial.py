#!/usr/bin/python3
"""Axial stress and volumetric strain against axial strain of the dry and wet multiscale
biaxial tests (compression positive). Usage: plot_biaxial.py OUT.png DIR_DRY DIR_WET"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read(directory):
    rows = list(csv.reader(open(directory + "/history.csv")))
    head = rows[0]
    cols = {h.split(" ")[0]: i for i, h in enumerate(head)}
    data = [list(map(float, r)) for r in rows[1:]]
    return ([0.0] + [r[cols["axial_strain"]] for r in data],
            [None] + [r[cols["axial_stress"]] for r in data],
            [0.0] + [r[cols["volumetric_strain"]] for r in data])


out, dry, wet = sys.argv[1:4]
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
for label, d, style in (("dry", dry, "o-"), ("wet, w = 1 %", wet, "s-")):
    e, s, v = read(d)
    a.plot(e[1:], s[1:], style, label=label)
    b.plot(e, v, style, label=label)
a.set_xlabel("axial strain [-]")
a.set_ylabel("axial stress [Pa] (compression positive)")
a.axhline(300, color="grey", lw=0.8, ls="--", label="confining pressure")
a.legend()
b.set_xlabel("axial strain [-]")
b.set_ylabel("volumetric strain [-] (compression positive)")
b.legend()
fig.suptitle("Multiscale plane-strain biaxial test: periodic DEM cell at every Gauss point")
fig.tight_layout()
fig.savefig(out + ".tmp.png", dpi=120)
import os

os.replace(out + ".tmp.png", out)
print("wrote", out)
