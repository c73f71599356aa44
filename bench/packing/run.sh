#!/usr/bin/env bash
# hcp of ~25,000 spheres from a 300^3 grain mask (issue 4: <= 5 s). Usage: bench/packing/run.sh [BUILD_DIR]
set -euo pipefail
BUILD=${1:-build}
cmake --build "$BUILD" --target bench_packing_hcp -j2
"$BUILD/sphere-packing/bench_packing_hcp" 300 25000
