#!/usr/bin/env bash
# Measurements of docs/bench/step_control.md: steps per strain against N, and the
# five-seed validation with CPU per strain, old (fastest) and new (pair-rms, error, stress)
# step control. For the error and stress controls the d_max column holds their tolerance.
# usage: docs/bench/step_control.sh BIN [scaling|seeds|error-seeds|scenes|jamming|large|stress|stress-scaling|n10000|default|dilute|all]
# (large: SEEDS="1 3 5" runs only those seeds, so two queues can share the seeds)
# Resumable: a row already in its CSV is skipped. One simulation at a time.
set -u
bin=$1; what=${2:-all}
here=$(cd "$(dirname "$0")" && pwd)
scaling=$here/step_control_scaling.csv
seeds=$here/step_control_seeds.csv
[ -f "$scaling" ] || echo "model,particles,control,d_max,seed,window_strain,window_steps,steps_per_strain,window_cpu_seconds,cpu_per_strain,max_overlap,failure" > "$scaling"
[ -f "$seeds" ] || echo "scene,control,integrator,d_max,seed,eta,lambda_over_eta,steps,window_steps,cpu_per_strain,max_overlap,failure" > "$seeds"

# one run; prints its JSON summary line (or nothing on failure, the error on stderr)
one() { local d; d=$(mktemp -d); "$bin" run "$@" --json --profile --out "$d" 2>"$d.err" | tail -1; tail -1 "$d.err" >&2; rm -rf "$d" "$d.err"; }

