#!/usr/bin/env bash
# Contact-force inversion vs stress noise on DEM-made truth (bench_fusion) + the fusion tests' numbers.
# Usage: bench/fusion/run.sh [build-dir] [lattice n]
set -euo pipefail
B=${1:-build}
N=${2:-4}
cmake --build "$B" --target bench_fusion test_fusion -j2
"$B/fusion/bench_fusion" "$N"
"$B/tests/test_fusion" --gtest_filter='Matching.Synthetic*:ContactForces.DemTruth*' | grep -E "seed|zero noise|stress noise|DEM case"
