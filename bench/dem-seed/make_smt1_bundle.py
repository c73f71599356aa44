#!/usr/bin/env python3
"""SMT_1-like oedometer bundle from a compacted packing: make_smt1_bundle.py COMPACTED_SCAN OUT_DIR.
Mold diameter 4.32 mm, H = 6.63 mm (seed Table 7.1), platen 0.1 m/s (15.08 1/s), curve to 8 % strain."""
import csv, json, math, os, sys

scan, out = sys.argv[1], sys.argv[2]
R, H = 2.16e-3, 6.63e-3
rows = list(csv.DictReader(open(scan)))
os.makedirs(out, exist_ok=True)
vs = 0.0
with open(os.path.join(out, "scan_000.csv"), "w") as f:
    f.write("id,x,y,z,radius\n")
    for r in rows:
        f.write(f"{r['id']},{r['x']},{r['y']},{r['z']},{r['radius']}\n")
        vs += 4 / 3 * math.pi * float(r["radius"]) ** 3
e0 = math.pi * R * R * H / vs - 1
with open(os.path.join(out, "load.csv"), "w") as f:
    f.write("axial_strain\n")
    for k in range(1, 161):
        f.write(f"{0.0005 * k:.6f}\n")
json.dump({"format": "grainlab-experiment/1", "test": "oedometer",
           "description": f"SMT_1-like 1D compression, {len(rows)} grains, e0 = {e0:.3f} (bench/dem-seed)",
           "specimen": {"shape": "cylinder", "radius": R, "height": H, "bottom_z": 0.0},
           "grain_material": {"density": 2650.0},
           "loading": {"moving_platen": "top", "axial_strain_rate": 15.08},
           "curves": "load.csv",
           "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}, {"file": "scan_001.csv", "axial_strain": 0.022},
                     {"file": "scan_002.csv", "axial_strain": 0.05}, {"file": "scan_003.csv", "axial_strain": 0.08}]},
          open(os.path.join(out, "experiment.json"), "w"), indent=1)
print(f"{len(rows)} grains, e0 = {e0:.3f}")
