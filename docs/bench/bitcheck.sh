#!/usr/bin/env bash
# The bit check of a refactor: runs a fixed list of small scenes that between them reach
# every model, both flows, every integrator, event mode, relaxation, step control and
# engagement rule, a mirrored start, a reversed rate, two threads, an automatic length and
# the experiment switches, and prints one line per scene: its name and the SHA-256 of its
# `run --json` summary (wall time removed) and of every file its output folder holds
# (summary.json likewise without the wall time and the build; run.json and checkpoint.json
# left out).
# Two builds keep every bit when their outputs are identical:
#
#   docs/bench/bitcheck.sh target/release/oddflow > after.txt
#   diff docs/bench/bitcheck.txt after.txt
#
# docs/bench/bitcheck.txt is the list of the build before the last refactor. A change that
# only adds fields to the summary is checked with STRIP set to a jq filter that removes
# them (applied to `run --json` and summary.json alike), e.g.
# STRIP='del(.stress_by_source, .mean_spin)', and one that adds files with SKIP_FILES set to
# their names. Pass
# FEATURES=1 to include the scene of the check that builds with `--features experiments`
# compile (`cargo build --release --features experiments`).
set -euo pipefail
bin=${1:-target/release/oddflow}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Every scene runs with these unless it names its own.
defaults=(--phi 0.65 --rate 1 --particles 100 --strain 2 --seed 3)
scenes=(
  "smooth-shear|--model smooth --flow shear"
  "smooth-ext|--model smooth --flow extension"
  "gear-shear|--model gear --flow shear"
  "gear-ext|--model gear --flow extension"
  "coulomb-shear|--model coulomb --mu 1 --flow shear"
  "coulomb-ext|--model coulomb --mu 0.3 --flow extension"
  "r1-shear|--model ratchet-cw --flow shear"
  "r1-ext|--model ratchet-cw --flow extension"
  "r2-shear|--model ratchet-ccw --flow shear"
  "r2-ext|--model ratchet-ccw --flow extension"
  "r1-shear-neg|--model ratchet-cw --flow shear --rate -1"
  "r2-shear-mirror|--model ratchet-ccw --flow shear --init-mirror"
  "r1-ext-mirror|--model ratchet-cw --flow extension --init-mirror --rate -1"
  "r1-lagged|--model ratchet-cw --flow shear --events lagged --step-control fastest --relaxation linear"
  "r1-consistent|--model ratchet-cw --flow shear --events consistent --relaxation linear"
  "r1-linear|--model ratchet-ccw --flow extension --relaxation linear"
  "r1-fastest|--model ratchet-cw --flow shear --step-control fastest"
  "r1-pair-rms|--model ratchet-cw --flow shear --step-control pair-rms --d-max 1e-3"
  "r1-error|--model ratchet-cw --flow shear --step-control error --tolerance 2e-5"
  "smooth-pair-rms|--model smooth --flow shear --step-control pair-rms"
  "smooth-stress-tol|--model smooth --flow extension --tolerance 3e-3"
  "r1-euler|--model ratchet-cw --flow shear --integrator euler --step-control fastest"
  "r1-midpoint|--model ratchet-cw --flow shear --integrator midpoint"
  "r1-isprings|--model ratchet-cw --flow shear --integrator implicit-springs"
  "r1-icontacts|--model ratchet-cw --flow shear --integrator implicit-contacts"
  "gear-midpoint|--model gear --flow extension --integrator midpoint"
  "r1-slip|--model ratchet-cw --flow shear --rule slip"
  "r1-one-way|--model ratchet-cw --flow shear --rule one-way"
  "r2-centre-hold|--model ratchet-ccw --flow extension --rule centre-hold"
  "r1-mu|--model ratchet-cw --flow shear --mu-lock 2 --mu-free 0.3"
  "r2-stiff|--model ratchet-ccw --flow extension --kn 1e4 --kt 5e3"
  "gear-dashpot|--model gear --flow shear --tau-n 0 --delta 1e-2"
  "smooth-from|--model smooth --flow shear --average-from 1 --sample-every 0.02"
  "r1-dense-2threads|--model ratchet-cw --flow shear --phi 0.76 --particles 300 --strain 0.6 --threads 2"
  "r1-euler-dense|--model ratchet-cw --flow shear --phi 0.76 --particles 500 --strain 0.3 --integrator euler --events consistent --step-control fastest"
  "smooth-auto|--model smooth --flow shear --phi 0.5 --strain auto --target-se 0.05 --max-strain 8"
)
if [[ ${FEATURES:-0} == 1 ]]; then
  for s in refine-always; do
    scenes+=("switch-$s|--model ratchet-cw --flow shear --bench-switch $s")
  done
fi

for entry in "${scenes[@]}"; do
  name=${entry%%|*}
  read -r -a args <<<"${entry#*|}"
  for ((k = 0; k < ${#defaults[@]}; k += 2)); do
    [[ " ${args[*]} " == *" ${defaults[k]} "* ]] || args+=("${defaults[k]}" "${defaults[k + 1]}")
  done
  out=$work/$name
  "$bin" run "${args[@]}" --out "$out" --json 2>/dev/null |
    tail -n 1 | jq -cS "del(.wall_seconds)${STRIP:+ | $STRIP}" >"$work/$name.json"
  # summary.json names the build too
  jq -cS "del(.wall_seconds, .build)${STRIP:+ | $STRIP}" "$out/summary.json" >"$out/summary.json.tmp"
  mv "$out/summary.json.tmp" "$out/summary.json"
  # run.json names the build (which differs between the two builds compared) and
  # checkpoint.json is the state a resume starts from; the series, summary and snapshots
  # hash what the run computed
  # SKIP_FILES: names of files a change adds, left out when comparing with a list made
  # before them
  # (and the contact lists' column sidecar, a fixed text added after the list was made)
  skip=(! -name run.json ! -name checkpoint.json ! -name snapshot_contacts.columns.csv)
  for f in ${SKIP_FILES:-}; do skip+=(! -name "$f"); done
  files=$(cd "$out" && find . -type f "${skip[@]}" |
    LC_ALL=C sort | xargs sha256sum | sha256sum | cut -c1-16)
  json=$(sha256sum "$work/$name.json" | cut -c1-16)
  printf '%-20s json %s files %s\n' "$name" "$json" "$files"
done
