#!/usr/bin/env bash
# Full diagnose benchmark: make the concealed cases (grainlab DEM + YADE), diagnose each, score vs truth,
# write the '## diagnose (issue 7)' section of bench/RESULTS.md.
# usage: bench/diagnose/run.sh BUILD_DIR [WORK_DIR] [column|dem]
set -euo pipefail
BUILD=$(realpath "${1:?BUILD_DIR}")
WORK=${2:-/tmp/grainlab_diagnose_bench}
FWD=${3:-column}
HERE=$(cd "$(dirname "$0")" && pwd)
command -v yade >/dev/null || echo "run.sh: yade not found (apt-get install yade): YADE cases will fail and be skipped" >&2
python3 "$HERE/make_cases.py" --grainlab "$BUILD/apps/grainlab" --out "$WORK/cases"
# unload–reload loop cases (Hertz + linear control on the same path; session 5), same folder, own ids
python3 "$HERE/make_cases.py" --grainlab "$BUILD/apps/grainlab" --out "$WORK/cases" --select loop
python3 "$HERE/run_bench.py" --grainlab "$BUILD/apps/grainlab" --cases "$WORK/cases" --out "$WORK/out_$FWD" --forward "$FWD"
echo "tables in $WORK/out_$FWD/bench.md (copy into bench/RESULTS.md's diagnose section with the context of the run)"
