#!/usr/bin/env bash
# End-to-end: `grainlab demo` writes every output it promises (README), with sane numbers.
# Usage: demo_e2e.sh GRAINLAB_EXE OUT_DIR
set -euo pipefail
exe="$1"; out="$2"
rm -rf "$out"
"$exe" --quiet demo --out "$out" --grains 14 --strain 0.04 --seed 2 --threads 1  # seed 2: a 14-grain packing that breaks bonds by 4 % (broken_bonds.pvd is checked in ParaView)
fail=0
for f in grey.h5 grey.vti labels.h5 labels.vti grain_surfaces.vtp grains.csv contacts.csv agglomerates.vtu \
         stress_strain.csv summary.json report.html dem/load.csv dem/particles.pvd dem/contacts.pvd dem/walls.pvd \
         dem/history.h5 specimen_bundle/experiment.json specimen_bundle/scan_000.csv; do
  if [[ ! -s "$out/$f" ]]; then echo "FAIL: missing or empty $f"; fail=1; fi
done
head -n1 "$out/grains.csv" | grep -q '^id,volume,equivalent_radius,x,y,z,inscribed_radius,coordination_number' \
  || { echo "FAIL: grains.csv header: $(head -n1 "$out/grains.csv")"; fail=1; }
python3 - "$out" <<'PY' || fail=1
import json, sys, csv
out = sys.argv[1]
s = json.load(open(out + "/summary.json"))
k = s["key_numbers"]
problems = []
if k["segmented_grains"] < 0.8 * k["synthetic_grains"]: problems.append("too few grains segmented: %s" % k)
if k["recovered_one_to_one"] < 0.8 * k["synthetic_grains"]: problems.append("too few grains recovered")
if k["sub_spheres"] < 10 * k["agglomerates"]: problems.append("agglomerates too coarse")
if not (k["peak_axial_stress_Pa"] > 0): problems.append("no axial stress")
rows = list(csv.DictReader(open(out + "/dem/load.csv")))
if len(rows) < 10: problems.append("load.csv has %d rows" % len(rows))
st = [float(r["axial_stress"]) for r in rows]
if not (st[-1] > st[0]): problems.append("stress does not rise with strain")
for p in problems: print("FAIL:", p)
print("summary:", {x: k[x] for x in ("segmented_grains", "recovered_one_to_one", "sub_spheres", "parallel_bonds", "peak_axial_stress_Pa", "dem_steps", "wall_seconds_total")})
sys.exit(1 if problems else 0)
PY
if compgen -G "$out/*.png" > /dev/null; then :; else echo "FAIL: no PNG plots"; fail=1; fi
exit $fail
