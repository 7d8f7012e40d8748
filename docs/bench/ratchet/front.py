#!/usr/bin/env python3
"""The ratchets' cost-error front at N = 500: every scheme at three step sizes, one seed
each, against the five-seed references of revision 2's table (summarise.py REFERENCE).
Each run appends one row to front.csv as it ends; rows already present are skipped, so
the queue resumes across sittings, and two queues on disjoint scenes can share the log.

Usage: front.py ODDFLOW_BINARY [SCENE ...]   (scenes as model-flow-phi; default: both
ratchets in both flows at phi = 0.70 and 0.75)
       front.py --table                     (prints the front from front.csv)"""
import csv, json, math, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "front.csv")
FIELDS = ["scene", "scheme", "d_max", "seed", "eta", "lambda_over_eta", "steps",
          "cpu_seconds", "revision", "failure"]
SCENES = [f"{m}-{f}-{p}" for p in ("0.7", "0.75") for f in ("shear", "extension")
          for m in ("ratchet-ccw", "ratchet-cw")]
# scheme name -> run flags (revision 3 defaults unless the scheme says otherwise)
SCHEMES = {
    "euler": ["--integrator", "euler"],
    "midpoint": ["--integrator", "midpoint"],
    "implicit-contacts": ["--integrator", "implicit-contacts"],
    "implicit-stretch": [],
    "implicit-stretch, revision 2": ["--events", "consistent", "--relaxation", "linear"],
    "implicit-stretch, pair-rms": ["--step-control", "pair-rms"],
}
D_VALUES = ["4e-3", "2e-3", "1e-3"]
STRAIN, AVERAGE_FROM, SEED = "8", "2", 1


def present():
    if not os.path.exists(OUT):
        return set()
    with open(OUT) as f:
        return {(r["scene"], r["scheme"], r["d_max"], r["seed"]) for r in csv.DictReader(f)}


def append(row):
    new = not os.path.exists(OUT)
    with open(OUT, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        if new:
            w.writeheader()
        w.writerow(row)


def run(binary, scene, scheme, d_max):
    model, flow, phi = scene.rsplit("-", 2)
    cmd = [binary, "run", "--json", "--profile", "--model", model, "--flow", flow,
           "--phi", phi, "--rate", "+1", "--particles", "500", "--strain", STRAIN,
           "--average-from", AVERAGE_FROM, "--seed", str(SEED), "--d-max", d_max]
    out = subprocess.run(cmd + SCHEMES[scheme], capture_output=True, text=True)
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


def table():
    sys.path.insert(0, HERE)
    from summarise import REFERENCE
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
        # s: the seed-to-seed standard deviation of the reference (se · √5), the error
        # bar of a single run
        ref = REFERENCE[r["scene"]]
        s_eta, s_lam = ref[1] * math.sqrt(5), ref[3] * math.sqrt(5)
        steps = float(r["steps"]) / float(STRAIN)
        cpu = float(r["cpu_seconds"]) / float(STRAIN)
        print(f"| {r['scene']} | {r['scheme']} | {r['d_max']} | {eta:.2f} | {lam:.4f} | "
              f"{(eta - ref[0]) / s_eta:+.1f} | {(lam - ref[2]) / s_lam:+.1f} | "
              f"{steps:.0f} | {cpu:.2f} |")


def main():
    if sys.argv[1:] == ["--table"]:
        return table()
    binary, scenes = sys.argv[1], sys.argv[2:] or SCENES
    for scene in scenes:
        for scheme in SCHEMES:
            for d_max in D_VALUES:
                if (scene, scheme, d_max, str(SEED)) in present():
                    continue
                append(run(binary, scene, scheme, d_max))


if __name__ == "__main__":
    main()
