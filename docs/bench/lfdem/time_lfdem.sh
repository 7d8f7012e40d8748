#!/bin/bash
# Time LF_DEM (the reference C++ code) on oddflow's own scenes: simple shear, phi = 0.70,
# explicit Euler, step control by the fastest particle with disp_max = d_max = 2e-3,
# started from oddflow's packing (seed 1) converted by oddflow2lfdem.py.
#
# Prints one CSV line per scene:
#   scene,particles,strain,cpu_s,wall_s,cpu_s_per_strain,steps,steps_per_strain,
#   moving_steps_per_strain,ms_per_step,eta_mean_second_half
# cpu_s = user + system CPU seconds of the whole LF_DEM process (setup is < 0.05 s).
# steps = LF_DEM's total_num_timesteps (t_*.dat), which includes one stress-only step of
# ~zero dt at every data output (every 0.01 strain); moving_steps excludes those.
#
# Usage: time_lfdem.sh [scene ...]        scenes: smooth500 gear500 smooth3000 gear3000 (default: all)
# Environment:
#   STRAIN=x        override every scene's strain (e.g. STRAIN=0.02 for a smoke test)
#   LFDEM_CPU=k     pin LF_DEM to core k with taskset
#   LFDEM=path      LF_DEM binary (required)
#   ODDFLOW=path    oddflow binary used to make the configurations (default: the release build)
#   RUNS=dir        where the runs go (default $TMPDIR/lfdem-runs); CONFS=dir for the configurations
#
# CHOLMOD (Debian's libcholmod3) runs its supernodal numeric factorisation in OpenMP
# regions with a hard-coded num_threads(4), which ignores OMP_NUM_THREADS: 3 extra threads
# then spin/futex-wait and inflate CPU time by ~40 %. OMP_THREAD_LIMIT=1 keeps LF_DEM on one
# thread (checked: 1 task in /proc/PID/task), i.e. a single-core run like oddflow --threads 1.
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
LFDEM=${LFDEM:?set LFDEM to the reference code's binary}
ODDFLOW=${ODDFLOW:-$HERE/../../../target/release/oddflow}
RUNS=${RUNS:-${TMPDIR:-/tmp}/lfdem-runs}
CONFS=${CONFS:-$RUNS/configurations}

# scene -> model N strain param-file
declare -A MODEL=([smooth500]=smooth [gear500]=gear [smooth3000]=smooth [gear3000]=gear)
declare -A NPART=([smooth500]=500 [gear500]=500 [smooth3000]=3000 [gear3000]=3000)
declare -A STRAIN_OF=([smooth500]=1 [gear500]=1 [smooth3000]=0.3 [gear3000]=0.3)

scenes=("$@")
[ ${#scenes[@]} -eq 0 ] && scenes=(smooth500 gear500 smooth3000 gear3000)

conf_for() { # N -> LF_DEM configuration file (made from oddflow's packing if missing)
	local n=$1 conf=$CONFS/D2N${1}VF0.7_oddflow_seed1.dat
	if [ ! -s "$conf" ]; then
		local snapdir=$CONFS/smooth$n
		mkdir -p "$CONFS"
		if [ ! -s "$snapdir/snapshot_0000.0000.xyz" ]; then
			"$ODDFLOW" run --model smooth --flow shear --phi 0.7 --rate 1 --particles "$n" \
				--strain 0.001 --average-from 0 --step-control fastest --d-max 2e-3 \
				--out "$snapdir" --snapshots 0 > "$snapdir.log" 2>&1
		fi
		python3 "$HERE/oddflow2lfdem.py" "$snapdir/snapshot_0000.0000.xyz" "$conf" 2>/dev/null
	fi
	echo "$conf"
}

echo "scene,particles,strain,cpu_s,wall_s,cpu_s_per_strain,steps,steps_per_strain,moving_steps_per_strain,ms_per_step,eta_mean_second_half"
for sc in "${scenes[@]}"; do
	[ -n "${MODEL[$sc]:-}" ] || { echo "unknown scene $sc (smooth500 gear500 smooth3000 gear3000)" >&2; exit 2; }
	model=${MODEL[$sc]} n=${NPART[$sc]} strain=${STRAIN:-${STRAIN_OF[$sc]}}
	conf=$(conf_for "$n")
	dir=$RUNS/${sc}_strain${strain}_$(date +%Y%m%d-%H%M%S)
	mkdir -p "$dir"
	cp "$conf" "$dir/conf.dat"
	sed "s/^time_end = .*/time_end = ${strain}h;/" "$HERE/params/${model}_phi0.70.txt" > "$dir/$model.txt"
	pin=()
	[ -n "${LFDEM_CPU:-}" ] && pin=(taskset -c "$LFDEM_CPU")
	(
		cd "$dir"
		OMP_THREAD_LIMIT=1 OMP_NUM_THREADS=1 OMP_DYNAMIC=false OPENBLAS_NUM_THREADS=1 \
			/usr/bin/time -f "%U %S %e" -o time.txt "${pin[@]}" \
			"$LFDEM" -f -r 1h conf.dat "$model.txt" > stdout.log 2> stderr.log
	) || { echo "$sc: LF_DEM failed, see $dir/stderr.log" >&2; continue; }
	python3 - "$dir" "$sc" "$n" "$strain" <<'EOF'
import glob, sys
d, sc, n, strain = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
user, sysc, wall = map(float, open(f"{d}/time.txt").read().split()[-3:])
cpu = user + sysc
tfile = glob.glob(f"{d}/t_*.dat")[0]
steps = int(open(tfile).read().split("\n")[1].split()[3])
rows = [l.split() for l in open(glob.glob(f"{d}/data_*.dat")[0]) if l.strip() and not l.startswith("#")]
outputs = len(rows)                      # one stress-only step per output
done = float(rows[-1][1])                # strain reached (runs to the next 0.01 output)
eta = [float(r[3]) for r in rows if float(r[1]) >= done / 2]
print(f"{sc},{n},{done:g},{cpu:.2f},{wall:.2f},{cpu/done:.2f},{steps},{steps/done:.0f},"
      f"{(steps-outputs)/done:.0f},{1e3*cpu/steps:.2f},{sum(eta)/len(eta):.3f}")
EOF
done
