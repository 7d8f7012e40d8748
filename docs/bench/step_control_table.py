#!/usr/bin/env python3
"""Tables of docs/bench/step_control.md. With --scaling: steps and CPU per strain against N
from step_control_scaling.csv, with the exponents of a least-squares fit in log N. Else the
five-seed table from step_control_seeds.csv: mean η and
λ/η over seeds 1-5 per setting, σ₅ = (standard deviation over seeds)/√5, and the
deviation from the scene's reference in units of the reference's σ₅ and of the combined
σ₅ of both points; steps per strain and CPU seconds per strain over the averaging window."""
import csv, math, os, sys
from collections import defaultdict

import seeds_reference

here = os.path.dirname(os.path.abspath(__file__))

def slope(xs, ys):
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)

if "--scaling" in sys.argv:
    rows = list(csv.DictReader(open(os.path.join(here, "step_control_scaling.csv"))))
    d = {(r["model"], int(r["particles"]), r["control"], r["d_max"]): r for r in rows if not r["failure"]}
    # the error and stress controls' tolerances are in the d_max column
    tolerance = {"smooth": "1.5e-5", "gear": "3e-5"}
    for m in ("smooth", "gear"):
        settings = [("fastest", "0.002"), ("pair-rms", "0.002"), ("pair-rms", "0.001"),
                    ("error", tolerance[m]), ("stress", "2e-3")]
        head = " | ".join(f"{c} {dm}: steps, CPU s" for c, dm in settings)
        print(f"| model | N | {head} | CPU fastest / stress 2e-3 |")
        print("|---|---|" + "---|" * (len(settings) + 1))
        ns = sorted({n for (mm, n, _, _) in d if mm == m})
        for n in ns:
            cells = []
            for c, dm in settings:
                r = d.get((m, n, c, dm))
                cells.append(f"{float(r['steps_per_strain']):.0f}, {float(r['cpu_per_strain']):.2f}" if r else "–")
            a, b = d.get((m, n, "fastest", "0.002")), d.get((m, n, "stress", "2e-3"))
            ratio = f"{float(a['cpu_per_strain']) / float(b['cpu_per_strain']):.1f}×" if a and b else "–"
            print(f"| {m} | {n} | " + " | ".join(cells) + f" | {ratio} |")
        print()
        for c, dm in settings:
            pts = [(n, d[(m, n, c, dm)]) for n in ns if (m, n, c, dm) in d]
            if len(pts) < 2:
                continue
            xs = [math.log(n) for n, _ in pts]
            st = [float(r["steps_per_strain"]) for _, r in pts]
            cp = [float(r["cpu_per_strain"]) for _, r in pts]
            print(f"- {m}, {c} {dm}: steps per strain N = {pts[-1][0]} / N = {pts[0][0]}: "
                  f"{st[-1] / st[0]:.2f}, spread {min(st) / (sum(st) / len(st)) - 1:+.0%} … "
                  f"{max(st) / (sum(st) / len(st)) - 1:+.0%} about the mean; CPU per strain ∝ "
                  f"N^{slope(xs, [math.log(v) for v in cp]):.2f}, steps ∝ N^{slope(xs, [math.log(v) for v in st]):.3f}")
        print()
    sys.exit()
rows = list(csv.DictReader(open(os.path.join(here, "step_control_seeds.csv"))))

groups = defaultdict(list)
for r in rows:
    if not r["failure"]:
        groups[(r["scene"], r["control"], r["d_max"])].append(r)

def stats(rs, key):
    v = [float(r[key]) for r in rs]
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return m, sd / math.sqrt(len(v))

def reference(scene):
    return seeds_reference.reference(groups, scene)

print("| scene | control | d_max | seeds | steps/strain | CPU s/strain | η ± σ₅ | Δη/σ₅,ref | Δη/σ₅,comb | λ/η ± σ₅ | Δ(λ/η)/σ₅,ref | Δ(λ/η)/σ₅,comb |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for (scene, control, d) in sorted(groups, key=lambda k: (k[0], k[1], -float(k[2]))):
    rs = groups[(scene, control, d)]
    ref = reference(scene)
    # averaging window 2 … 8, or 2 … 6 for the N = 2000 runs
    window = 4.0 if scene.endswith("-n2000") else 6.0
    steps = sum(float(r["window_steps"]) for r in rs) / len(rs) / window
    cpu = sum(float(r["cpu_per_strain"]) for r in rs) / len(rs)
    cells = [scene, control, d, str(len(rs)), f"{steps:.0f}", f"{cpu:.2f}"]
    for key, fmt in (("eta", "{:.2f}"), ("lambda_over_eta", "{:.4f}")):
        m, s = stats(rs, key)
        cells.append(f"{fmt.format(m)} ± {fmt.format(s)}")
        if ref and ref is not rs:
            mr, sr = stats(ref, key)
            cells.append(f"{(m - mr) / sr:+.1f}")
            cells.append(f"{(m - mr) / math.hypot(s, sr):+.1f}")
        elif ref is rs:
            cells += ["ref", "ref"]
        else:
            cells += ["–", "–"]
    print("| " + " | ".join(cells) + " |")

# χ² of each setting against the references, in combined σ₅, over the scenes at N = 500
# where the default of revisions 1-4 (fastest 2e-3) and the stress control (2e-3) both have five seeds
pairs = [("fastest", "0.002"), ("stress", "2e-3")]
scenes = sorted({k[0] for k in groups if not k[0].endswith("-n2000")
                 and all(len(groups.get((k[0],) + p, [])) == 5 for p in pairs)
                 and reference(k[0]) is not None})
print()
for control, d in pairs:
    chi2, worst, steps = 0.0, (0.0, ""), []
    for scene in scenes:
        rs, ref = groups[(scene, control, d)], reference(scene)
        for key in ("eta", "lambda_over_eta"):
            (m, s), (mr, sr) = stats(rs, key), stats(ref, key)
            z = (m - mr) / math.hypot(s, sr)
            chi2 += z * z
            worst = max(worst, (abs(z), f"{scene} {key} {z:+.1f}"))
        steps.append(sum(float(r["window_steps"]) for r in rs) / 5 / 6.0)
    base = [sum(float(r["window_steps"]) for r in groups[(sc, "fastest", "0.002")]) / 5 / 6.0
            for sc in scenes]
    ratio = [a / b for a, b in zip(steps, base)]
    print(f"- {control} {d}: χ² = {chi2:.1f} over {2 * len(scenes)} values ({len(scenes)} scenes); "
          f"largest {worst[1]}; steps per strain {min(ratio):.2f}–{max(ratio):.2f}× those of fastest 2e-3")
