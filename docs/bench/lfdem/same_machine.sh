#!/bin/bash
# The reference code (LF_DEM) and oddflow on the same machine, the same packing and the same
# strain windows: simple shear, phi = 0.70, seed 1, smooth and gear-like particles at
# N = 500 and 3000. LF_DEM runs explicit Euler at disp_max = 2e-3 (its parameter files in
# params/); oddflow runs its default and the same setting (--step-control fastest
# --d-max 2e-3 --integrator euler). All runs on one core (taskset -c $CPU).
#
# LF_DEM cannot time a window of its own run, so a window [a, b] is the difference of two
# runs from the same packing, to a and to b (the runs are deterministic). Windows: the
# start (0-1 at N = 500, 0-0.3 at 3000) and a later one (1-2 at N = 500, 0.3-0.6 at 3000).
#
# Usage: LFDEM=/path/to/LF_DEM same_machine.sh > same_machine.csv
#   ODDFLOW=path   oddflow binary (default: the release build of this checkout)
#   CPU=k          the core (default 0)
# A single-threaded BLAS for the reference code (e.g. LD_LIBRARY_PATH pointing at
# OpenBLAS's serial build) is the caller's choice; the header line records LD_LIBRARY_PATH.
# RUNS, CONFS and GNU_TIME are passed on to time_lfdem.sh. Any failed run stops the script
# with a message naming the scene and a non-zero exit status.
set -euo pipefail
shopt -s inherit_errexit

die() { echo "same_machine.sh: $*" >&2; exit 1; }
is_exe() { # a bare name is looked up in PATH
	[[ $1 != */* ]] && type -P -- "$1" > /dev/null && return 0
	[ -f "$1" ] && [ -x "$1" ]
}

HERE=$(cd "$(dirname "$0")" && pwd)
ODDFLOW=${ODDFLOW:-$HERE/../../../target/release/oddflow}
CPU=${CPU:-0}
LFDEM=${LFDEM:?set LFDEM to the path of the LF_DEM binary}
is_exe "$LFDEM" || die "LFDEM=$LFDEM is not an executable file"
is_exe "$ODDFLOW" || die "ODDFLOW=$ODDFLOW is not an executable file"
export LFDEM LFDEM_CPU=$CPU ODDFLOW

lfdem() { # scene strain -> cpu_s,steps
	STRAIN=$2 "$HERE/time_lfdem.sh" "$1" | tail -n 1 | awk -F, '{print $4","$7}'
}
oddflow() { # model N strain from setting -> cpu_s,steps of the window [from, strain]
	local extra=()
	[ "$5" = fastest-euler ] && extra=(--step-control fastest --d-max 2e-3 --integrator euler)
	LD_LIBRARY_PATH= taskset -c "$CPU" "$ODDFLOW" run --model "$1" --flow shear --phi 0.7 --rate 1 \
		--particles "$2" --strain "$3" --average-from 0 --profile --time-from "$4" --json "${extra[@]}" 2>/dev/null |
		tail -n 1 | python3 -c 'import json, sys; p = json.loads(sys.stdin.read())["profile"]; print("%.3f,%d" % (p["window_cpu_seconds"], p["window_steps"]))'
}
two_numbers() { # what value: dies unless value is cpu_s,steps
	[[ $2 =~ ^[0-9]+(\.[0-9]+)?,[0-9]+$ ]] || die "$1: expected cpu_s,steps, got [$2]"
}

version=$("$ODDFLOW" --version) || die "$ODDFLOW --version failed"
echo "# LD_LIBRARY_PATH=${LD_LIBRARY_PATH:-} $version"
echo "scene,code,setting,from,to,cpu_s,steps,cpu_s_per_strain,steps_per_strain"
for sc in "smooth 500 1 2" "gear 500 1 2" "smooth 3000 0.3 0.6" "gear 3000 0.3 0.6"; do
	set -- $sc
	model=$1 n=$2 a=$3 b=$4 scene=$1$2
	la=$(lfdem "$scene" "$a") || die "$scene: time_lfdem.sh to strain $a failed"
	two_numbers "$scene: LF_DEM to strain $a" "$la"
	lb=$(lfdem "$scene" "$b") || die "$scene: time_lfdem.sh to strain $b failed"
	two_numbers "$scene: LF_DEM to strain $b" "$lb"
	IFS=, read -r ca sa <<< "$la"
	IFS=, read -r cb sb <<< "$lb"
	python3 -c "
a, b, ca, cb, sa, sb = $a, $b, $ca, $cb, $sa, $sb
print('$scene,LF_DEM,euler d_max 2e-3,0,%g,%.2f,%d,%.3f,%.0f' % (a, ca, sa, ca / a, sa / a))
print('$scene,LF_DEM,euler d_max 2e-3,%g,%g,%.2f,%d,%.3f,%.0f' % (a, b, cb - ca, sb - sa, (cb - ca) / (b - a), (sb - sa) / (b - a)))"
	for setting in default fastest-euler; do
		for window in "0 $a" "$a $b"; do
			set -- $window
			out=$(oddflow "$model" "$n" "$2" "$1" "$setting") ||
				die "$scene: oddflow $setting over $1-$2 failed (rerun its command without 2>/dev/null to see why)"
			two_numbers "$scene: oddflow $setting over $1-$2" "$out"
			IFS=, read -r c s <<< "$out"
			python3 -c "print('$scene,oddflow,$setting,$1,$2,$c,$s,%.3f,%.0f' % ($c / ($2 - $1), $s / ($2 - $1)))"
		done
	done
done
