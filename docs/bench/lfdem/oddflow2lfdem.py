#!/usr/bin/env python3
"""Convert an oddflow snapshot (extended XYZ) into an LF_DEM text configuration (2D).

oddflow snapshot (snapshot_*.xyz):
    line 1: N
    line 2: Lattice="L1x L1y 0 L2x L2y 0 0 0 1" Properties=species:S:1:pos:R:3:radius:R:1:
            velo:R:3:spin:R:1 strain=... pbc="T T F"
    then one line per particle: species x y z radius vx vy vz spin
    Cell centred on the origin, flow U = (rate*y, 0), Lees-Edwards basis
    L1 = (Lx, 0), L2 = (shift, Ly).

LF_DEM text configuration (readTxtBaseConfiguration in Configuration.h, "old" base format,
i.e. no "format" key in the header):
    line 1: "# np1 np2 vf lx ly lz vf1 vf2 disp"      (keys)
    line 2: "# <np1> <np2> <vf> <lx> 0 <lz> <vf1> <vf2> 0"   (values, same count)
    then one line per particle: x y z radius
    2D is selected by ly == 0: particles live in the x-z plane, y = 0, box [0,lx) x [0,lz),
    shear flow u = rate*z e_x.  Optional keys dispx/dispy give the initial Lees-Edwards
    displacement (only written when the snapshot's cell is sheared).

Mapping: x_LF = x + Lx/2, z_LF = y + Ly/2 (wrapped into the box), y_LF = 0; radii copied.
This maps oddflow's U = (s y, 0) onto LF_DEM's u = (s z, 0): the same flow, the plane
x-y -> x-z.  Particle order is kept (LF_DEM does not require small ones first).

Usage: oddflow2lfdem.py SNAPSHOT.xyz OUT.dat
"""
import math
import re
import sys


def parse_snapshot(path):
    with open(path) as f:
        n = int(f.readline().split()[0])
        header = f.readline()
        m = re.search(r'Lattice="([^"]*)"', header)
        if not m:
            raise SystemExit(f"{path}: no Lattice in the comment line")
        lat = [float(v) for v in m.group(1).split()]
        l1 = (lat[0], lat[1])
        l2 = (lat[3], lat[4])
        m = re.search(r'Properties=(\S+)', header)
        props = m.group(1).split(":") if m else []
        # column index of pos and radius from Properties (name:type:count triplets)
        col, idx = 0, {}
        for k in range(0, len(props) - 2, 3):
            name, count = props[k], int(props[k + 2])
            idx[name] = col
            col += count
        ipos = idx.get("pos", 1)
        irad = idx.get("radius", 4)
        parts = []
        for _ in range(n):
            w = f.readline().split()
            parts.append((float(w[ipos]), float(w[ipos + 1]), float(w[irad])))
    if abs(l1[1]) > 1e-12:
        raise SystemExit(f"{path}: first lattice vector not along x (extension cell?); only shear supported")
    return n, l1[0], l2[0], l2[1], parts


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    n, lx, shift, ly, parts = parse_snapshot(sys.argv[1])
    out = []
    area_small = area_large = 0.0
    rmin = min(p[2] for p in parts)
    n1 = n2 = 0
    for x, y, a in parts:
        # unwrap into LF_DEM's box [0, lx) x [0, lz), with the Lees-Edwards shift if any
        z = y + ly / 2
        xx = x + lx / 2
        if z >= ly:
            z -= ly
            xx -= shift
        elif z < 0:
            z += ly
            xx += shift
        xx %= lx
        if xx >= lx:
            xx = 0.0
        out.append(f"{xx:.15g} 0 {z:.15g} {a:.15g}")
        if a <= rmin + 1e-9:
            n1 += 1
            area_small += math.pi * a * a
        else:
            n2 += 1
            area_large += math.pi * a * a
    area = lx * ly
    vf1, vf2 = area_small / area, area_large / area
    vf = vf1 + vf2
    keys = "# np1 np2 vf lx ly lz vf1 vf2 disp"
    vals = f"# {n1} {n2} {vf:.10g} {lx:.15g} 0 {ly:.15g} {vf1:.10g} {vf2:.10g} 0"
    if abs(shift) > 0:
        keys += " dispx"
        vals += f" {shift:.15g}"
    with open(sys.argv[2], "w") as f:
        f.write(keys + "\n" + vals + "\n")
        f.write("\n".join(out) + "\n")
    print(f"{sys.argv[2]}: N = {n} ({n1} small, {n2} large), box {lx:.6f} x {ly:.6f}, "
          f"area fraction {vf:.6f}", file=sys.stderr)


if __name__ == "__main__":
    main()
