#!/usr/bin/python3
"""Where the top plate of a shear box rests: grains touching it and the sample's surface, in
5 mm bins along the shear direction measured from the upper frame's rear (pushing) wall.

usage: plate_contacts.py SAMPLE [SAMPLE ...]

SAMPLE is a file of `save sample` / `save sheared sample` (meniscus shear-box; hexadecimal
floats, dem::ShearBox::save_sample). A grain touches the plate when its top is within 0.02 mm
of it. The surface of a bin is the highest grain top above the shear plane in it.
"""
import sys


def load(path):
    with open(path) as f:
        if not f.readline().startswith("meniscus-shear-box-sample"):
            sys.exit("plate_contacts.py: '%s' is not a shear-box sample file" % path)
        length, _width, split, _flange, u, plate = [float.fromhex(t) for t in f.readline().split()][:6]
        n = int(f.readline())
        grains = []
        for _ in range(n):
            v = [float.fromhex(t) for t in f.readline().split()]
            grains.append((v[0], v[2], v[9]))  # x, z, r
    return length, split, u, plate, grains


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for path in sys.argv[1:]:
        length, split, u, plate, grains = load(path)
        nbin = int(round(length / 5e-3))
        touch = [0] * nbin
        top = [float("nan")] * nbin
        for x, z, r in grains:
            k = int((x - u) // 5e-3)
            if not 0 <= k < nbin or z <= split:
                continue
            if z + r > plate - 2e-5:
                touch[k] += 1
            top[k] = z + r if top[k] != top[k] else max(top[k], z + r)
        print("%s: u = %.2f mm, plate at %.2f mm, %d grains touch it" % (path, 1e3 * u, 1e3 * plate, sum(touch)))
        print("  x - u (mm)      " + " ".join("%5d-%-2d" % (5 * k, 5 * k + 5) for k in range(nbin)))
        print("  touching        " + " ".join("%8d" % t for t in touch))
        print("  plate - surface " + " ".join("%8.2f" % (1e3 * (plate - t)) for t in top) + "  (mm)")


if __name__ == "__main__":
    main()
