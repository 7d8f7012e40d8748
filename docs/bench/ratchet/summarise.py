#!/usr/bin/env python3
"""Prints the tables of docs/bench/ratchet.md from the committed CSVs (no rerun)."""
import csv, math, os
from collections import defaultdict

HERE = os.path.dirname(os.path.abspath(__file__))
STRAIN = 8.0  # strain of every experiment run


def mean_se(xs):
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, float("nan")
    var = sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    return m, math.sqrt(var / len(xs))


def experiment():
    rows = defaultdict(dict)
    with open(os.path.join(HERE, "step_error.csv")) as f:
        for r in csv.DictReader(f):
            rows[r["switch"]][int(r["seed"])] = r
    print("| switch | d_max | seeds | λ/η | η | Δ(λ/η), paired by seed against the default "
          "at the same d_max | steps/strain | CPU s/strain |")
    print("|---|---|---|---|---|---|---|---|")
    for sw, by_seed in rows.items():
        name, _, d_max = sw.partition("@")
        base = rows.get("default@" + d_max if d_max else "default", {})
        seeds = sorted(by_seed)
        le = [float(by_seed[s]["lambda_over_eta"]) for s in seeds]
        eta = [float(by_seed[s]["eta"]) for s in seeds]
        steps = [float(by_seed[s]["steps"]) / STRAIN for s in seeds]
        cpu = [float(by_seed[s]["cpu_seconds"]) / STRAIN for s in seeds]
        paired = [float(by_seed[s]["lambda_over_eta"]) - float(base[s]["lambda_over_eta"])
                  for s in seeds if s in base]
        m, se = mean_se(le)
        em, ese = mean_se(eta)
        if paired and name != "default":
            dm, dse = mean_se(paired)
            delta = f"{dm:+.4f} ± {dse:.4f} ({len(paired)})"
        else:
            delta = "—"
        print(f"| {name} | {d_max or '2e-3'} | {len(seeds)} | {m:.4f} ± {se:.4f} | "
              f"{em:.2f} ± {ese:.2f} | {delta} | {sum(steps) / len(steps):.0f} | "
              f"{sum(cpu) / len(cpu):.2f} |")


def held():
    with open(os.path.join(HERE, "held.csv")) as f:
        rows = list(csv.DictReader(f))
    groups = defaultdict(list)
    for r in rows:
        groups[(r["model"], r["particles"], r["from"], r["strain"])].append(r)
    print("| N | window | steps | held/step | held the step before | columns/step | "
          "column repeats | steps with a switch |")
    print("|---|---|---|---|---|---|---|---|")
    for (model, n, start, strain), rs in groups.items():
        r = rs[0]
        s = float(r["steps"])
        print(f"| {n} | {start}–{strain} | {r['steps']} | {float(r['held']) / s:.2f} | "
              f"{float(r['held_repeat']) / max(float(r['held']), 1):.3f} | "
              f"{float(r['columns']) / s:.2f} | "
              f"{float(r['columns_repeat']) / max(float(r['columns']), 1):.3f} | "
              f"{float(r['switch_steps']) / s:.3f} |")
    print()
    print("| N | window | repeats | window CPU s | ms/step: all | factorisation | "
          "single solve | extra columns | whole consistency pass | columns / factorisation "
          "| µs per column |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (model, n, start, strain), rs in groups.items():
        def rng(key, per_step=False):
            v = [float(r[key]) / (float(r["steps"]) / 1e3 if per_step else 1) for r in rs]
            return f"{min(v):.2f}–{max(v):.2f}"
        ratio = [float(r["column_cpu"]) / float(r["factorisation_cpu"]) for r in rs]
        per_col = [1e6 * float(r["column_cpu"]) / max(float(r["columns"]), 1) for r in rs]
        print(f"| {n} | {start}–{strain} | {len(rs)} | {rng('window_cpu')} | "
              f"{rng('window_cpu', True)} | {rng('factorisation_cpu', True)} | "
              f"{rng('solve_cpu', True)} | {rng('column_cpu', True)} | "
              f"{rng('consistency_cpu', True)} | {min(ratio):.2f}–{max(ratio):.2f} | "
              f"{min(per_col):.0f}–{max(per_col):.0f} |")

if __name__ == "__main__":
    held()
    print()
    experiment()
