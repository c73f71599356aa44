#!/bin/sh
# Seed ch. 8: fragment pattern of crushed hcp vs cubic agglomerates (Table 8.1 bonds), sphere-shaped
# grains of diameter D (default 0.3 mm: the seed's sub-sphere sizes at a smaller grain keep it short).
# usage: bench/dem-seed/fragments.sh BUILD_DIR [N] [HCP_R] [CUBIC_R] [D]
set -e
B=${1:-build}; N=${2:-3}; HR=${3:-0.024e-3}; CR=${4:-0.01e-3}; DD=${5:-0.3e-3}
G="$B/apps/grainlab"; D=$(dirname "$0")
W=${TMPDIR:-/tmp}/grainlab-dem-fragments; rm -rf "$W"; mkdir -p "$W"
"$G" -q weibull --crush "$N" --model "$D/table8_1.toml" --packing hcp --sub-radius "$HR" --d-min "$DD" --d-max "$DD" --out "$W/hcp"
"$G" -q weibull --crush "$N" --model "$D/table8_1.toml" --packing cubic --sub-radius "$CR" --d-min "$DD" --d-max "$DD" --out "$W/cubic"
python3 "$D/summarise_fragments.py" "$W/hcp/strengths.csv" "$W/cubic/strengths.csv"
