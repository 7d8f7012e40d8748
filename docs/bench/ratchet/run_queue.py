#!/usr/bin/env python3
"""Runs the ratchet measurements one at a time and appends each result to its CSV,
skipping rows already present (resumable). Usage: run_queue.py ODDFLOW_BINARY.
A switch "name@D" runs with --d-max D (default d_max otherwise)."""
import csv, json, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
BIN = sys.argv[1] if len(sys.argv) > 1 else "oddflow"
SEEDS = [1, 2, 3, 4, 5]
EXPERIMENT = os.path.join(HERE, "step_error.csv")
EXP_FIELDS = ["switch", "seed", "eta", "lambda", "lambda_over_eta", "steps", "cpu_seconds"]
HOLD = os.path.join(HERE, "held.csv")
HOLD_FIELDS = ["model", "particles", "from", "strain", "repeat", "steps", "held", "held_repeat",
               "columns", "columns_repeat", "column_steps", "switch_steps", "window_cpu",
               "factorisation_cpu", "solve_cpu", "column_cpu", "consistency_cpu",
               "factorisations"]
# the consistency pass's own counts over the whole run (engagement summary, averaged from 0;
# the committed row is from a run of strain 0.85 made by hand with the same flags)
CAP = os.path.join(HERE, "held_engagement.csv")
CAP_FIELDS = ["model", "particles", "from", "strain", "repeat", "unconverged_fraction",
              "extra_solves_per_step", "held_per_step"]


def done(path, key_fields, key):
    if not os.path.exists(path):
        return False
    with open(path) as f:
        return any(tuple(r[k] for k in key_fields) == key for r in csv.DictReader(f))


def append(path, fields, row):
    new = not os.path.exists(path)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        if new:
            w.writeheader()
        w.writerow(row)


def run(args):
    out = subprocess.run([BIN, "run", "--json", "--profile"] + args, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def experiment(switch, seed):
    key = (switch, str(seed))
    if done(EXPERIMENT, ["switch", "seed"], key):
        return
    args = ["--model", "ratchet-ccw", "--flow", "shear", "--phi", "0.7", "--rate", "+1",
            "--particles", "500", "--strain", "8", "--seed", str(seed)]
    name, _, d_max = switch.partition("@")
    if name != "default":
        args += ["--bench-switch", name]
    if d_max:
        args += ["--d-max", d_max]
    v = run(args)
    append(EXPERIMENT, EXP_FIELDS, {
        "switch": switch, "seed": seed, "eta": v["eta"], "lambda": v["lambda"],
        "lambda_over_eta": v["lambda_over_eta"], "steps": v["steps"],
        "cpu_seconds": v["profile"]["window_cpu_seconds"]})


def held(model, n, start, strain, repeat):
    key = (model, str(n), str(start), str(strain), str(repeat))
    if done(HOLD, ["model", "particles", "from", "strain", "repeat"], key):
        return
    args = ["--model", model, "--flow", "shear", "--phi", "0.7", "--rate", "+1",
            "--particles", str(n), "--strain", str(strain), "--seed", "1",
            "--bench-switch", "phase-cpu", "--average-from", "0"]
    if start > 0:
        args += ["--time-from", str(start)]
    v = run(args)
    p = v["profile"]
    e = v.get("engagement") or {}
    append(CAP, CAP_FIELDS, {
        "model": model, "particles": n, "from": start, "strain": strain, "repeat": repeat,
        "unconverged_fraction": e.get("unconverged_fraction"),
        "extra_solves_per_step": e.get("extra_solves_per_step"),
        "held_per_step": e.get("held_per_step")})
    append(HOLD, HOLD_FIELDS, {
        "model": model, "particles": n, "from": start, "strain": strain, "repeat": repeat,
        "steps": p["window_steps"], "held": p["held"], "held_repeat": p["held_repeat"],
        "columns": p["columns"], "columns_repeat": p["columns_repeat"],
        "column_steps": p["column_steps"], "switch_steps": p["switch_steps"],
        "window_cpu": p["window_cpu_seconds"], "factorisation_cpu": p["factorisation_cpu"],
        "solve_cpu": p["solve_cpu"], "column_cpu": p["column_cpu"],
        "consistency_cpu": p["consistency_cpu"], "factorisations": p["factorisations"]})


def main():
    for r in (1, 2):
        held("ratchet-cw", 500, 1, 2, r)
    for seed in SEEDS:
        for switch in ("default", "stretch-end-slip", "engage-backdate"):
            experiment(switch, seed)
    for r in (1, 2):
        held("ratchet-cw", 3000, 0, 0.3, r)
    for seed in SEEDS:
        experiment("engage-backdate@1e-3", seed)
    held("ratchet-cw", 3000, 0.8, 1.0, 1)
    for switch in ("halve-switch-steps", "default@1e-3"):
        for seed in SEEDS:
            experiment(switch, seed)
    held("ratchet-cw", 3000, 0.8, 1.0, 2)
    for switch in ("engage-interpolate", "engage-interpolate@1e-3"):
        for seed in SEEDS:
            experiment(switch, seed)
    for seed in SEEDS:
        experiment("stretch-exact-local", seed)
    for switch in ("stretch-exact-local@1e-3", "stretch-exact-local,engage-interpolate"):
        for seed in SEEDS:
            experiment(switch, seed)


if __name__ == "__main__":
    main()
