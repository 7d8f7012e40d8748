#!/usr/bin/env python3
"""The ratchets' cost-error front at N = 500: every scheme at three step sizes, one seed
each, against the five-seed references of revision 2's table (summarise.py REFERENCE).
Each run appends one row to front.csv as it ends; rows already present are skipped, so
the queue resumes across sittings, and two queues on disjoint scenes can share the log.

Usage: front.py ODDFLOW_BINARY [SCENE ...]   (scenes as model-flow-phi; default: both
ratchets in both flows at phi = 0.70 and 0.75; smooth and gear-like scenes of ACHIRAL,
against the five-seed references of step_control_seeds.csv, when named)
       front.py --table                     (prints the front from front.csv)
       front.py --plot                      (writes front.svg from front.csv)
       front.py --best                      (per scene: the cheapest runs within 1 s)"""
import csv, json, math, os, subprocess, sys

from run_queue import append  # the CSV log's one-row append (header on a new file)

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "front.csv")
SEEDS_CSV = os.path.join(HERE, "..", "step_control_seeds.csv")
FIELDS = ["scene", "scheme", "d_max", "seed", "eta", "lambda_over_eta", "steps",
          "cpu_seconds", "revision", "failure"]
SCENES = [f"{m}-{f}-{p}" for p in ("0.7", "0.75") for f in ("shear", "extension")
          for m in ("ratchet-ccw", "ratchet-cw")]
# scheme name -> run flags (revision 3 defaults, with the fastest-particle control, unless
# the scheme says otherwise)
SCHEMES = {
    "euler": ["--integrator", "euler"],
    "midpoint": ["--integrator", "midpoint"],
    "implicit-contacts": ["--integrator", "implicit-contacts"],
    "implicit-stretch": [],
    "implicit-stretch, revision 2": ["--events", "consistent", "--relaxation", "linear"],
    "implicit-stretch, pair-rms": ["--step-control", "pair-rms"],
    "implicit-stretch, error": ["--step-control", "error"],
    "implicit-stretch, stress": ["--step-control", "stress"],
}
# smooth and gear-like particles (the step-control issue's front, same method): every
# integrator explicitly, and the three step controls at the model's default integrator
# (explicit Euler for smooth particles, implicit-stretch for gear-like ones); named on
# the command line, not run by default
ACHIRAL = ["smooth-shear-0.7", "smooth-extension-0.7", "gear-shear-0.7",
           "gear-extension-0.7", "gear-shear-0.75"]
ACHIRAL_SCHEMES = {
    "euler": ["--integrator", "euler"],
    "midpoint": ["--integrator", "midpoint"],
    "implicit-contacts": ["--integrator", "implicit-contacts"],
    "implicit-stretch": ["--integrator", "implicit-stretch"],
    "pair-rms": ["--step-control", "pair-rms"],
    "error": ["--step-control", "error"],
    "stress": ["--step-control", "stress"],
}
ALL_SCHEMES = list(SCHEMES) + [k for k in ACHIRAL_SCHEMES if k not in SCHEMES]
D_VALUES = ["4e-3", "2e-3", "1e-3"]
# the step controls by error take a tolerance, not a d_max: for them the d_max column
# holds the tolerance (coarse to fine) and d_max stays at its default
TOLERANCES = {"implicit-stretch, error": ["1e-4", "3e-5", "1e-5"],
              "implicit-stretch, stress": ["4e-3", "2e-3", "1e-3"],
              "error": ["1e-4", "3e-5", "1e-5"], "stress": ["4e-3", "2e-3", "1e-3"]}


def schemes_of(scene):
    """The schemes run for a scene: the ratchets' or the achiral models'."""
    return ACHIRAL_SCHEMES if scene in ACHIRAL else SCHEMES


