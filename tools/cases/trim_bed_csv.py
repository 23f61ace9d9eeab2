#!/usr/bin/env python3
"""Cuts a packed bed out of a larger packing: the balls whose centres lie in a box, written as a particle CSV
(columns id,x,y,z,radius; ids renumbered from 0 in file order; the numbers copied as the run wrote them, so
they read back exactly):

  trim_bed_csv.py PARTICLES_CSV OUT_CSV --min X Y Z --max X Y Z

Used for cases/data/ergun_bed.csv (cases/ergun_bed.toml says how). A ball is kept when its centre is in
[min, max] on every axis, so the kept balls have the packing's own density of centres right up to the cut:
the parts of the balls that stick out of the box make up, on average, for the parts of the dropped balls
that reached into it. In the fluid coupling the part of a ball outside the fluid box is given to the boundary
cell it sticks out of (coupling/void_fraction.h), so a cut along the fluid box's side faces leaves the side
cells as dense as the inner ones; a cut inside the box moves the cut balls' outer halves into the next cell.
Needs only the standard library.
"""
import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("particles")
    ap.add_argument("out")
    ap.add_argument("--min", type=float, nargs=3, required=True)
    ap.add_argument("--max", type=float, nargs=3, required=True)
    a = ap.parse_args()
    kept = 0
    with open(a.particles, newline="") as f, open(a.out, "w", newline="") as g:
        rows = csv.DictReader(f)
        g.write("id,x,y,z,radius\n")
        for r in rows:
            c = [float(r["x"]), float(r["y"]), float(r["z"])]
            if all(a.min[k] <= c[k] <= a.max[k] for k in range(3)):
                g.write(f'{kept},{r["x"]},{r["y"]},{r["z"]},{r["radius"]}\n')
                kept += 1
    print(f"{kept} balls kept", file=sys.stderr)


if __name__ == "__main__":
    main()
