#!/bin/sh
# grainlab vs YADE: the same polydisperse FCC packing (864 spheres, R 0.3 mm x (1 - 0.03 u)) compressed
# in a rigid frictionless box by the top wall at strain rate 0.5 1/s to 4.5 %, linear contact
# kn = 2E RaRb/(Ra+Rb) with E = 1e8 Pa, ks/kn = 0.4, mu = 0.5, local damping 0.3, dt = 5e-7 s, no gravity.
# usage: bench/dem-yade/run.sh BUILD_DIR
set -e
B=${1:-build}; G="$B/apps/grainlab"; D=$(cd "$(dirname "$0")" && pwd)
W=${TMPDIR:-/tmp}/grainlab-dem-yade; rm -rf "$W"; mkdir -p "$W"
python3 "$D/make_fcc.py" "$W/bundle" 6 0.3e-3 0.03 0.045 0.5
/usr/bin/time -f "grainlab: %e s wall, %U s user" "$G" -q simulate --from-experiment "$W/bundle" --model "$D/model.toml" \
  --out "$W/grainlab" --timestep 5e-7 --no-vtk --no-hdf5
(cd "$W" && /usr/bin/time -f "yade: %e s wall, %U s user" yade -n -j1 -x "$D/yade_oedometer.py" "$W/bundle" "$W/yade.csv" 5e-7 | tail -1)
python3 "$D/compare.py" "$W/grainlab/load.csv" "$W/yade.csv"
