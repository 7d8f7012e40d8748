#!/usr/bin/env python3
"""Prints the tables of docs/bench/ratchet.md from the committed CSVs (no rerun);
`--build FILE ...` compares a later build's five seeds (revision3.py with REVISION3_CSV)
with the references and with the same scenes of revision3.csv."""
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

# five-seed references of revision 2's table (consistent decision at d_max = 5e-4; Euler at
# φ = 0.70, implicit-stretch at 0.75): η, its se, λ/η, its se
REFERENCE = {
    "ratchet-ccw-shear-0.7": (49.27, 0.49, 0.1005, 0.0081),
    "ratchet-cw-shear-0.7": (36.65, 0.15, -0.1890, 0.0035),
    "ratchet-ccw-extension-0.7": (41.88, 0.31, 0.0831, 0.0061),
    "ratchet-cw-extension-0.7": (41.89, 0.13, -0.0818, 0.0063),
    "ratchet-ccw-shear-0.75": (92.90, 1.26, 0.1479, 0.0086),
    "ratchet-cw-shear-0.75": (59.27, 0.72, -0.1574, 0.0100),
    "ratchet-ccw-extension-0.75": (76.40, 0.92, 0.1248, 0.0065),
    # gear-like, explicit Euler at d_max = 5e-4 (docs/bench/events/runs.jsonl)
    "gear-shear-0.7": (139.64, 1.81, -0.0216, 0.0087),
}
VARIANT = {"": "refined hold, exponential relaxation",
           "linear": "refined hold, linear relaxation",
           "consistent": "revision 2 hold, exponential relaxation",
           "revision2": "revision 2",
           "pair-rms": "revision 3, pair-rms step control, d_max 1e-3"}


def variant_name(variant):
    """The numerics column of a variant, "error:T", "error-filtered:T" and "stress:T" included."""
    name, _, tol = variant.partition(":")
    if name == "error":
        return f"revision 3, error step control, tolerance {tol}"
    if name == "error-filtered":
        return f"revision 3, error step control with the implicit filter, tolerance {tol}"
    if name == "stress":
        return f"revision 5 (stress error step control), tolerance {tol}"
    if name == "d-max":
        return f"revision 3 at d_max {tol}"
    return VARIANT[variant]


def revision3():
    rows = defaultdict(list)
    with open(os.path.join(HERE, "revision3.csv")) as f:
        for r in csv.DictReader(f):
            rows[(r["scene"], r.get("average_from") or "3")].append(r)
    print("| scene | numerics | averaged from | seeds | η | λ/η | Δη/σ | Δ(λ/η)/σ | steps/strain "
          "| held/step | rounds/step | fresh columns/step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (key, start), rs in sorted(rows.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        scene, _, variant = key.partition("+")
        eta, eta_se = mean_se([float(r["eta"]) for r in rs])
        lam, lam_se = mean_se([float(r["lambda_over_eta"]) for r in rs])
        # scenes without a converged reference are compared with revision 2 at the same
        # step and window (the "+revision2" rows)
        ref = REFERENCE.get(scene)
        if variant == "revision2" or ref is None:
            base = rows.get((scene + "+revision2", start), [])
            if variant == "revision2" or len(base) < 2:
                ref = None
            else:
                ref = (*mean_se([float(r["eta"]) for r in base]),
                       *mean_se([float(r["lambda_over_eta"]) for r in base]))
        if ref is None:
            d_eta = d_lam = float("nan")
        else:
            d_eta = (eta - ref[0]) / math.hypot(eta_se, ref[1])
            d_lam = (lam - ref[2]) / math.hypot(lam_se, ref[3])
        per = lambda k: sum(float(r[k]) for r in rs) / len(rs)
        steps = sum(float(r["steps"]) for r in rs) / len(rs) / STRAIN
        print(f"| {scene} | {variant_name(variant)} | {start} | {len(rs)} | {eta:.2f} ± {eta_se:.2f} | "
              f"{lam:.4f} ± {lam_se:.4f} | {d_eta:+.1f} | {d_lam:+.1f} | {steps:.0f} | "
              f"{per('held_per_step'):.1f} | {per('refine_rounds_per_step'):.2f} | "
              f"{per('fresh_columns_per_step'):.2f} |")


def build_check(paths):
    """A later build's five seeds (revision3.py with REVISION3_CSV) against the references
    and against the same scenes of revision3.csv, seed by seed."""
    def load(path):
        rows = defaultdict(dict)
        with open(path) as f:
            for r in csv.DictReader(f):
                rows[(r["scene"], r.get("average_from") or "3")][int(r["seed"])] = r
        return rows
    new = defaultdict(dict)
    for path in paths:
        for k, v in load(path).items():
            new[k].update(v)
    old = load(os.path.join(HERE, "revision3.csv"))
    print("| scene | seeds | η | λ/η | Δη/σ | Δ(λ/η)/σ | η, the earlier build | λ/η, the earlier "
          "build | Δη/σ, earlier | Δ(λ/η)/σ, earlier | steps/strain (earlier) | CPU s (earlier) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (key, start), by_seed in sorted(new.items()):
        scene, _, variant = key.partition("+")
        ref = REFERENCE[scene]
        was = old.get((key, start), {})
        stats = []
        for rows in (by_seed, was):
            seeds = sorted(rows)
            eta, eta_se = mean_se([float(rows[q]["eta"]) for q in seeds])
            lam, lam_se = mean_se([float(rows[q]["lambda_over_eta"]) for q in seeds])
            stats.append((eta, eta_se, lam, lam_se,
                          (eta - ref[0]) / math.hypot(eta_se, ref[1]),
                          (lam - ref[2]) / math.hypot(lam_se, ref[3]),
                          sum(float(rows[q]["steps"]) for q in seeds) / len(seeds) / STRAIN,
                          sum(float(rows[q]["cpu_seconds"]) for q in seeds) / len(seeds)))
        (e, es, l, ls, de, dl, st, cpu), (e0, es0, l0, ls0, de0, dl0, st0, cpu0) = stats
        print(f"| {scene} | {len(by_seed)} | {e:.2f} ± {es:.2f} | {l:.4f} ± {ls:.4f} | {de:+.1f} "
              f"| {dl:+.1f} | {e0:.2f} ± {es0:.2f} | {l0:.4f} ± {ls0:.4f} | {de0:+.1f} | {dl0:+.1f} "
              f"| {st:.0f} ({st0:.0f}) | {cpu:.1f} ({cpu0:.1f}) |")


if __name__ == "__main__":
    import sys
    if sys.argv[1:2] == ["--build"]:
        build_check(sys.argv[2:])
        sys.exit(0)
    held()
    print()
    experiment()
    print()
    revision3()