def references():
    """Per scene (η, se, λ/η, se) of its five-seed reference: the ratchets' from
    summarise.py; smooth and gear-like particles' from step_control_seeds.csv
    (seeds_reference.py: the fastest-particle control at a fine d_max)."""
    sys.path.insert(0, HERE)
    from summarise import REFERENCE, mean_se
    out = dict(REFERENCE)
    sys.path.insert(0, os.path.dirname(SEEDS_CSV))
    from seeds_reference import reference
    groups = {}
    for r in csv.DictReader(open(SEEDS_CSV)):
        if not r["failure"]:
            groups.setdefault((r["scene"], r["control"], r["d_max"]), []).append(r)
    for scene in ACHIRAL:
        rs = reference(groups, scene) or []
        if len(rs) >= 3:
            eta = mean_se([float(r["eta"]) for r in rs])
            lam = mean_se([float(r["lambda_over_eta"]) for r in rs])
            out[scene] = (eta[0], eta[1], lam[0], lam[1])
    return out


def values(scheme):
    """The settings of a scheme, coarse to fine: d_max, or the tolerance (TOLERANCES)."""
    return TOLERANCES.get(scheme, D_VALUES)
STRAIN, AVERAGE_FROM, SEED = "8", "2", 1


def present():
    if not os.path.exists(OUT):
        return set()
    with open(OUT) as f:
        return {(r["scene"], r["scheme"], r["d_max"], r["seed"]) for r in csv.DictReader(f)}


def run(binary, scene, scheme, d_max):
    model, flow, phi = scene.rsplit("-", 2)
    cmd = [binary, "run", "--json", "--profile", "--model", model, "--flow", flow,
           "--phi", phi, "--rate", "+1", "--particles", "500", "--strain", STRAIN,
           "--average-from", AVERAGE_FROM, "--seed", str(SEED)]
    if scheme in TOLERANCES:
        cmd += ["--tolerance", d_max]
    else:
        cmd += ["--d-max", d_max]
        if "--step-control" not in schemes_of(scene)[scheme]:
            # d_max is the knob of the fastest-particle control (revisions 1-4); under
            # revision 5's default it would set only the first step
            cmd += ["--step-control", "fastest"]
    out = subprocess.run(cmd + schemes_of(scene)[scheme], capture_output=True, text=True)
    row = {"scene": scene, "scheme": scheme, "d_max": d_max, "seed": SEED}
    lines = out.stdout.strip().splitlines()
    if out.returncode != 0 or not lines:
        # a failed run is a result of the front (blow-up, overlap): logged with its reason
        row["failure"] = (out.stderr.strip().splitlines() or ["no output"])[-1][:200]
        return row
    v = json.loads(lines[-1])
    row.update({"eta": v["eta"], "lambda_over_eta": v["lambda_over_eta"],
                "steps": v["steps"], "cpu_seconds": v["profile"]["window_cpu_seconds"],
                "revision": v.get("numerics_revision", ""), "failure": ""})
    return row


def single_run_sd():
    """Per scene, the seed-to-seed standard deviation of one run (η, λ/η), pooled over
    every five-seed setting of the scene in revision3.csv over the same window (averaged
    from 2): each setting's squared deviations from its own mean, over the degrees of
    freedom of all of them. Five seeds alone give a standard deviation to about ±35 %
    (ratchet I in extension at 0.70: 0.57 from the revision 3 default's seeds, 1.0–1.6
    from the other settings'); pooled, a bias of one setting does not enter."""
    groups = {}
    with open(os.path.join(HERE, "revision3.csv")) as f:
        for r in csv.DictReader(f):
            if r["average_from"] == AVERAGE_FROM:
                groups.setdefault(r["scene"], []).append(r)
    # smooth and gear-like particles: every setting of step_control_seeds.csv (strain 8
    # averaged from 2, as here)
    with open(SEEDS_CSV) as f:
        for r in csv.DictReader(f):
            if r["scene"] in ACHIRAL and not r["failure"]:
                key = f"{r['scene']}+{r['control']}:{r['d_max']}"
                groups.setdefault(key, []).append(r)
    sums = {}
    for name, rs in groups.items():
        if len(rs) < 3:
            continue
        scene = name.partition("+")[0]
        acc = sums.setdefault(scene, [0.0, 0.0, 0])
        for i, k in enumerate(("eta", "lambda_over_eta")):
            xs = [float(r[k]) for r in rs]
            m = sum(xs) / len(xs)
            acc[i] += sum((x - m) ** 2 for x in xs)
        acc[2] += len(rs) - 1
    return {scene: (math.sqrt(a / n), math.sqrt(b / n)) for scene, (a, b, n) in sums.items()}


