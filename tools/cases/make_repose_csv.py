#!/usr/bin/env python3
"""Writes the particle file of cases/repose.toml (the angle of repose of a collapsed column, issue 15):
make_repose_csv.py [--seed N] [--out PATH]

Geometry (lengths in metres in the file, in mm below):
  base  fixed balls (fixed = 1) of radius 2.0 on a hexagonal layer with 0.2 gaps (centre spacing 4.2),
        centres at z = 2.0 (its top at z = 4.0), every centre within a disc of radius 110 about (0, 0): the
        rough base the heap stands on;
  column 2,500 free balls (fixed = 0), radii uniform in [1.8, 2.2], on a jittered simple-cubic lattice
        of spacing 4.6 inside a cylinder of radius 40 about the axis (the lattice points within 37.8 of
        it: 213 per layer), filled layer by layer from the bottom until 2,500 balls (11 full layers and
        part of a 12th). The bottom layer is at z = 6.5, 0.3 above the base's top for the largest ball:
        the column stands on the base and is released at once (height/radius about 1.4). The jitter is
        uniform in +-(4.6 - 2 x 2.2)/2 = +-0.1 per axis, the most that keeps two lattice neighbours of
        the largest radius from overlapping; the script checks that no two balls overlap.
Ids from 0, base first. Columns id,x,y,z,radius,fixed; floats written with repr (they read back exactly).
Deterministic: the same seed (default 1) gives the same file, byte for byte.
Needs only numpy (Debian's python3-numpy; run with /usr/bin/python3 elsewhere).
"""
import argparse
import os
import sys

import numpy as np

MM = 1e-3
BASE_RADIUS = 2.0 * MM
BASE_GAP = 0.2 * MM
BASE_DISC = 110.0 * MM
RADIUS_MIN, RADIUS_MAX = 1.8 * MM, 2.2 * MM
SPACING = 4.6 * MM
COLUMN_RADIUS = 40.0 * MM
COLUMN_BALLS = 2500
BOTTOM_Z = 6.5 * MM
JITTER = 0.5 * (SPACING - 2 * RADIUS_MAX)


def base_layer():
    """Centres of the hexagonal base layer, row by row (y ascending), x ascending within a row."""
    pitch = 2 * BASE_RADIUS + BASE_GAP
    row = pitch * np.sqrt(3.0) / 2
    rows, columns = int(BASE_DISC / row) + 1, int(BASE_DISC / pitch) + 1
    centres = []
    for j in range(-rows, rows + 1):
        for i in range(-columns, columns + 1):
            x, y = (i + 0.5 * (j & 1)) * pitch, j * row
            if np.hypot(x, y) <= BASE_DISC:
                centres.append((x, y, BASE_RADIUS))
    return np.array(centres)


def pour_column(rng):
    """Centres and radii of the free balls, layer by layer from the bottom, then y, then x."""
    reach = int(COLUMN_RADIUS / SPACING) + 1
    offsets = np.arange(-reach, reach + 1) * SPACING
    layer = [(x, y) for y in offsets for x in offsets if np.hypot(x, y) <= COLUMN_RADIUS - RADIUS_MAX]
    points = []
    k = 0
    while len(points) < COLUMN_BALLS:
        for x, y in layer:
            if len(points) < COLUMN_BALLS:
                points.append((x, y, BOTTOM_Z + k * SPACING))
        k += 1
    centres = np.array(points)
    centres += rng.uniform(-JITTER, JITTER, size=centres.shape)
    radii = rng.uniform(RADIUS_MIN, RADIUS_MAX, size=len(centres))
    return centres, radii


def smallest_gap(centres, radii):
    """The smallest surface gap between two balls (negative: they overlap)."""
    gaps = []
    for k in range(len(centres) - 1):
        d = np.linalg.norm(centres[k + 1:] - centres[k], axis=1) - radii[k + 1:] - radii[k]
        gaps.append(d.min())
    return min(gaps)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1, help="seed of the jitter and the radii (default 1)")
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--out", default=os.path.join(here, "..", "..", "cases", "data", "repose.csv"))
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    base = base_layer()
    pour, pour_radii = pour_column(rng)
    centres = np.vstack([base, pour])
    radii = np.concatenate([np.full(len(base), BASE_RADIUS), pour_radii])
    fixed = np.concatenate([np.ones(len(base), dtype=int), np.zeros(len(pour), dtype=int)])

    gap = smallest_gap(centres, radii)
    if gap < 0:
        sys.exit(f"make_repose_csv.py: two balls overlap by {-gap:.3g} m")

    out = os.path.normpath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w", newline="\n") as f:
        f.write("id,x,y,z,radius,fixed\n")
        for k, ((x, y, z), r, fx) in enumerate(zip(centres.tolist(), radii.tolist(), fixed.tolist())):
            f.write(f"{k},{x!r},{y!r},{z!r},{r!r},{fx}\n")
    print(f"{out}: {len(base)} fixed base balls, {len(pour)} free balls, {len(centres)} in all; "
          f"smallest gap {gap * 1e3:.4f} mm; free balls z in [{(pour[:, 2] - pour_radii).min():.4f}, "
          f"{(pour[:, 2] + pour_radii).max():.4f}] m (seed {args.seed})")


if __name__ == "__main__":
    main()
