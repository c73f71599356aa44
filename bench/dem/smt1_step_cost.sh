#!/usr/bin/env bash
# Per-step cost of the SMT_1 oedometer (281-sphere agglomerates; issue 10) without running to 10 % strain:
# prepares the bundle once with smt1_281.sh (20 steps), then runs `simulate --steps S0` and `--steps S1`
# for each build given and reports (wall, CPU) per step = difference / (S1 − S0), i.e. without the
# specimen build and set-up, plus the projected 10 %-strain time (2.27e5 steps at the seed's platen speed).
# Builds are run interleaved so that their ratio is measured under the same load.
#   bench/dem/smt1_step_cost.sh THREADS BUILD_DIR [BUILD_DIR2 ...]      (env: S0=20 S1=320 REPEATS=1)
# A BUILD_DIR may also be a folder holding a copied `grainlab` binary with its libgrainlab_*.so files (not the
# first one when the bundle still has to be prepared).
set -euo pipefail
T=${1:?usage: smt1_step_cost.sh THREADS BUILD_DIR [BUILD_DIR2 ...]}; shift
S0=${S0:-20}; S1=${S1:-320}; REPEATS=${REPEATS:-1}
HERE=$(cd "$(dirname "$0")" && pwd)
W=${TMPDIR:-/tmp}/grainlab-smt1-281
bin() { if [ -x "$1/apps/grainlab" ]; then echo "$1/apps/grainlab"; else echo "$1/grainlab"; fi; }
libs() { if [ -x "$1/apps/grainlab" ]; then echo ""; else echo "$1"; fi; }
[ -f "$W/smt1/experiment.json" ] || bash "$HERE/smt1_281.sh" "$1" 1 100 0.5 0.10 20 >/dev/null  # needs $1/apps/grainlab
one() {  # build steps -> "wall user"
  local b=$1 s=$2 out
  rm -rf "$W/cost"
  out=$( { LD_LIBRARY_PATH=$(libs "$b") /usr/bin/time -f "TIME %U" "$(bin "$b")" -q simulate --from-experiment "$W/smt1" \
          --model "$W/model.toml" --out "$W/cost" --threads "$T" --no-vtk --no-hdf5 --steps "$s"; } 2>&1 | grep TIME)
  python3 -c "import json;print(json.load(open('$W/cost/summary.json'))['wall_seconds'], '${out#TIME }')"
}
echo "| build | threads | wall per step (ms) | CPU per step (ms) | projected 10 % strain, 1 core CPU (min) | load |"
echo "|---|---|---|---|---|---|"
for r in $(seq "$REPEATS"); do
  for b in "$@"; do
    read -r w0 u0 < <(one "$b" "$S0"); read -r w1 u1 < <(one "$b" "$S1")
    awk -v b="$b" -v T="$T" -v w0="$w0" -v w1="$w1" -v u0="$u0" -v u1="$u1" -v n=$((S1 - S0)) -v l="$(cut -d' ' -f1 /proc/loadavg)" \
      'BEGIN {printf "| %s | %d | %.1f | %.1f | %.0f | %s |\n", b, T, 1e3*(w1-w0)/n, 1e3*(u1-u0)/n, 2.27e5*(u1-u0)/n/60, l}'
  done
done
