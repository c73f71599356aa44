#!/usr/bin/env bash
# SMT_1-like oedometer (239 grains, Table 7.3) with the SSP_1-size random template (table7_3_random.toml,
# ~69 sub-spheres per grain, ~16k spheres) started from a seated specimen: bonds of the template at contacts
# (specimen.close_bond_gaps, default) and the seating stage (specimen.seating_stress, docs/dem-scenarios.md
# "Seating stage"), then loaded to STRAIN. Prints the analysis of bench/dem-seed/analyse_oedometer.py and the
# bottom/top force ratio at 0.5 % strain.
#   bench/dem-seed/oedometer_seating.sh BUILD_DIR [SEATING_PA=1e6] [STRAIN=0.06] [THREADS=1] [SAFETY=0.8]
set -euo pipefail
B=${1:?usage: oedometer_seating.sh BUILD_DIR [SEATING_PA] [STRAIN] [THREADS] [SAFETY]}
SEAT=${2:-1e6}; STRAIN=${3:-0.06}; T=${4:-1}; SAF=${5:-0.8}
G="$B/apps/grainlab"
D=$(cd "$(dirname "$0")" && pwd)
W=${TMPDIR:-/tmp}/grainlab-oedo-seating-$SEAT; rm -rf "$W"; mkdir -p "$W"
"$D/smt1_specimen.sh" "$G" "$W" "$STRAIN"
python3 - "$D/table7_3_random.toml" "$W/model.toml" "$SAF" "$SEAT" <<'PY'
import sys
src, dst, saf, seat = sys.argv[1:5]
s = open(src).read().replace("[time]\n", f"[time]\nsafety = {saf}\n", 1)
s = s.replace("[specimen]\n", f"[specimen]\nseating_stress = {seat}\nclose_bond_gaps = 1\n", 1)
open(dst, "w").write(s)
PY
echo "== SMT_1-like, SSP_1 random template, seating stress $SEAT Pa, safety $SAF, $T threads, to strain $STRAIN"
/usr/bin/time -f "TIME wall=%e s user=%U s maxrss=%M kB" "$G" simulate --from-experiment "$W/smt1" --model "$W/model.toml" \
  --out "$W/run" --threads "$T" --no-vtk --no-hdf5 2>&1 | grep -E "oedometer|TIME|rror" || true
python3 - "$W/run/summary.json" "$W/run/load.csv" <<'PY'
import json, sys, csv
s = json.load(open(sys.argv[1]))
print(f"particles {s['particles']}, bonds {s['bonds']}, steps {s['steps']}, seating strain {s.get('seating_strain', 0):.4f} "
      f"after {s.get('seating_steps', 0)} steps, max inertial number {s['max_inertial_number']:.3g}, "
      f"broken bonds {100 * s['broken_bond_fraction']:.2f} %, fractured {100 * s['fractured_fraction']:.1f} %")
rows = list(csv.DictReader(open(sys.argv[2])))
for r in rows:
    e = float(r["axial_strain"])
    if abs(e - 0.005) < 1e-9 or abs(e - 0.0005) < 1e-9:
        t, b = float(r["top_force"]), float(r["bottom_force"])
        print(f"  at {100 * e:.2f} %: top {t:.3f} N, bottom {b:.3f} N, bottom/top {b / t if t else float('nan'):.3f}")
for r in rows[::10]:
    print(f"  eps {float(r['axial_strain']):.4f}  sigma {float(r['axial_stress']) / 1e6:7.3f} MPa  bottom/top "
          f"{float(r['bottom_force']) / max(float(r['top_force']), 1e-30):.3f}  fractured {100 * float(r['fractured_fraction']):5.1f} %")
PY
DSC=$(sed -n 's/^density_scaling = \([0-9.e+-]*\).*/\1/p' "$W/model.toml")
python3 "$D/analyse_oedometer.py" "$W/run/load.csv" --scaling "$DSC"
