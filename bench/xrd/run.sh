#!/usr/bin/env bash
# Strain-fit benchmark of issue 6 (10,000 grains x 150 g-vectors < 1 s). Usage: bench/xrd/run.sh [build-dir]
# Needs a configured build dir with grainlab_xrd built (cmake --build <dir> --target grainlab_xrd).
set -euo pipefail
src="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$src/build}"
out="$build/bench_xrd_strain_fit"
lib() { for ext in so a; do [ -f "$build/$1.$ext" ] && { echo "$build/$1.$ext"; return; }; done; }
xrd="$(lib xrd/libgrainlab_xrd)"; core="$(lib core/libgrainlab_core)"
[ -n "$xrd" ] && [ -n "$core" ] || { echo "build grainlab_xrd first: cmake --build $build --target grainlab_xrd" >&2; exit 2; }
g++ -std=c++20 -O2 -DNDEBUG -I"$src/core/include" -I"$src/xrd/include" -I/usr/include/eigen3 \
  "$src/bench/xrd/bench_strain_fit.cpp" "$xrd" "$core" -lfmt \
  -Wl,-rpath,"$build/xrd:$build/core:$build/dem:$build/sphere-packing:$build/imaging" -o "$out"
"$out" "${2:-10000}"