def table():
    REFERENCE = references()
    sd = single_run_sd()
    with open(OUT) as f:
        rows = list(csv.DictReader(f))
    print("| scene | scheme | d_max | η | λ/η | Δη/s | Δ(λ/η)/s | steps/strain | CPU s/strain |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["failure"]:
            print(f"| {r['scene']} | {r['scheme']} | {r['d_max']} | failed: {r['failure']} "
                  "| | | | | |")
            continue
        eta, lam = float(r["eta"]), float(r["lambda_over_eta"])
        # s: the seed-to-seed standard deviation of one run at the default, the error bar
        # of a single run
        ref = REFERENCE[r["scene"]]
        s_eta, s_lam = sd[r["scene"]]
        steps = float(r["steps"]) / float(STRAIN)
        cpu = float(r["cpu_seconds"]) / float(STRAIN)
        print(f"| {r['scene']} | {r['scheme']} | {r['d_max']} | {eta:.2f} | {lam:.4f} | "
              f"{(eta - ref[0]) / s_eta:+.1f} | {(lam - ref[2]) / s_lam:+.1f} | "
              f"{steps:.0f} | {cpu:.2f} |")


def best():
    """Per scene, the three cheapest runs with both |Δη| and |Δ(λ/η)| within one run's
    seed-to-seed deviation, and the default's run (stress control, tolerance 2e-3)."""
    REFERENCE = references()
    sd = single_run_sd()
    with open(OUT) as f:
        rows = [r for r in csv.DictReader(f) if not r["failure"]]
    print("| scene | runs | cheapest within 1 s (scheme, setting: CPU s/strain, Δη/s, Δ(λ/η)/s) "
          "| the default (stress 2e-3) |")
    print("|---|---|---|---|")
    for scene in SCENES + ACHIRAL:
        rs = [r for r in rows if r["scene"] == scene]
        if not rs:
            continue
        ref, (s_eta, s_lam) = REFERENCE[scene], sd[scene]

        def cell(r):
            d_eta = (float(r["eta"]) - ref[0]) / s_eta
            d_lam = (float(r["lambda_over_eta"]) - ref[2]) / s_lam
            cpu = float(r["cpu_seconds"]) / float(STRAIN)
            return cpu, d_eta, d_lam, f"{r['scheme']} {r['d_max']}: {cpu:.2f}, {d_eta:+.1f}, {d_lam:+.1f}"

        ok = sorted((cell(r) for r in rs), key=lambda c: c[0])
        ok = [c[3] for c in ok if abs(c[1]) <= 1 and abs(c[2]) <= 1][:3]
        default = [cell(r)[3] for r in rs
                   if r["scheme"] in ("implicit-stretch, stress", "stress")
                   and r["d_max"] == "2e-3"]
        print(f"| {scene} | {len(rs)} | {'; '.join(ok) or '—'} | {'; '.join(default) or '—'} |")


def points():
    """(scene, scheme, d_max, CPU s/strain, error) of every finished run; the error is the
    larger of |Δη| and |Δ(λ/η)| in units of one run's seed-to-seed deviation."""
    REFERENCE = references()
    sd = single_run_sd()
    with open(OUT) as f:
        for r in csv.DictReader(f):
            if r["failure"]:
                continue
            ref = REFERENCE[r["scene"]]
            s_eta, s_lam = sd[r["scene"]]
            err = max(abs(float(r["eta"]) - ref[0]) / s_eta,
                      abs(float(r["lambda_over_eta"]) - ref[2]) / s_lam)
            yield (r["scene"], r["scheme"], values(r["scheme"]).index(r["d_max"]),
                   float(r["cpu_seconds"]) / float(STRAIN), err)


def plot():
    """front.svg: one panel per scene, CPU per strain (log) against the error, a marker
    per run, one colour per scheme, marker size growing with d_max."""
    pts = list(points())
    colours = dict(zip(ALL_SCHEMES, ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                     "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22",
                                     "#000000"]))
    scenes = [s for s in SCENES + ACHIRAL if any(p[0] == s for p in pts)]
    shown = [k for k in ALL_SCHEMES if any(p[1] == k for p in pts)]
    w, h, cols = 300, 220, 4
    rows = max(1, -(-len(scenes) // cols))
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{cols * w}" '
           f'height="{rows * h + 40 + 18 * len(shown)}" font-family="sans-serif" '
           'font-size="11">']
    cpu = [p[3] for p in pts] or [1.0]
    lo, hi = math.log10(min(cpu)) - 0.05, math.log10(max(cpu)) + 0.05
    top = max([p[4] for p in pts] + [3.0])
    for i, scene in enumerate(scenes):
        x0, y0 = (i % cols) * w + 45, (i // cols) * h + 20
        pw, ph = w - 60, h - 55
        out.append(f'<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" '
                   'stroke="#888"/>')
        out.append(f'<text x="{x0 + pw / 2}" y="{y0 - 5}" text-anchor="middle">{scene}</text>')
        # one run's deviation: the band an unbiased setting falls in two times out of three
        y1 = y0 + ph - ph * 1.0 / top
        out.append(f'<line x1="{x0}" x2="{x0 + pw}" y1="{y1}" y2="{y1}" stroke="#bbb" '
                   'stroke-dasharray="3,3"/>')
        out.append(f'<text x="{x0 - 4}" y="{y1 + 4}" text-anchor="end">1</text>')
        out.append(f'<text x="{x0 - 4}" y="{y0 + 4}" text-anchor="end">{top:.0f}</text>')
        out.append(f'<text x="{x0 + pw / 2}" y="{y0 + ph + 28}" text-anchor="middle">'
                   'CPU s per strain (log)</text>')
        for tick in range(math.ceil(lo), math.floor(hi) + 1):
            tx = x0 + pw * (tick - lo) / (hi - lo)
            out.append(f'<text x="{tx}" y="{y0 + ph + 13}" text-anchor="middle">'
                       f'{10 ** tick:g}</text>')
        for (_, scheme, d, c, e) in (p for p in pts if p[0] == scene):
            px = x0 + pw * (math.log10(c) - lo) / (hi - lo)
            py = y0 + ph - ph * min(e, top) / top
            r = 2.5 + 1.5 * (2 - d)
            out.append(f'<circle cx="{px:.1f}" cy="{py:.1f}" r="{r:.1f}" fill="none" '
                       f'stroke="{colours[scheme]}" stroke-width="1.5"/>')
    y = rows * h + 30
    out.append(f'<text x="10" y="{y}">error: max(|Δη|, |Δ(λ/η)|) from the five-seed reference, '
               'in one run\'s seed-to-seed deviation (pooled over five-seed settings); circles grow with '
               'the setting (d_max 1e-3, 2e-3, 4e-3; tolerance fine to coarse)</text>')
    for k, scheme in enumerate(shown):
        out.append(f'<circle cx="20" cy="{y + 14 + 18 * k}" r="4" fill="none" '
                   f'stroke="{colours[scheme]}" stroke-width="1.5"/>')
        out.append(f'<text x="30" y="{y + 18 + 18 * k}">{scheme}</text>')
    out.append("</svg>")
    with open(os.path.join(HERE, "front.svg"), "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    if sys.argv[1:] == ["--table"]:
        return table()
    if sys.argv[1:] == ["--plot"]:
        return plot()
    if sys.argv[1:] == ["--best"]:
        return best()
    binary, scenes = sys.argv[1], sys.argv[2:] or SCENES
    for scene in scenes:
        for scheme in schemes_of(scene):
            for d_max in values(scheme):
                if (scene, scheme, d_max, str(SEED)) in present():
                    continue
                append(OUT, FIELDS, run(binary, scene, scheme, d_max))


if __name__ == "__main__":
    main()
