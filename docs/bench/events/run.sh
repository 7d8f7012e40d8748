#!/usr/bin/env bash
# Five-seed check of the ratchet stick/slide decision (numerics revisions 1 and 2).
# Usage: docs/bench/events/run.sh SPEC...   with SPEC = model:flow:phi:events:integrator:d_max
# Each run (N = 500, strain 8, averaged from 2, seeds 1-5) appends one JSON line to
# docs/bench/events/runs.jsonl; runs already logged are skipped, so the script resumes.
set -euo pipefail
cd "$(dirname "$0")/../../.."
bin=${BIN:-target/release/oddflow}
log=docs/bench/events/runs.jsonl
touch "$log"
jobs=()
for spec in "$@"; do
  IFS=: read -r model flow phi events integrator dmax <<<"$spec"
  for seed in 1 2 3 4 5; do
    key="$model:$flow:$phi:$events:$integrator:$dmax:$seed"
    grep -q "\"key\":\"$key\"" "$log" || jobs+=("$key")
  done
done
run_one() {
  IFS=: read -r model flow phi events integrator dmax seed <<<"$1"
  out=$("$BIN" run --model "$model" --flow "$flow" --phi "$phi" --rate +1 \
        --seed "$seed" --particles "${PARTICLES:-500}" --strain 8 --average-from 2 \
        --events "$events" --integrator "$integrator" --d-max "$dmax" --json --profile 2>/dev/null | tail -1)
  # a run that failed or was killed prints no summary and is not logged (it runs again)
  [ -n "$out" ] && printf '{"key":"%s","result":%s}\n' "$1" "$out" >> docs/bench/events/runs.jsonl
}
export BIN="$bin"
export -f run_one
printf '%s\n' "${jobs[@]}" | xargs -P "${JOBS:-2}" -I{} bash -c 'run_one {}'
