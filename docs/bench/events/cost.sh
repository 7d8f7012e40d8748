#!/usr/bin/env bash
# Same-run CPU ratio of the numerics revision 2 default against revision 1, per ratchet
# scene: the two settings alternate, REPEAT times each, on one pinned core, and each run's
# thread CPU time over strain 1 … 3 is taken (N = 500, seed 1). Writes docs/bench/events/cost.md.
set -euo pipefail
cd "$(dirname "$0")/../../.."
bin=${BIN:-target/release/oddflow}
repeat=${REPEAT:-2}
core=${CORE:-1}
out=docs/bench/events/cost.md
{
  echo "# CPU per strain: revision 2 default against revision 1, same run"
  echo
  echo "One pinned core (taskset -c $core), N = 500, seed 1, strain window 1 … 3, fastest of $repeat alternating repeats."
  echo
  echo "| scene | revision 1 (lagged, euler 2e-3) s/strain | revision 2 (consistent, implicit-stretch 2e-3) s/strain | ratio |"
  echo "|---|---|---|---|"
} > "$out"
for scene in "${@:-ratchet-ccw:shear:0.7 ratchet-cw:shear:0.7}"; do
  for sc in $scene; do
    IFS=: read -r model flow phi <<<"$sc"
    best1=1e9; best2=1e9
    for r in $(seq "$repeat"); do
      for setting in "lagged euler" "consistent implicit-stretch"; do
        set -- $setting
        t=$(taskset -c "$core" "$bin" run --model "$model" --flow "$flow" --phi "$phi" --rate +1 --seed 1 \
            --particles 500 --strain 3 --average-from 1 --events "$1" --integrator "$2" --d-max 0.002 \
            --time-from 1 --json --profile 2>/dev/null | tail -1 |
            python3 -c "import json,sys; p=json.load(sys.stdin)['profile']; print(p['window_cpu_seconds']/(3-p['window_from']))")
        if [ "$1" = lagged ]; then best1=$(python3 -c "print(min($best1,$t))"); else best2=$(python3 -c "print(min($best2,$t))"); fi
      done
    done
    python3 -c "print('| $model $flow $phi | %.2f | %.2f | %.2f |' % ($best1, $best2, $best2/$best1))" >> "$out"
  done
done
cat "$out"
