#!/bin/bash
# Runs time_lfdem.sh and same_machine.sh against a stub LF_DEM (and, for same_machine.sh, a
# stub oddflow) in a temporary directory, and checks their CSV output and that they fail
# loudly: a failing LF_DEM run, missing LF_DEM output, a missing LFDEM or ODDFLOW binary and
# an unknown scene must each give a non-zero exit status and a message.
# Needs bash, coreutils and python3; takes a few seconds. Prints "lfdem scripts: ok".
#
# The stub LF_DEM takes the command line time_lfdem.sh gives it (-f -r 1h conf.dat
# MODEL.txt), reads "time_end = Xh;" from MODEL.txt and writes t_stub.dat (line 2, field 4:
# 20 moving steps per 0.01 strain plus one per output) and data_stub.dat (one row per 0.01
# strain from 0 to X: time, strain, shear rate, viscosity 25).
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
TL=$HERE/time_lfdem.sh
SM=$HERE/same_machine.sh
HEADER=scene,particles,strain,cpu_s,wall_s,cpu_s_per_strain,steps,steps_per_strain,moving_steps_per_strain,ms_per_step,eta_mean_second_half
unset STRAIN LFDEM_CPU LFDEM ODDFLOW RUNS CONFS CPU GNU_TIME

failures=0
fail() { echo "check_scripts.sh: FAIL: $*" >&2; failures=$((failures + 1)); }
die() { echo "check_scripts.sh: $*" >&2; exit 1; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/lfdem-check.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# the interpreter python3 stands for, called directly: a version manager's shim in front of
# it costs a quarter of a second a call, and the scripts make some fifty calls here
mkdir -p "$tmp/py"
py=$(python3 -c 'import sys; print(sys.executable)') || die "python3 is needed"
[ -x "$py" ] && ln -s "$py" "$tmp/py/python3" && PATH=$tmp/py:$PATH

# run NAME COMMAND...: stdout to $tmp/NAME.out, stderr to $tmp/NAME.err, exit status in $rc
run() {
	local name=$1
	shift
	rc=0
	timeout 120 "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
}
# indent FILE: FILE, indented, on stderr (for a failure message)
indent() { local l; while IFS= read -r l || [ -n "$l" ]; do printf '    %s\n' "$l"; done < "$1" >&2; }
# show NAME: the stderr of run NAME
show() { indent "$tmp/$1.err"; }
# has NAME TEXT: the stderr of run NAME contains TEXT
has() { local text; text=$(< "$tmp/$1.err"); [[ $text == *"$2"* ]]; }
# count FILE PREFIX: the number of lines of FILE that start with PREFIX, in $n
count() { local l; n=0; while IFS= read -r l; do [[ $l == "$2"* ]] && n=$((n + 1)); done < "$1"; return 0; }

# --- stubs -------------------------------------------------------------------------------
mkdir -p "$tmp/bin"
cat > "$tmp/bin/hundredths.sh" << 'EOF'
# hundredths X: X (a decimal with at most two decimals) times 100, in $h
hundredths() {
	[[ $1 =~ ^([0-9]+)(\.([0-9]{1,2}))?$ ]] || { echo "stub: not a strain: $1" >&2; exit 65; }
	local frac=${BASH_REMATCH[3]}00
	h=$((10#${BASH_REMATCH[1]} * 100 + 10#${frac:0:2}))
}
EOF
cat > "$tmp/bin/LF_DEM" << EOF
#!/bin/bash
# stub LF_DEM: LF_DEM -f -r 1h CONF PARAMS
set -eu
. "$tmp/bin/hundredths.sh"
EOF
cat >> "$tmp/bin/LF_DEM" << 'EOF'
if [ $# -ne 5 ] || [ "$1" != -f ] || [ "$2" != -r ] || [ "$3" != 1h ] || [ ! -s "$4" ] || [ ! -s "$5" ]; then
	echo "stub LF_DEM: unexpected command line: $*" >&2
	exit 64
fi
te=
while IFS= read -r line; do
	[[ $line =~ ^time_end\ =\ ([0-9.]+)h\; ]] && te=${BASH_REMATCH[1]}
done < "$5"
[ -n "$te" ] || { echo "stub LF_DEM: no time_end in $5" >&2; exit 65; }
hundredths "$te"
k=$h
echo "stub LF_DEM: $4 $5 to strain $te"
printf '# time total_num_timesteps\n%s 0 0 %d 0\n' "$te" $((20 * k + k + 1)) > t_stub.dat
{
	echo "# 1: time 2: strain 3: shear rate 4: viscosity"
	for ((i = 0; i <= k; i++)); do
		printf -v s '%d.%02d' $((i / 100)) $((i % 100))
		echo "$s $s 1 25"
	done
} > data_stub.dat
EOF
printf '#!/bin/bash\necho "stub LF_DEM: failing on purpose" >&2\nexit 1\n' > "$tmp/bin/LF_DEM_fails"
# fails for the gear-like model only
printf '#!/bin/bash\n[ "$5" = gear.txt ] && { echo "stub LF_DEM: no gears" >&2; exit 3; }\nexec %q "$@"\n' \
	"$tmp/bin/LF_DEM" > "$tmp/bin/LF_DEM_no_gear"
printf '#!/bin/bash\necho "stub LF_DEM: writing nothing"\n' > "$tmp/bin/LF_DEM_silent"
cat > "$tmp/bin/oddflow" << EOF
#!/bin/bash
# stub oddflow: --version, and run ... --strain B --time-from A --json: 100 steps and 0.1 s
# per strain over [A, B]
set -eu
. "$tmp/bin/hundredths.sh"
EOF
cat >> "$tmp/bin/oddflow" << 'EOF'
[ "${1:-}" = --version ] && { echo "oddflow 0.0.0 (stub)"; exit 0; }
[ "${1:-}" = run ] || { echo "stub oddflow: expected run or --version" >&2; exit 64; }
shift
strain= from= json=
while [ $# -gt 0 ]; do
	case $1 in
	--strain) strain=$2; shift 2 ;;
	--time-from) from=$2; shift 2 ;;
	--json) json=1; shift ;;
	*) shift ;;
	esac
done
[ -n "$strain" ] && [ -n "$from" ] && [ -n "$json" ] || { echo "stub oddflow: need --strain, --time-from, --json" >&2; exit 64; }
hundredths "$strain"; b=$h
hundredths "$from"; a=$h
echo "stub oddflow running"
printf '{"profile": {"window_cpu_seconds": %d.%03d, "window_steps": %d}}\n' $(((b - a) / 1000)) $(((b - a) % 1000)) $((b - a))
EOF
chmod +x "$tmp/bin/"*
# GNU time is not part of coreutils: without it, a stand-in that writes zero CPU times
if [ -x /usr/bin/time ]; then
	export GNU_TIME=/usr/bin/time
else
	printf '#!/bin/bash\n[ "$1" = -f ] && [ "$3" = -o ] || exit 64\nout=$4\nshift 4\nrc=0\n"$@" || rc=$?\necho "0.00 0.00 0.00" > "$out"\nexit $rc\n' > "$tmp/bin/time"
	chmod +x "$tmp/bin/time"
	export GNU_TIME=$tmp/bin/time
fi
# the configurations, so that time_lfdem.sh does not need oddflow
mkdir -p "$tmp/confs"
for n in 500 3000; do
	printf '# stub configuration\n0 0 0 1\n' > "$tmp/confs/D2N${n}VF0.7_oddflow_seed1.dat"
done
good=$tmp/bin/LF_DEM

# --- syntax ------------------------------------------------------------------------------
for s in "$TL" "$SM"; do
	bash -n "$s" 2> "$tmp/syntax.err" || { fail "bash -n $s"; cat "$tmp/syntax.err" >&2; }
done

# --- one scene, short strain -------------------------------------------------------------
run one env LFDEM="$good" CONFS="$tmp/confs" RUNS="$tmp/runs-one" STRAIN=0.05 "$TL" smooth500
mapfile -t lines < "$tmp/one.out"
data=${lines[1]:-}
commas=${data//[^,]/}
if [ "$rc" -ne 0 ]; then
	fail "time_lfdem.sh smooth500 against the stub LF_DEM: exit status $rc"
	show one
elif [ "${#lines[@]}" -ne 2 ] || [ "${lines[0]}" != "$HEADER" ]; then
	fail "time_lfdem.sh smooth500: expected the header and one line, got ${#lines[@]} lines:"
	indent "$tmp/one.out"
	show one
elif [[ $data != smooth500,500,* ]] || [ "${#commas}" -ne 10 ]; then
	fail "time_lfdem.sh smooth500: expected smooth500,500,... with 11 fields, got [$data]"
else
	IFS=, read -r -a f <<< "$data"
	# strain 0.05 reached, 5 * 20 + 6 steps, 6 outputs, viscosity 25
	[ "${f[2]}" = 0.05 ] && [ "${f[6]}" = 106 ] && [ "${f[7]}" = 2120 ] && [ "${f[8]}" = 2000 ] &&
		[ "${f[10]}" = 25.000 ] || fail "time_lfdem.sh smooth500: wrong values in [$data]"
fi

# --- failing LF_DEM runs -----------------------------------------------------------------
run fails env LFDEM="$tmp/bin/LF_DEM_fails" CONFS="$tmp/confs" RUNS="$tmp/runs-fails" STRAIN=0.05 "$TL" smooth500
if [ "$rc" -eq 0 ]; then
	fail "time_lfdem.sh exits 0 although LF_DEM failed"
elif ! has fails smooth500; then
	fail "time_lfdem.sh: no message naming the failed scene smooth500"
	show fails
fi
run nogear env LFDEM="$tmp/bin/LF_DEM_no_gear" CONFS="$tmp/confs" RUNS="$tmp/runs-nogear" STRAIN=0.05 "$TL" gear500 smooth500
if [ "$rc" -eq 0 ]; then
	fail "time_lfdem.sh gear500 smooth500 exits 0 although LF_DEM failed for gear500"
elif ! has nogear gear500; then
	fail "time_lfdem.sh: no message naming the failed scene gear500"
	show nogear
elif count "$tmp/nogear.out" smooth500,500,0.05, && [ "$n" -ne 1 ] || { count "$tmp/nogear.out" gear500 && [ "$n" -ne 0 ]; }; then
	fail "time_lfdem.sh gear500 smooth500: expected the smooth500 line only after gear500 failed"
	indent "$tmp/nogear.out"
fi
run silent env LFDEM="$tmp/bin/LF_DEM_silent" CONFS="$tmp/confs" RUNS="$tmp/runs-silent" STRAIN=0.05 "$TL" smooth500
if [ "$rc" -eq 0 ]; then
	fail "time_lfdem.sh exits 0 although LF_DEM wrote no t_*.dat and data_*.dat"
elif ! has silent 't_*.dat'; then
	fail "time_lfdem.sh: no message naming the missing t_*.dat"
	show silent
fi

# --- missing binaries --------------------------------------------------------------------
run nolfdem env LFDEM="$tmp/no/such/LF_DEM" CONFS="$tmp/confs" RUNS="$tmp/runs-nolfdem" STRAIN=0.05 "$TL" smooth500
if [ "$rc" -eq 0 ] || ! has nolfdem LFDEM; then
	fail "time_lfdem.sh with a nonexistent LFDEM: exit status $rc, expected non-zero and a message naming LFDEM"
	show nolfdem
fi
run unset env CONFS="$tmp/confs" RUNS="$tmp/runs-unset" STRAIN=0.05 "$TL" smooth500
if [ "$rc" -eq 0 ] || ! has unset LFDEM; then
	fail "time_lfdem.sh without LFDEM: exit status $rc, expected non-zero and a message naming LFDEM"
	show unset
fi
run noodd env LFDEM="$good" ODDFLOW="$tmp/no/such/oddflow" CONFS="$tmp/empty-confs" RUNS="$tmp/runs-noodd" STRAIN=0.05 "$TL" smooth500
if [ "$rc" -eq 0 ] || ! has noodd ODDFLOW; then
	fail "time_lfdem.sh without a configuration and a nonexistent ODDFLOW: exit status $rc, expected non-zero and a message naming ODDFLOW"
	show noodd
fi

# --- unknown scene -----------------------------------------------------------------------
run unknown env LFDEM="$good" CONFS="$tmp/confs" RUNS="$tmp/runs-unknown" STRAIN=0.05 "$TL" smooth501
if [ "$rc" -eq 0 ] || ! has unknown smooth501; then
	fail "time_lfdem.sh smooth501: exit status $rc, expected non-zero and a message naming the scene"
	show unknown
fi

# --- same_machine.sh, every scene, against both stubs ------------------------------------
cpu=0 # the first core this process may run on
while read -r key value; do
	[ "$key" = Cpus_allowed_list: ] && cpu=${value%%[-,]*}
done < /proc/self/status
command -v taskset > /dev/null || die "same_machine.sh needs taskset (util-linux)"
run same env LFDEM="$good" ODDFLOW="$tmp/bin/oddflow" CPU="$cpu" CONFS="$tmp/confs" RUNS="$tmp/runs-same" "$SM"
if [ "$rc" -ne 0 ]; then
	fail "same_machine.sh against the stubs: exit status $rc"
	show same
else
	mapfile -t lines < "$tmp/same.out"
	bad=$(for l in "${lines[@]:2}"; do c=${l//[^,]/}; [ "${#c}" -eq 8 ] || echo "[$l]"; done)
	if [ "${#lines[@]}" -ne 26 ] || [[ ${lines[0]} != "# LD_LIBRARY_PATH="*"oddflow 0.0.0 (stub)" ]] ||
		[ "${lines[1]}" != scene,code,setting,from,to,cpu_s,steps,cpu_s_per_strain,steps_per_strain ] || [ -n "$bad" ]; then
		fail "same_machine.sh: expected 2 header lines and 24 lines of 9 fields, got ${#lines[@]} lines:"
		indent "$tmp/same.out"
	else
		# steps: LF_DEM 21 per 0.01 strain plus one, oddflow 100 per strain
		for want in 'gear500,LF_DEM,euler d_max 2e-3,0,1,*,2101,*,2101' \
			'gear500,LF_DEM,euler d_max 2e-3,1,2,*,2100,*,2100' \
			'smooth3000,LF_DEM,euler d_max 2e-3,0.3,0.6,*,630,*,2100' \
			'smooth500,oddflow,default,1,2,0.100,100,0.100,100' \
			'gear3000,oddflow,fastest-euler,0,0.3,0.030,30,0.100,100'; do
			found=
			for l in "${lines[@]}"; do
				[[ $l == $want ]] && found=1
			done
			[ -n "$found" ] || fail "same_machine.sh: no line like [$want]"
		done
	fi
fi
run samebad env LFDEM="$tmp/bin/LF_DEM_no_gear" ODDFLOW="$tmp/bin/oddflow" CPU="$cpu" CONFS="$tmp/confs" RUNS="$tmp/runs-samebad" "$SM"
if [ "$rc" -eq 0 ] || ! has samebad gear500; then
	fail "same_machine.sh with LF_DEM failing for gear500: exit status $rc, expected non-zero and a message naming gear500"
	show samebad
fi
run samenodd env LFDEM="$good" ODDFLOW="$tmp/no/such/oddflow" CPU="$cpu" CONFS="$tmp/confs" RUNS="$tmp/runs-samenodd" "$SM"
if [ "$rc" -eq 0 ] || ! has samenodd ODDFLOW; then
	fail "same_machine.sh with a nonexistent ODDFLOW: exit status $rc, expected non-zero and a message naming ODDFLOW"
	show samenodd
fi

[ "$failures" -eq 0 ] || die "$failures check(s) failed"
echo "lfdem scripts: ok"
