#!/bin/sh
# Estimate a campaign, run it, and compare: the estimate from the bench's figures (an
# empty database), then the measured CPU time, then the estimate refitted on the runs.
# usage: run.sh ODDFLOW_BINARY CAMPAIGN_FILE WORKDIR [WORKERS]
set -eu
bin=$1; file=$2; dir=$3; workers=${4:-2}
mkdir -p "$dir"
"$bin" campaign "$file" --estimate --db "$dir/none.sqlite" --workers "$workers" --json | tail -n 1 > "$dir/before.json"
start=$(date +%s.%N)
/usr/bin/time -f '%U %S %e' -o "$dir/time.txt" "$bin" campaign "$file" --db "$dir/run.sqlite" --workers "$workers" --progress plain > /dev/null 2> "$dir/run.log"
"$bin" campaign "$file" --estimate --db "$dir/run.sqlite" --workers "$workers" --json | tail -n 1 > "$dir/after.json"
python3 - "$dir" <<'PY'
import json, sys
d = sys.argv[1]
before = json.load(open(f"{d}/before.json")); after = json.load(open(f"{d}/after.json"))
user, sys_, wall = map(float, open(f"{d}/time.txt").read().split())
cpu = user + sys_
for name, e in [("bench figures", before), ("refitted on the run", after)]:
    print(f"{name}: cpu {e['cpu_seconds']:.1f} s (range {e['cpu_seconds_range'][0]:.1f} … {e['cpu_seconds_range'][1]:.1f}), "
          f"wall {e['wall_seconds']:.1f} s on {e['workers']} workers; measured/estimated cpu {cpu / e['cpu_seconds']:.2f}, wall {wall / e['wall_seconds']:.2f}")
print(f"measured: cpu {cpu:.1f} s (user {user:.1f} + sys {sys_:.1f}), wall {wall:.1f} s")
PY
