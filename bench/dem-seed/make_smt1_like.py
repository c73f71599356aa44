#!/usr/bin/env python3
"""Writes a loose grainlab-experiment/1 bundle of N random non-overlapping grains in a tall mold of the
SMT_1 diameter (4.32 mm), whose compaction to H = 6.63 mm gives the seed's initial void ratio 0.60
(Table 7.1). Usage: make_smt1_like.py OUT_DIR [N=239] [seed=1]"""
import json, math, os, random, sys

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 239
random.seed(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
R, H, e0 = 2.16e-3, 6.63e-3, 0.60
vs = math.pi * R * R * H / (1 + e0)                 # solid volume at e0
rmean = (vs / n / (4 / 3 * math.pi)) ** (1 / 3)      # ~0.39 mm: ASTM 20-30 sand scale
Htall = 2.6 * H
grains = []
tries = 0
while len(grains) < n:
    tries += 1
    if tries > 5_000_000:
        sys.exit("could not place the grains; increase Htall")
    r = rmean * random.uniform(0.9, 1.1)
    rho = (R - r) * math.sqrt(random.random())
    a = random.uniform(0, 2 * math.pi)
    x, y, z = rho * math.cos(a), rho * math.sin(a), random.uniform(r, Htall - r)
    if all((x - g[0]) ** 2 + (y - g[1]) ** 2 + (z - g[2]) ** 2 > (r + g[3]) ** 2 for g in grains):
        grains.append((x, y, z, r))
# exact e0 at H: scale radii slightly (compaction then reaches the target height with e = e0)
s = (vs / sum(4 / 3 * math.pi * g[3] ** 3 for g in grains)) ** (1 / 3)
os.makedirs(out, exist_ok=True)
strain = 1 - H / Htall
with open(os.path.join(out, "scan_000.csv"), "w") as f:
    f.write("id,x,y,z,radius\n")
    for i, g in enumerate(grains):
        f.write(f"{i},{g[0]:.9e},{g[1]:.9e},{g[2]:.9e},{g[3] * min(s, 1.0):.9e}\n")
# scan_001 is not written: it marks the strain at which grainlab simulate reports the compacted packing
with open(os.path.join(out, "load.csv"), "w") as f:
    f.write("axial_strain\n")
    for k in range(1, 101):
        f.write(f"{strain * k / 100:.9f}\n")
json.dump({"format": "grainlab-experiment/1", "test": "oedometer",
           "description": "loose random SMT_1-like cloud for compaction (bench/dem-seed)",
           "specimen": {"shape": "cylinder", "radius": R, "height": Htall, "bottom_z": 0.0},
           "grain_material": {"density": 2650.0},
           "loading": {"moving_platen": "top", "axial_strain_rate": 20.0},
           "curves": "load.csv",
           "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}, {"file": "scan_001.csv", "axial_strain": strain}]},
          open(os.path.join(out, "experiment.json"), "w"), indent=1)
print(f"{n} grains, mean radius {rmean*1e3:.3f} mm, compaction strain {strain:.4f}, radius scale {min(s,1):.4f}")
