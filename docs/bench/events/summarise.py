#!/usr/bin/env python3
"""Tables of docs/bench/events.md from the logged runs (docs/bench/events/runs.jsonl).

Every run is N = 500, strain 8, averaged from strain 2; means and standard errors are over
the five seeds (so σ is the error of a five-seed campaign point), and CPU seconds per strain
are those of each run's own thread (two runs at a time on two cores). A setting is compared
with the scene's reference (its finest consistent run) by Δ/σ with σ = √(σ_a² + σ_ref²).
"""
import collections, json, math, pathlib, sys

here = pathlib.Path(__file__).resolve().parent
runs = collections.defaultdict(list)
for line in open(here / "runs.jsonl"):
    d = json.loads(line)
    model, flow, phi, events, integrator, dmax, seed = d["key"].split(":")
    runs[(model, flow, phi)].append(((events, integrator, float(dmax)), d["result"]))

def mean_se(v):
    n = len(v)
    m = sum(v) / n
    se = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1) / n) if n > 1 else float("nan")
    return m, se

LABEL = {
    ("lagged", "euler", 0.002): "revision 1 default: lagged, Euler 2e-3",
    ("consistent", "implicit-contacts", 0.002): "revision 2 default: consistent, implicit-contacts 2e-3",
}
REFS = [("consistent", "euler", 0.0005), ("consistent", "implicit-contacts", 0.0005)]

out = []
out.append("| scene | setting | seeds | η | Δη/σ | λ/η | Δ(λ/η)/σ | CPU s/strain | steps/strain |")
out.append("|---|---|---|---|---|---|---|---|---|")
diag = []
diag.append("| scene | setting | mean engaged lifetime (steps) | episodes ≤ 2 steps | slip reversals | held per step | extra solve columns per step |")
diag.append("|---|---|---|---|---|---|---|")
ratios = []
for scene in sorted(runs):
    by = collections.defaultdict(list)
    for s, r in runs[scene]:
        by[s].append(r)
    ref = next((s for s in REFS if len(by.get(s, [])) >= 5), None)
    stats = {}
    for s, rs in by.items():
        eta = mean_se([r["eta"] for r in rs])
        loe = mean_se([r["lambda_over_eta"] for r in rs])
        cpu = sum(r["profile"]["window_cpu_seconds"] for r in rs) / len(rs) / 8.0
        steps = sum(r["steps"] for r in rs) / len(rs) / 8.0
        stats[s] = (len(rs), eta, loe, cpu, steps, rs)
    order = sorted(stats, key=lambda s: (s != ref, -s[2], s[0], s[1]))
    name = f"{scene[0]} {scene[1]} {scene[2]}"
    for s in order:
        n, eta, loe, cpu, steps, rs = stats[s]
        if ref and s != ref and n >= 2:
            _, reta, rloe, *_ = stats[ref]
            de = (eta[0] - reta[0]) / math.hypot(eta[1], reta[1])
            dl = (loe[0] - rloe[0]) / math.hypot(loe[1], rloe[1])
            dz = f"{de:+.1f}", f"{dl:+.1f}"
        else:
            dz = ("reference", "reference") if s == ref else ("", "")
        label = LABEL.get(s, f"{s[0]}, {s[1]} {s[2]:g}")
        out.append(f"| {name} | {label} | {n} | {eta[0]:.2f} ± {eta[1]:.2f} | {dz[0]} | {loe[0]:.4f} ± {loe[1]:.4f} | {dz[1]} | {cpu:.2f} | {steps:.0f} |")
        e = [r.get("engagement") or {} for r in rs]
        f = lambda k: sum(x.get(k, float("nan")) for x in e) / len(e)
        sr = f("slip_reversal_fraction")
        diag.append(f"| {name} | {label} | {f('lifetime_steps'):.0f} | {f('short_fraction'):.2f} | {'' if math.isnan(sr) else f'{sr:.2f}'} | {f('held_per_step'):.2f} | {f('extra_solves_per_step'):.2f} |")
    new, old = ("consistent", "implicit-contacts", 0.002), ("lagged", "euler", 0.002)
    if new in stats and old in stats:
        ratios.append(f"| {name} | {stats[new][3] / stats[old][3]:.2f} | {stats[new][4] / stats[old][4]:.2f} |")

print("## Five seeds per setting\n")
print("\n".join(out))
print("\n## What the decision does, by setting\n")
print("\n".join(diag))
if ratios:
    print("\n## Cost of the revision 2 default relative to revision 1, same scene, same batch\n")
    print("| scene | CPU per strain | steps per strain |\n|---|---|---|")
    print("\n".join(ratios))
