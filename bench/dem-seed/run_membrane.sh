#!/bin/sh
# Seed ch. 9-like triaxial with the flexible membrane and with rigid servo walls on the same grains.
# Usage: bench/dem-seed/run_membrane.sh BUILD_DIR [SCALE=0.5] ; results: bench/RESULTS.md "membrane".
# The membrane run installs the membrane after the rigid-wall consolidation (seed ch. 9, default);
# LEGACY=1 adds a run with the membrane built before consolidation (membrane.install_after_consolidation = 0).
# MAX_STRAIN (default 0.12) trims the curve (rows every 0.2 %) for short runs.
set -e
B=${1:-build}; S=${2:-0.5}
G="$B/apps/grainlab"
D=$(dirname "$0")
W=${TMPDIR:-/tmp}/grainlab-membrane; rm -rf "$W"; mkdir -p "$W"
python3 "$D/make_membrane_triaxial.py" "$W" "$S"
RM=$(python3 -c "print(0.85e-3*$S)")
sed "s/^sphere_radius = .*/sphere_radius = $RM/" "$D/table9_2_membrane.toml" > "$W/model.toml"
sed "s/^install_after_consolidation = .*/install_after_consolidation = 0/" "$W/model.toml" > "$W/model_legacy.toml"
MAXE=${MAX_STRAIN:-0.12}
for k in membrane rigid; do
  python3 - "$W/$k" "$MAXE" <<'PY'
import json, os, sys
d, mx = sys.argv[1], float(sys.argv[2]) + 1e-12
rows = [l for l in open(os.path.join(d, "load.csv")).read().split("\n")[1:] if l and float(l) <= mx]
open(os.path.join(d, "load.csv"), "w").write("axial_strain\n" + "\n".join(rows) + "\n")
j = json.load(open(os.path.join(d, "experiment.json")))
j["scans"] = [s for s in j["scans"] if s["axial_strain"] <= mx]
json.dump(j, open(os.path.join(d, "experiment.json"), "w"), indent=1)
PY
done
RUNS="membrane rigid"; [ -n "$LEGACY" ] && RUNS="$RUNS legacy" && cp -r "$W/membrane" "$W/legacy"
for k in $RUNS; do
  echo "== $k"
  M="$W/model.toml"; [ "$k" = legacy ] && M="$W/model_legacy.toml"
  /usr/bin/time -f "%e s wall, %U s user" "$G" -q simulate --from-experiment "$W/$k" --model "$M" \
    --out "$W/${k}_run" --vtk-frames 4 ${THREADS:+--threads $THREADS}
done
python3 - "$W/membrane_run/load.csv" "$W/rigid_run/load.csv" <<'PY'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
s3 = 25e3
for ra, rb in list(zip(a, b))[4::5]:
    print(f"eps {float(ra['axial_strain']):.3f}  q membrane {float(ra['deviator_stress'])/1e3:7.2f} kPa"
          f"  q rigid {float(rb['deviator_stress'])/1e3:7.2f} kPa  lateral membrane / sigma3 {float(ra['lateral_stress'])/s3:6.3f}"
          f"  ev membrane {float(ra['volumetric_strain']):.4f}  ev rigid {float(rb['volumetric_strain']):.4f}")
PY
