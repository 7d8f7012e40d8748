#!/usr/bin/env python3
"""What changes in the structure while a sheared monolayer drifts to its steady state.

Reads the snapshots (extended XYZ, `oddflow run --out DIR --snapshots ...`) in the
folders given and prints one CSV row per snapshot:

- z: contacts per particle x 2, from the snapshot's contact list;
- z_near: pairs with a gap h = r - (a_i + a_j) below 0.1 (in the small radius a),
  per particle x 2: how many neighbours are close to touching;
- fabric_near: <2 n_x n_y> over those near pairs, i.e. their fabric projected on the
  rate of strain (negative: pairs gathered along the compression axis);
- psi6: mean of |<exp(6 i theta)>| over the neighbours with h < 0.3 of each particle
  that has at least 4 of them (bond orientational order: 1 for a triangular crystal,
  about 0.3-0.4 for a random packing of two sizes), and caged: the fraction of particles
  that have 4 or more such neighbours;
- like_excess: fraction of near pairs (h < 0.3) of equal size, minus the fraction a
  random mixture of the same composition gives (positive: the sizes segregate);
- layering: the largest S(q_y) = |sum_j exp(i q y_j)|^2 / N over q_y = 2 pi k / L_y with
  wavelength between 1.5 and 4 (one layer of discs per wavelength), and that wavelength;
  layering_random is what the largest of that many S values is on average without any
  layers (S of a random configuration is exponential with mean 1, so its largest of K is
  about the harmonic number H_K): a value well above it means layers along the gradient.

Pure Python (no NumPy), O(N^2) per snapshot. Usage:
    python3 structure.py smooth_phi0.3 smooth_phi0.5 > structure.csv
"""
import cmath
import csv
import glob
import math
import os
import sys


def read_xyz(path):
    with open(path) as f:
        n = int(f.readline())
        header = f.readline()
        lat = header.split('Lattice="')[1].split('"')[0].split()
        a = (float(lat[0]), float(lat[1]))
        b = (float(lat[3]), float(lat[4]))
        strain = float(header.split("strain=")[1].split()[0])
        parts = []
        for _ in range(n):
            c = f.readline().split()
            parts.append((c[0], float(c[1]), float(c[2]), float(c[4])))
    return strain, a, b, parts


def min_image(dx, dy, a, b):
    # the cell is spanned by a = (Lx, 0) and b = (bx, Ly) (Lees-Edwards tilt in bx)
    k = round(dy / b[1])
    dx -= k * b[0]
    dy -= k * b[1]
    m = round(dx / a[0])
    dx -= m * a[0]
    return dx, dy


def analyse(path):
    strain, a, b, parts = read_xyz(path)
    n = len(parts)
    near_count = 0
    fabric = 0.0
    like = 0
    close_pairs = 0
    bonds = [[] for _ in range(n)]
    for i in range(n):
        si, xi, yi, ri = parts[i]
        for j in range(i + 1, n):
            sj, xj, yj, rj = parts[j]
            dx, dy = min_image(xj - xi, yj - yi, a, b)
            if abs(dx) > 4 * 1.4 or abs(dy) > 4 * 1.4:
                continue
            r = math.hypot(dx, dy)
            h = r - (ri + rj)
            if h < 0.3:
                close_pairs += 1
                like += si == sj
                th = math.atan2(dy, dx)
                bonds[i].append(th)
                bonds[j].append(th + math.pi)
                if h < 0.1:
                    near_count += 1
                    fabric += 2 * dx * dy / (r * r)
    large = sum(1 for p in parts if p[0] == "L")
    xl = large / n
    random_like = xl * xl + (1 - xl) * (1 - xl)
    psi = [abs(sum(cmath.exp(6j * t) for t in bs) / len(bs)) for bs in bonds if len(bs) >= 4]
    ly = b[1]
    best = (0.0, 0.0)
    tried = 0
    k = 1
    while ly / k >= 1.5:
        if ly / k <= 4.0:
            tried += 1
            q = 2 * math.pi * k / ly
            s = abs(sum(cmath.exp(1j * q * p[2]) for p in parts)) ** 2 / n
            best = max(best, (s, ly / k))
        k += 1
    contacts = path.replace(".xyz", "_contacts.csv")
    z = None
    if os.path.exists(contacts):
        with open(contacts) as f:
            z = 2 * max(0, sum(1 for _ in f) - 1) / n
    return {
        "strain": strain,
        "z": z,
        "z_near": 2 * near_count / n,
        "fabric_near": fabric / near_count if near_count else float("nan"),
        "psi6": sum(psi) / len(psi) if psi else float("nan"),
        "caged": len(psi) / n,
        "like_excess": like / close_pairs - random_like if close_pairs else float("nan"),
        "layering": best[0],
        "layer_wavelength": best[1],
        "layering_random": sum(1 / i for i in range(1, tried + 1)),
    }


def main():
    out = csv.writer(sys.stdout, lineterminator="\n")
    cols = ["strain", "z", "z_near", "fabric_near", "psi6", "caged", "like_excess", "layering",
            "layer_wavelength", "layering_random"]
    out.writerow(["run"] + cols)
    for d in sys.argv[1:]:
        rows = [analyse(p) for p in glob.glob(os.path.join(d, "snapshot_*.xyz")) if not p.endswith("_contacts.csv")]
        for r in sorted(rows, key=lambda r: r["strain"]):
            out.writerow([os.path.basename(d.rstrip("/"))] + [
                "" if r[c] is None else (f"{r[c]:.4f}" if isinstance(r[c], float) else r[c]) for c in cols
            ])


if __name__ == "__main__":
    main()
