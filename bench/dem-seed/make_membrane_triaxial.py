#!/usr/bin/env python3
"""Seed-like (ch. 9, Table 9.1 test 1) triaxial bundles: make_membrane_triaxial.py OUT_DIR [SCALE].
Cylinder D = 46.3 mm x H = 114.8 mm scaled by SCALE (default 0.5: 8x fewer grains), sigma3 = 25 kPa,
mono-sized grains r = 3.25 mm x SCALE on a loose hcp-like lattice with seeded jitter (void ratio near 0.64),
platens both moving, 0.05 m/s each (seed) -> rate 2*0.05/H. Writes OUT_DIR/membrane and OUT_DIR/rigid
(same grains, lateral_boundary flexible_membrane / rigid_servo)."""
import json, math, os, random, sys

out = sys.argv[1]
scale = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
R, H, r = 0.5 * 46.3e-3 * scale, 114.8e-3 * scale, 3.25e-3 * scale
random.seed(3)
d = 2.0 * r * 1.02
dz = d * math.sqrt(2.0 / 3.0)
grains = []
layer, z = 0, r * 1.02
while z + r <= H:
    sx, sy = (0.5 * d, 0.5 * d / math.sqrt(3.0)) if layer % 2 else (0.0, 0.0)
    n = int(R / d) + 2
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            x = i * d + 0.5 * j * d + sx
            y = 0.5 * math.sqrt(3.0) * j * d + sy
            if math.hypot(x, y) + r * 1.01 > R:
                continue
            grains.append((x + random.uniform(-0.01, 0.01) * r, y + random.uniform(-0.01, 0.01) * r, z))
    layer += 1
    z += dz
vs = len(grains) * 4 / 3 * math.pi * r ** 3
e0 = math.pi * R * R * H / vs - 1
rate = 2 * 0.05 / H
for boundary in ("flexible_membrane", "rigid_servo"):
    d_out = os.path.join(out, "membrane" if boundary == "flexible_membrane" else "rigid")
    os.makedirs(d_out, exist_ok=True)
    with open(os.path.join(d_out, "scan_000.csv"), "w") as f:
        f.write("id,x,y,z,radius\n")
        for k, (x, y, z) in enumerate(grains):
            f.write(f"{k},{x:.9g},{y:.9g},{z:.9g},{r:.9g}\n")
    with open(os.path.join(d_out, "load.csv"), "w") as f:
        f.write("axial_strain\n")
        for k in range(1, 61):
            f.write(f"{0.002 * k:.6f}\n")
    json.dump({"format": "grainlab-experiment/1", "test": "triaxial",
               "description": f"seed ch. 9 test 1-like triaxial x{scale}, {len(grains)} grains, e0 = {e0:.3f}, {boundary}",
               "specimen": {"shape": "cylinder", "radius": R, "height": H, "bottom_z": 0.0,
                            "confining_stress": 25e3, "lateral_boundary": boundary},
               "grain_material": {"density": 920.0},
               "loading": {"moving_platen": "both", "axial_strain_rate": rate},
               "curves": "load.csv",
               "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}, {"file": "scan_001.csv", "axial_strain": 0.078}]},
              open(os.path.join(d_out, "experiment.json"), "w"), indent=1)
print(f"{len(grains)} grains, R = {R*1e3:.2f} mm, H = {H*1e3:.2f} mm, e0 = {e0:.3f}, rate {rate:.3g} 1/s")
