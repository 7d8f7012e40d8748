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
#   GNU_TIME=path   GNU time (default /usr/bin/time, Debian package time)
# Exits non-zero if any scene fails (its CSV line is then missing; stderr names it), after
# running the others.
#
# CHOLMOD (Debian's libcholmod3) runs its supernodal numeric factorisation in OpenMP
# regions with a hard-coded num_threads(4), which ignores OMP_NUM_THREADS: 3 extra threads
# then spin/futex-wait and inflate CPU time by ~40 %. OMP_THREAD_LIMIT=1 keeps LF_DEM on one
# thread (checked: 1 task in /proc/PID/task), i.e. a single-core run like oddflow --threads 1.
set -euo pipefail
shopt -s inherit_errexit

die() { echo "time_lfdem.sh: $*" >&2; exit 1; }
# exe VAR VALUE -> the absolute path of the executable file VALUE (a bare name is looked up
# in PATH); dies naming VAR if there is none
exe() {
	local path=$2
	[[ $path == */* ]] || path=$(type -P -- "$path") || path=$2
	[[ $path == /* ]] || path=$PWD/$path
	[ -f "$path" ] && [ -x "$path" ] || die "$1=$2 is not an executable file"
	echo "$path"
}

HERE=$(cd "$(dirname "$0")" && pwd)
LFDEM=${LFDEM:?set LFDEM to the path of the LF_DEM binary}
LFDEM=$(exe LFDEM "$LFDEM")
ODDFLOW=${ODDFLOW:-$HERE/../../../target/release/oddflow}
GNU_TIME=$(exe GNU_TIME "${GNU_TIME:-/usr/bin/time}")
RUNS=${RUNS:-${TMPDIR:-/tmp}/lfdem-runs}
CONFS=${CONFS:-$RUNS/configurations}

# scene -> model N strain param-file
declare -A MODEL=([smooth500]=smooth [gear500]=gear [smooth3000]=smooth [gear3000]=gear)
declare -A NPART=([smooth500]=500 [gear500]=500 [smooth3000]=3000 [gear3000]=3000)
declare -A STRAIN_OF=([smooth500]=1 [gear500]=1 [smooth3000]=0.3 [gear3000]=0.3)

scenes=("$@")
[ ${#scenes[@]} -eq 0 ] && scenes=(smooth500 gear500 smooth3000 gear3000)
for sc in "${scenes[@]}"; do
	[ -n "${MODEL[$sc]:-}" ] || { echo "time_lfdem.sh: unknown scene $sc (smooth500 gear500 smooth3000 gear3000)" >&2; exit 2; }
done

conf_for() { # N -> LF_DEM configuration file (made from the oddflow packing if missing)
	local n=$1 conf=$CONFS/D2N${1}VF0.7_oddflow_seed1.dat
	if [ ! -s "$conf" ]; then
		local snapdir=$CONFS/smooth$n
		mkdir -p "$CONFS"
		if [ ! -s "$snapdir/snapshot_0000.0000.xyz" ]; then
			local oddflow
			oddflow=$(exe ODDFLOW "$ODDFLOW") || die "ODDFLOW is needed to make $conf"
			"$oddflow" run --model smooth --flow shear --phi 0.7 --rate 1 --particles "$n" \
				--strain 0.001 --average-from 0 --step-control fastest --d-max 2e-3 \
				--out "$snapdir" --snapshots 0 > "$snapdir.log" 2>&1 ||
				die "oddflow failed making the N = $n packing, see $snapdir.log"
			[ -s "$snapdir/snapshot_0000.0000.xyz" ] ||
				die "oddflow wrote no $snapdir/snapshot_0000.0000.xyz, see $snapdir.log"
		fi
		python3 "$HERE/oddflow2lfdem.py" "$snapdir/snapshot_0000.0000.xyz" "$conf" 2> "$snapdir.convert.log" ||
			die "oddflow2lfdem.py failed making $conf, see $snapdir.convert.log"
	fi
	echo "$conf"
}

failed=()
echo "scene,particles,strain,cpu_s,wall_s,cpu_s_per_strain,steps,steps_per_strain,moving_steps_per_strain,ms_per_step,eta_mean_second_half"
for sc in "${scenes[@]}"; do
	model=${MODEL[$sc]} n=${NPART[$sc]} strain=${STRAIN:-${STRAIN_OF[$sc]}}
	conf=$(conf_for "$n")
	dir=$RUNS/${sc}_strain${strain}_$(date +%Y%m%d-%H%M%S)
	mkdir -p "$dir"
	cp "$conf" "$dir/conf.dat"
	sed "s/^time_end = .*/time_end = ${strain}h;/" "$HERE/params/${model}_phi0.70.txt" > "$dir/$model.txt"
	pin=()
	[ -n "${LFDEM_CPU:-}" ] && pin=(taskset -c "$LFDEM_CPU")
	rc=0
	(
		cd "$dir" &&
		OMP_THREAD_LIMIT=1 OMP_NUM_THREADS=1 OMP_DYNAMIC=false OPENBLAS_NUM_THREADS=1 \
			"$GNU_TIME" -f "%U %S %e" -o time.txt "${pin[@]}" \
			"$LFDEM" -f -r 1h conf.dat "$model.txt" > stdout.log 2> stderr.log
	) || rc=$?
	if [ $rc -ne 0 ]; then
		echo "time_lfdem.sh: $sc: LF_DEM failed (exit status $rc), see $dir/stderr.log" >&2
		failed+=("$sc")
		continue
	fi
	python3 - "$dir" "$sc" "$n" "$strain" <<'EOF' || failed+=("$sc")
import glob, sys
d, sc, n, strain = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])

def die(msg):
    sys.exit(f"time_lfdem.sh: {sc}: {msg} (run directory {d})")

def one(pattern):                        # the one LF_DEM output file matching pattern
    files = glob.glob(f"{d}/{pattern}")
    if len(files) != 1:
        die(f"expected one {pattern} from LF_DEM, found {len(files)}")
    return files[0]

try:
    user, sysc, wall = map(float, open(f"{d}/time.txt").read().split()[-3:])
except (OSError, ValueError) as e:
    die(f"no CPU times in time.txt ({e})")
cpu = user + sysc
tfile = one("t_*.dat")
try:
    steps = int(open(tfile).read().split("\n")[1].split()[3])
except (IndexError, ValueError):
    die(f"{tfile}: no step count (4th field of line 2)")
dfile = one("data_*.dat")
rows = [l.split() for l in open(dfile) if l.strip() and not l.startswith("#")]
if not rows:
    die(f"{dfile}: no data rows")
try:
    outputs = len(rows)                  # one stress-only step per output
    done = float(rows[-1][1])            # strain reached (runs to the next 0.01 output)
    eta = [float(r[3]) for r in rows if float(r[1]) >= done / 2]
except (IndexError, ValueError):
    die(f"{dfile}: a data row without strain (column 2) and viscosity (column 4)")
if done <= 0 or steps <= 0:
    die(f"no progress: strain {done:g}, {steps} steps")
print(f"{sc},{n},{done:g},{cpu:.2f},{wall:.2f},{cpu/done:.2f},{steps},{steps/done:.0f},"
      f"{(steps-outputs)/done:.0f},{1e3*cpu/steps:.2f},{sum(eta)/len(eta):.3f}")
EOF
done
if [ ${#failed[@]} -gt 0 ]; then
	echo "time_lfdem.sh: ${#failed[@]} of ${#scenes[@]} scenes failed, no CSV line for: ${failed[*]}" >&2
	exit 1
fi
