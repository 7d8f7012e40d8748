"""Reads the folders of `oddflow run --out DIR --trajectory-every D` with the readers a
user would: ASE for trajectory.xyz, pandas for the CSV files, plain text for
contacts.dump. Checks, for every folder given:

- the trajectory has one frame per D of strain from 0 to the run's end;
- every frame's cell (Lattice) has the area sum(pi r^2)/phi of the run, and in shear its
  first vector is (L, 0);
- every particle of a frame lies inside that frame's cell, Origin + s1 a1 + s2 a2 with
  0 <= s1, s2 <= 1, and the ids are 1 ... N;
- contacts.dump has one block per frame, with ids in 1 ... N;
- timeseries.csv reads with pd.read_csv unchanged, its columns are those the sidecar
  timeseries.columns.csv names (read with index_col="column"), in order, all numeric;
- every snapshot_*_contacts.csv has the columns snapshot_contacts.columns.csv names.

Exits non-zero with the first thing that is wrong.
"""

import json
import math
import sys
from pathlib import Path

import ase.io
import numpy as np
import pandas as pd


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def dump_blocks(path):
    lines = path.read_text().splitlines()
    blocks, k = [], 0
    while k < len(lines):
        if lines[k] != "ITEM: TIMESTEP" or lines[k + 2] != "ITEM: NUMBER OF BONDS":
            fail(f"{path}: line {k + 1} does not start a block")
        m = int(lines[k + 3])
        rows = [line.split() for line in lines[k + 9 : k + 9 + m]]
        blocks.append((int(lines[k + 1]), rows))
        k += 9 + m
    return blocks


def check(folder):
    run = json.loads((folder / "run.json").read_text())
    scene = run["scene"]
    every = run["trajectory_every"]
    summary = json.loads((folder / "summary.json").read_text())
    end = summary["strain"]
    want = math.floor(end / every + 1e-9) + 1
    frames = ase.io.read(folder / "trajectory.xyz", index=":")
    if len(frames) != want:
        fail(f"{folder}: {len(frames)} frames, expected {want}")
    n = scene["particles"]
    for k, atoms in enumerate(frames):
        if len(atoms) != n:
            fail(f"{folder} frame {k}: {len(atoms)} particles, expected {n}")
        radius = atoms.arrays["radius"]
        area = float(np.sum(np.pi * radius**2)) / scene["phi"]
        cell = np.array(atoms.cell)[:2, :2]
        if abs(abs(np.linalg.det(cell)) - area) > 1e-9 * area:
            fail(f"{folder} frame {k}: cell area {np.linalg.det(cell)}, expected {area}")
        if scene["flow"] == "shear":
            side = math.sqrt(area)
            if abs(cell[0, 0] - side) > 1e-9 * side or abs(cell[0, 1]) > 1e-9 * side:
                fail(f"{folder} frame {k}: first cell vector {cell[0]}, expected ({side}, 0)")
        origin = np.asarray(atoms.info["Origin"], dtype=float)[:2]
        s = np.linalg.solve(cell.T, (atoms.positions[:, :2] - origin).T).T
        if s.min() < -1e-9 or s.max() > 1 + 1e-9:
            fail(f"{folder} frame {k}: a particle outside the cell (s in [{s.min()}, {s.max()}])")
        if list(atoms.arrays["id"]) != list(range(1, n + 1)):
            fail(f"{folder} frame {k}: ids are not 1 ... {n}")
        t = float(atoms.info["Time"])
        if t < k * every - 1e-9:
            fail(f"{folder} frame {k}: Time {t} before {k * every}")
    blocks = dump_blocks(folder / "contacts.dump")
    if [b[0] for b in blocks] != list(range(want)):
        fail(f"{folder}: contacts.dump blocks {[b[0] for b in blocks]}")
    for k, rows in blocks:
        for r in rows:
            if len(r) != 7 or not (1 <= int(r[0]) <= n and 1 <= int(r[1]) <= n):
                fail(f"{folder} contacts frame {k}: bad row {r}")
    series = pd.read_csv(folder / "timeseries.csv")
    columns = pd.read_csv(folder / "timeseries.columns.csv", index_col="column")
    if list(series.columns) != list(columns.index):
        fail(f"{folder}: timeseries.csv columns differ from timeseries.columns.csv")
    if not {"unit", "description"} <= set(columns.columns):
        fail(f"{folder}: the sidecar lacks unit or description")
    if not all(pd.api.types.is_numeric_dtype(t) for t in series.dtypes):
        fail(f"{folder}: a column of timeseries.csv is not numeric")
    sidecar = pd.read_csv(folder / "snapshot_contacts.columns.csv", index_col="column")
    for path in sorted(folder.glob("snapshot_*_contacts.csv")):
        contacts = pd.read_csv(path)
        if list(contacts.columns) != list(sidecar.index):
            fail(f"{path}: columns differ from snapshot_contacts.columns.csv")
    print(f"ok {folder}: {len(frames)} frames of {n} particles, {len(series)} samples")


for arg in sys.argv[1:]:
    check(Path(arg))
