#!/usr/bin/env python3
"""Builds the shared packing for the grainlab-vs-YADE oedometer comparison.

Grains of ../shared/bench/settled_10k.csv (LIGGGHTS-settled, radius 0.30-0.42 mm) that lie fully inside
the box [0, L] x [0, L] x [0, H] become a grainlab-experiment/1 oedometer bundle with a box specimen
whose top platen touches the highest grain (or sits at TOP if given: a pre-compacted scan), with a
scan_001 at the final strain when SCAN1 = 1.
usage: make_bundle.py SETTLED_CSV OUT_DIR [L] [H] [STRAIN] [RATE] [SCAN1] [TOP]
"""
import json, os, sys

src, out = sys.argv[1], sys.argv[2]
L = float(sys.argv[3]) if len(sys.argv) > 3 else 6.4e-3
H = float(sys.argv[4]) if len(sys.argv) > 4 else 6.0e-3
strain = float(sys.argv[5]) if len(sys.argv) > 5 else 0.03
rate = float(sys.argv[6]) if len(sys.argv) > 6 else 0.5
scan1 = len(sys.argv) > 7 and sys.argv[7] == "1"
topArg = float(sys.argv[8]) if len(sys.argv) > 8 else 0.0
rows = [l.split(',') for l in open(src).read().split('\n')[1:] if l.strip()]
grains = []
for r in rows:
    x, y, z, rad = (float(v) for v in r[1:5])
    if x - rad >= 0 and x + rad <= L and y - rad >= 0 and y + rad <= L and z - rad >= 0 and z + rad <= H:
        grains.append((x, y, z, rad))
if topArg > 0:  # pre-compacted grains may overlap the box slightly: keep all of them
    grains = [tuple(float(v) for v in r[1:5]) for r in rows]
if len(grains) < 100:
    sys.exit("make_bundle.py: only %d grains inside the box" % len(grains))
top = topArg if topArg > 0 else max(z + r for (_, _, z, r) in grains)
os.makedirs(out, exist_ok=True)
with open(os.path.join(out, "scan_000.csv"), "w") as f:
    f.write("id,x,y,z,radius\n")
    for k, (x, y, z, r) in enumerate(grains):
        f.write("%d,%.10e,%.10e,%.10e,%.10e\n" % (k, x, y, z, r))
n = int(round(strain / 0.001))
with open(os.path.join(out, "load.csv"), "w") as f:
    f.write("axial_strain\n")
    for k in range(1, n + 1):
        f.write("%.6f\n" % (k * 0.001))
man = {
    "format": "grainlab-experiment/1",
    "test": "oedometer",
    "description": "grainlab vs YADE: LIGGGHTS-settled spheres in a rigid frictionless box, top platen driven down",
    "specimen": {"shape": "box", "min": [0.0, 0.0, 0.0], "max": [L, L, top]},
    "grain_material": {"density": 2650.0},
    "loading": {"moving_platen": "top", "axial_strain_rate": rate},
    "curves": "load.csv",
    "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}] +
             ([{"file": "scan_001.csv", "axial_strain": n * 0.001}] if scan1 else []),
}
with open(os.path.join(out, "experiment.json"), "w") as f:
    json.dump(man, f, indent=2)
print("bundle %s: %d grains, box %.4g x %.4g x %.6g m, %d rows to strain %.3f at rate %.3g 1/s"
      % (out, len(grains), L, L, top, n, strain, rate))
