#!/bin/sh
# Seed ch. 9-like triaxial with the flexible membrane and with rigid servo walls on the same grains.
# Usage: bench/dem-seed/run_membrane.sh BUILD_DIR [SCALE=0.5] ; results: bench/RESULTS.md "membrane".
set -e
B=${1:-build}; S=${2:-0.5}
G="$B/apps/grainlab"
D=$(dirname "$0")
W=${TMPDIR:-/tmp}/grainlab-membrane; rm -rf "$W"; mkdir -p "$W"
python3 "$D/make_membrane_triaxial.py" "$W" "$S"
RM=$(python3 -c "print(0.85e-3*$S)")
sed "s/^sphere_radius = .*/sphere_radius = $RM/" "$D/table9_2_membrane.toml" > "$W/model.toml"
for k in membrane rigid; do
  echo "== $k"
  /usr/bin/time -f "%e s wall, %U s user" "$G" -q simulate --from-experiment "$W/$k" --model "$W/model.toml" \
    --out "$W/${k}_run" --vtk-frames 4 ${THREADS:+--threads $THREADS}
done
python3 - "$W/membrane_run/load.csv" "$W/rigid_run/load.csv" <<'PY'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
for ra, rb in list(zip(a, b))[4::5]:
    print(f"eps {float(ra['axial_strain']):.3f}  q membrane {float(ra['deviator_stress'])/1e3:7.2f} kPa"
          f"  q rigid {float(rb['deviator_stress'])/1e3:7.2f} kPa  lateral membrane {float(ra['lateral_stress'])/1e3:6.2f} kPa"
          f"  ev membrane {float(ra['volumetric_strain']):.4f}  ev rigid {float(rb['volumetric_strain']):.4f}")
PY