row() { python3 -c '
import json, sys
keys = sys.argv[1].split(","); pre = sys.argv[2]; t0 = float(sys.argv[3]); t1 = float(sys.argv[4])
line = sys.stdin.read().strip()
try:
    d = json.loads(line)
except Exception:
    print(pre + "," * (len(keys) - 1) + "failed"); sys.exit()
p = d.get("profile", {}); w = t1 - t0
v = dict(d, window_strain=w, window_steps=p.get("window_steps"), window_cpu_seconds=p.get("window_cpu_seconds"))
v["steps_per_strain"] = v["window_steps"] / w
v["cpu_per_strain"] = v["window_cpu_seconds"] / w
v["failure"] = ""
print(pre + "," + ",".join(str(v[k]) for k in keys))' "$@"; }

# the argument that gives a control its setting: a tolerance for the error controls, else d_max
setting() { if [ "$1" = error ] || [ "$1" = stress ]; then echo "--tolerance $2"; else echo "--d-max $2"; fi; }

# one run at N, shear 0.70, seed 1, timed over strain 0.5 ... 1.5, into the scaling CSV:
# scale MODEL N CONTROL VALUE
scale() {
  local key="$1,$2,$3,$4,1"
  grep -q "^$key," "$scaling" && return
  one --model "$1" --flow shear --phi 0.7 --rate +1 --seed 1 --particles "$2" --strain 1.5 \
      --average-from 0.5 --time-from 0.5 --step-control "$3" $(setting "$3" "$4") \
    | row window_strain,window_steps,steps_per_strain,window_cpu_seconds,cpu_per_strain,max_overlap,failure "$key" 0.5 1.5 >> "$scaling"
}

# seeds 1-5 (or $SEEDS) of one setting, averaged and timed from strain 2, into the seeds
# CSV: five MODEL FLOW PHI CONTROL VALUE [PARTICLES STRAIN SCENE]
five() {
  local model=$1 flow=$2 phi=$3 control=$4 value=$5 n=${6:-500} strain=${7:-8}
  local scene=${8:-$1-$2-$3} integrator key seed
  integrator=$([ "$model" = smooth ] && echo euler || echo implicit-stretch)
  for seed in ${SEEDS:-1 2 3 4 5}; do
    key="$scene,$control,$integrator,$value,$seed"
    grep -q "^$key," "$seeds" && continue
    one --model "$model" --flow "$flow" --phi "$phi" --rate +1 --seed "$seed" --particles "$n" \
        --strain "$strain" --average-from 2 --time-from 2 --step-control "$control" \
        $(setting "$control" "$value") \
      | row eta,lambda_over_eta,steps,window_steps,cpu_per_strain,max_overlap,failure "$key" 2 "$strain" >> "$seeds"
  done
}

if [ "$what" = scaling ] || [ "$what" = all ]; then
  # the old and the new control back to back at each N, then the new one at d_max = 1e-3;
  # the error control (last; its tolerance in the d_max column) came a session later
  for model in smooth gear; do for n in 250 500 1000 2000 4000; do
    tol=$([ $model = smooth ] && echo 1.5e-5 || echo 3e-5)
    for spec in "fastest 0.002" "pair-rms 0.002" "pair-rms 0.001" "error $tol"; do
      scale $model $n $spec
    done
  done; done
fi

if [ "$what" = seeds ] || [ "$what" = all ]; then
  # model control d_max; the references are the old control at a quarter (smooth) and
  # half (gear) of the default d_max
  for spec in "smooth pair-rms 0.002" "gear pair-rms 0.002" "smooth fastest 0.002" \
              "gear fastest 0.002" "smooth fastest 0.0005" "gear fastest 0.001" \
              "smooth pair-rms 0.001" "gear pair-rms 0.001" "smooth pair-rms 0.0005" \
              "gear pair-rms 0.0005"; do
    set -- $spec; five $1 shear 0.7 $2 $3
  done
fi

if [ "$what" = error-seeds ] || [ "$what" = all ]; then
  # the error control (numerics revision 4) at its tolerance, default d_max
  for spec in "smooth 3e-5" "smooth 1.5e-5" "smooth 7e-6" "gear 3e-5" "gear 1e-4"; do
    set -- $spec; five $1 shear 0.7 error $2
  done
fi

if [ "$what" = scenes ] || [ "$what" = all ]; then
  # the other scenes of the validation (extension at 0.70, both flows at 0.75): pair-rms at
  # d_max = 1e-3 first, then the references (the old control at the finest d_max of the
  # shear table: 5e-4 smooth, 1e-3 gear-like)
  for spec in "smooth extension 0.7" "gear extension 0.7" "smooth shear 0.75" "gear shear 0.75" \
              "smooth extension 0.75" "gear extension 0.75"; do
    set -- $spec
    ref=$([ $1 = smooth ] && echo 0.0005 || echo 0.001)
    five $1 $2 $3 pair-rms 0.001
    five $1 $2 $3 fastest $ref
  done
fi

if [ "$what" = jamming ] || [ "$what" = all ]; then
  # gear-like at φ = 0.75, where pair-rms at 1e-3 fails: the default (fastest 2e-3) and the
  # error control against the reference of "scenes"
  five gear shear 0.75 fastest 0.002
  five gear shear 0.75 error 1e-4
fi

if [ "$what" = large ] || [ "$what" = all ]; then
  # does a fixed step lose accuracy with N? smooth, shear 0.70, N = 2000, strain 6 averaged
  # from 2: pair-rms at 1e-3 (a fixed step of 1e-3 there) against the old control at 5e-4
  five smooth shear 0.7 pair-rms 0.001 2000 6 smooth-shear-0.7-n2000
  five smooth shear 0.7 fastest 0.0005 2000 6 smooth-shear-0.7-n2000
fi

if [ "$what" = stress ] || [ "$what" = all ]; then
  # the control by the stress's error (numerics revision 5) in every scene of the
  # validation, at TOL (default 2e-3), the scenes where the other controls failed first
  tol=${TOL:-2e-3}
  for spec in "gear extension 0.7" "gear shear 0.75" "smooth extension 0.75" "smooth shear 0.75" \
              "smooth extension 0.7" "smooth shear 0.7" "gear shear 0.7" "gear extension 0.75"; do
    set -- $spec; five $1 $2 $3 stress $tol
  done
fi

if [ "$what" = stress-scaling ] || [ "$what" = all ]; then
  # steps per strain against N under the stress control (shear 0.70, as "scaling")
  tol=${TOL:-2e-3}
  for model in smooth gear; do for n in 250 500 1000 2000 4000; do
    scale $model $n stress $tol
  done; done
fi

if [ "$what" = default ] || [ "$what" = all ]; then
  # the old default (fastest, d_max 2e-3) in the scenes of "scenes" it was not yet run in
  for spec in "smooth extension 0.7" "gear extension 0.7" "smooth shear 0.75" \
              "smooth extension 0.75" "gear extension 0.75"; do
    set -- $spec; five $1 $2 $3 fastest 0.002
  done
fi

if [ "$what" = n10000 ] || [ "$what" = all ]; then
  # N = 10 000, the top of the step-control issue's range: the old control and the stress
  # control, back to back per model
  for model in smooth gear; do
    scale $model 10000 fastest 0.002
    scale $model 10000 stress 2e-3
  done
fi

if [ "$what" = dilute ] || [ "$what" = all ]; then
  # below jamming, where the stress control's steps grow to the caps: the stress control,
  # the old default and a reference (the old control at 5e-4), shear at φ = 0.30 and 0.50
  for spec in "smooth 0.3" "smooth 0.5" "gear 0.5" "ratchet-ccw 0.5"; do
    set -- $spec
    for setting in "stress 2e-3" "fastest 0.002" "fastest 0.0005"; do
      five $1 shear $2 $setting
    done
  done
fi
