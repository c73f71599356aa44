#!/usr/bin/env python3
"""Dense packing for the grainlab-vs-YADE oedometer comparison: an FCC lattice of n^3 cells (4 n^3
spheres, nearest-neighbour distance 2R) with radii R (1 - jitter u), u uniform in [0, 1) (seeded), in a
rigid box whose walls touch the outermost lattice spheres of full radius. The small gaps close within
~1 % strain; the radius scatter makes an irregular force network with sliding contacts.
usage: make_fcc.py OUT_DIR [n] [R] [jitter] [STRAIN] [RATE] [SEED]
"""
import json, math, os, random, sys

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 6
R = float(sys.argv[3]) if len(sys.argv) > 3 else 0.3e-3
jit = float(sys.argv[4]) if len(sys.argv) > 4 else 0.03
strain = float(sys.argv[5]) if len(sys.argv) > 5 else 0.03
rate = float(sys.argv[6]) if len(sys.argv) > 6 else 0.5
rng = random.Random(int(sys.argv[7]) if len(sys.argv) > 7 else 1)
a = 2 * math.sqrt(2) * R
basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
grains = []
for i in range(n):
    for j in range(n):
        for k in range(n):
            for (bx, by, bz) in basis:
                grains.append(((i + bx) * a + R, (j + by) * a + R, (k + bz) * a + R, R * (1 - jit * rng.random())))
L = (n - 0.5) * a + 2 * R
os.makedirs(out, exist_ok=True)
with open(os.path.join(out, "scan_000.csv"), "w") as f:
    f.write("id,x,y,z,radius\n")
    for k, (x, y, z, r) in enumerate(grains):
        f.write("%d,%.10e,%.10e,%.10e,%.10e\n" % (k, x, y, z, r))
rows = int(round(strain / 0.001))
with open(os.path.join(out, "load.csv"), "w") as f:
    f.write("axial_strain\n")
    for k in range(1, rows + 1):
        f.write("%.6f\n" % (k * 0.001))
man = {
    "format": "grainlab-experiment/1",
    "test": "oedometer",
    "description": "grainlab vs YADE: polydisperse FCC lattice in a rigid frictionless box, top platen driven down",
    "specimen": {"shape": "box", "min": [0.0, 0.0, 0.0], "max": [L, L, L]},
    "grain_material": {"density": 2650.0},
    "loading": {"moving_platen": "top", "axial_strain_rate": rate},
    "curves": "load.csv",
    "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}],
}
with open(os.path.join(out, "experiment.json"), "w") as f:
    json.dump(man, f, indent=2)
print("bundle %s: %d grains (FCC %d^3 cells, R %.3g m, jitter %.3g), box %.5g m, %d rows to strain %.3f at rate %.3g 1/s"
      % (out, len(grains), n, R, jit, L, rows, strain, rate))
