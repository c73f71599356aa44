#!/usr/bin/env bash
# 512^3 filter -> threshold -> watershed -> table benchmark, grainlab vs scikit-image on the same
# phantom (issue 3: <= 60 s, <= 6 GiB on 2 cores). Usage: bench/imaging/run.sh [BUILD_DIR] [N]
# Needs python3-skimage (apt-get install python3-skimage) for the comparison.
set -euo pipefail
BUILD=${1:-build}
N=${2:-512}
RAW=$(mktemp /tmp/grainlab_bench_imaging_XXXXXX.raw)
trap 'rm -f "$RAW"' EXIT
cmake --build "$BUILD" --target bench_imaging_pipeline -j2
OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} "$BUILD/imaging/bench_imaging_pipeline" "$N" "$RAW"
# Debian's python3-skimage lives in the system interpreter (a pyenv python3 may shadow it)
PY=${PYTHON:-/usr/bin/python3}
if "$PY" -c "import skimage" 2>/dev/null; then
  OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} "$PY" "$(dirname "$0")/skimage_pipeline.py" "$RAW" "$N"
else
  echo "scikit-image not installed: skipped the comparison" >&2
fi
