#!/usr/bin/env bash
# Imaging benchmark (issue 3 target: 512^3 filter -> threshold -> watershed -> table in <= 60 s and
# <= 6 GiB on 2 cores), grainlab on 1 and 2 threads and scikit-image, all on the same phantom in the
# same run. Wall time, CPU time (user + sys) and peak RSS come from /usr/bin/time -v; the phantom is
# built once beforehand in its own process, so it counts in no figure.
# Usage: bench/imaging/run.sh [BUILD_DIR=build] [N=512]
# Needs python3-skimage (Debian) for the comparison; without it only grainlab runs.
set -euo pipefail
BUILD=${1:-build}
N=${2:-512}
HERE=$(cd "$(dirname "$0")" && pwd)
TMP=$(mktemp -d /tmp/grainlab_bench_imaging_XXXXXX)
trap 'rm -rf "$TMP"' EXIT
RAW=$TMP/phantom.raw
[ -x /usr/bin/time ] || { echo "needs GNU time (/usr/bin/time, Debian package 'time')" >&2; exit 1; }
cmake --build "$BUILD" --target bench_imaging_pipeline -j2 >/dev/null
BIN=$BUILD/imaging/bench_imaging_pipeline
echo "== $(date -u '+%Y-%m-%d %H:%M UTC') $(hostname), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
"$BIN" generate "$N" "$RAW"

# run LABEL ENV... -- COMMAND...: prints the tool's own stage line, then wall / CPU / peak RSS
run() {
  local label=$1; shift
  local log=$TMP/$label.time
  env "$@" 2>"$log" >"$TMP/$label.out" || { cat "$TMP/$label.out" "$log" >&2; echo "$label failed" >&2; return 1; }
  cat "$TMP/$label.out"
  awk -v label="$label" -F': ' '
    /Elapsed \(wall clock\)/ { n = split($2, p, ":"); w = 0; for (i = 1; i <= n; ++i) w = w * 60 + p[i] }
    /User time/ { u = $2 } /System time/ { s = $2 } /Maximum resident set size/ { m = $2 }
    END { printf "%-22s wall %8.2f s | CPU %8.2f s (user %.2f + sys %.2f) | peak RSS %6.2f GiB\n", label, w, u + s, u, s, m / 1048576 }' "$log" \
    | tee -a "$TMP/summary"
}
run grainlab_omp1 OMP_NUM_THREADS=1 /usr/bin/time -v "$BIN" run "$N" "$RAW"
run grainlab_omp2 OMP_NUM_THREADS=2 /usr/bin/time -v "$BIN" run "$N" "$RAW"
# Debian's python3-skimage lives in the system interpreter (a pyenv python3 may shadow it)
PY=${PYTHON:-/usr/bin/python3}
if "$PY" -c "import skimage" 2>/dev/null; then
  run skimage OMP_NUM_THREADS=2 /usr/bin/time -v "$PY" "$HERE/skimage_pipeline.py" "$RAW" "$N"
else
  echo "scikit-image not installed: skipped the comparison" >&2
fi
echo "== summary (N=$N)"
cat "$TMP/summary"
