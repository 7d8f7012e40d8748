#!/usr/bin/env python3
"""Five seeds of every ratchet scene of revision 2's table at the revision 3 default, one
run at a time, appended to revision3.csv (rows already present are skipped, so the queue
resumes). Usage: revision3.py [--average-from S] ODDFLOW_BINARY [SCENE ...] (S: the strain
averaging starts at, 3 unless given; revision 2's references average from 2; scenes as model-flow-phi, with
an optional "+linear", "+consistent" or "+revision2" suffix: revision 3 with the linear
relaxation of revision 2, with the hold of revision 2, revision 2 itself, or revision 3
with the pair-rms step control at d_max = 1e-3 ("+pair-rms"), or revision 3 with the
error step control of revision 4 at the tolerance T ("+error:T"), or with the stress
error step control of revision 5 at the tolerance T ("+stress:T"), or revision 3 at
d_max = D ("+d-max:D", the references at today's numerics); "coulomb" is
Coulomb friction with μ = 1)."""
import csv, json, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
# REVISION3_CSV=path writes the rows elsewhere (a later build's check against this file)
OUT = os.environ.get("REVISION3_CSV", os.path.join(HERE, "revision3.csv"))
FIELDS = ["scene", "seed", "eta", "lambda_over_eta", "steps", "cpu_seconds", "revision",
          "held_per_step", "refine_rounds_per_step", "fresh_columns_per_step", "average_from"]
SCENES = ["ratchet-ccw-shear-0.7", "ratchet-cw-shear-0.7", "ratchet-ccw-extension-0.7",
          "ratchet-cw-extension-0.7", "ratchet-ccw-shear-0.75", "ratchet-cw-shear-0.75",
          "ratchet-ccw-extension-0.75"]


def present():
    if not os.path.exists(OUT):
        return set()
    with open(OUT) as f:
        return {(r["scene"], r["seed"], r["average_from"]) for r in csv.DictReader(f)}


def main():
    args = sys.argv[1:]
    average_from = "3"
    if args[:1] == ["--average-from"]:
        average_from, args = args[1], args[2:]
    binary = args[0]
    scenes = args[1:] or SCENES
    for scene in scenes:
        name, _, variant = scene.partition("+")
        model, flow, phi = name.rsplit("-", 2)
        variant, _, tolerance = variant.partition(":")
        extra = {"": ["--events", "refined", "--relaxation", "exponential"],
                 "linear": ["--events", "refined", "--relaxation", "linear"],
                 "consistent": ["--events", "consistent", "--relaxation", "exponential"],
                 "revision2": ["--events", "consistent", "--relaxation", "linear"],
                 "pair-rms": ["--events", "refined", "--relaxation", "exponential",
                              "--step-control", "pair-rms", "--d-max", "1e-3"],
                 "error": ["--events", "refined", "--relaxation", "exponential",
                           "--step-control", "error", "--tolerance", tolerance],
                 "stress": ["--events", "refined", "--relaxation", "exponential",
                            "--step-control", "stress", "--tolerance", tolerance],
                 "d-max": ["--events", "refined", "--relaxation", "exponential",
                           "--d-max", tolerance]}[variant]
        if model == "coulomb":
            extra = extra + ["--mu", "1"]
        for seed in range(1, 6):
            if (scene, str(seed), average_from) in present():
                continue
            out = subprocess.run(
                [binary, "run", "--json", "--profile", "--model", model, "--flow", flow,
                 "--phi", phi, "--rate", "+1", "--particles", "500", "--strain", "8",
                 "--seed", str(seed), "--average-from", average_from] + extra, capture_output=True, text=True, check=True)
            v = json.loads(out.stdout.strip().splitlines()[-1])
            p, steps = v["profile"], max(v["profile"]["window_steps"], 1)
            new = not os.path.exists(OUT)
            with open(OUT, "a", newline="") as f:
                w = csv.DictWriter(f, fieldnames=FIELDS)
                if new:
                    w.writeheader()
                w.writerow({
                    "scene": scene, "seed": seed, "eta": v["eta"],
                    "lambda_over_eta": v["lambda_over_eta"], "steps": v["steps"],
                    "cpu_seconds": p["window_cpu_seconds"],
                    "revision": v.get("numerics_revision", ""),
                    "held_per_step": p["held"] / steps,
                    "refine_rounds_per_step": p.get("refine_rounds", 0) / steps,
                    "fresh_columns_per_step": p.get("fresh_columns", 0) / steps,
                    "average_from": average_from})


if __name__ == "__main__":
    main()
