#!/usr/bin/env bash
# Every kind of output people look at (issue 8), from small real runs: imaging (segment --vti, grains
# --vtp/--vtu, label-export .vtp, convert .vti, track), pack, simulate (bonded agglomerates that break),
# weibull, xrd load-series; then `grainlab report` on each folder. The ParaView and Chromium checks
# (tests/CMakeLists.txt: outputs_in_paraview, outputs_reports_in_chromium) use what this leaves in OUT.
# Usage: outputs_e2e.sh GRAINLAB_EXE OUT_DIR
set -euo pipefail
exe="$1"; out="$2"
rm -rf "$out"
mkdir -p "$out/img" "$out/bundle" "$out/weibull_in" "$out/xrd_in"
g() { "$exe" --quiet "$@"; }
t0=$(date +%s.%N)
stamp() { printf '%-28s %6.2f s\n' "$1" "$(echo "$(date +%s.%N) - $t0" | bc)"; }

# ---- imaging: synthetic scan pair -> labels (.vti + view), surfaces (.vtp + view), spheres, tracks
g synth --out "$out/img/s" --grains 8 --radius-min 6 --radius-max 8 --voxel-size 35um --seed 3 --snr 8
g segment "$out/img/s_scan0.h5" --out "$out/img/labels.h5" --vti "$out/img/labels.vti"
g segment "$out/img/s_scan1.h5" --out "$out/img/labels1.h5"
g grains "$out/img/labels.h5" --csv "$out/img/grains.csv" --vtp "$out/img/surfaces.vtp" --vtu "$out/img/grains.vtu"
g label-export "$out/img/labels.h5" --out "$out/img/label_surfaces.vtp"
g convert "$out/img/s_scan0.h5" "$out/img/grey.vti"
g track "$out/img/labels.h5" "$out/img/labels1.h5" --csv "$out/img/tracks.csv"
stamp imaging

# ---- pack: one grain as an hcp agglomerate
g pack "$out/img/labels.h5" --grain 1 --packing hcp --out "$out/pack"
stamp pack

# ---- simulate: 8 grains as bonded hcp agglomerates with weak bonds, oedometer to 10 % strain
cat > "$out/bundle/experiment.json" <<'JSON'
{"format": "grainlab-experiment/1", "test": "oedometer",
 "description": "outputs fixture: 8 bonded agglomerates in a cylindrical mould",
 "specimen": {"shape": "cylinder", "radius": 0.00105, "height": 0.00174, "bottom_z": 0.0},
 "grain_material": {"density": 2650.0},
 "loading": {"moving_platen": "top", "axial_strain_rate": 20.0},
 "curves": "load.csv",
 "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}, {"file": "scan_001.csv", "axial_strain": 0.10}]}
JSON
python3 - "$out/bundle" <<'PY'
import sys
d = sys.argv[1]
r = 0.30e-3
pts = [(0, 0, 0.32), (0.62, 0, 0.32), (-0.62, 0, 0.32), (0, 0.45, 0.87), (0, -0.45, 0.87),
       (0, 0, 1.42), (0.62, 0, 1.42), (-0.62, 0, 1.42)]
with open(d + "/scan_000.csv", "w") as f:
    f.write("id,x,y,z,radius\n")
    for i, (x, y, z) in enumerate(pts):
        f.write(f"{i + 1},{x * 1e-3:.6e},{y * 1e-3:.6e},{z * 1e-3:.6e},{r:.6e}\n")
with open(d + "/load.csv", "w") as f:
    f.write("axial_strain\n")
    for i in range(1, 21):
        f.write(f"{0.10 * i / 20:.6f}\n")
PY
cat > "$out/bundle/model.toml" <<'TOML'
format = "grainlab-model/1"
[contact]
normal_stiffness = 2.0e5
friction = 0.5
[bond]
tensile_strength_mean = 4.0e6
tensile_strength_sd = 1.0e6
shear_strength_mean = 4.0e6
shear_strength_sd = 1.0e6
normal_stiffness = 2.0e14
shear_stiffness = 0.8e14
[time]
density_scaling = 1000.0
[specimen]
grains = "agglomerates"
TOML
g simulate --from-experiment "$out/bundle" --model "$out/bundle/model.toml" --out "$out/sim" --vtk-frames 4 --threads 1
stamp simulate

# ---- simulate: a small triaxial in a flexible membrane (membrane.pvd surface series, membrane flag)
mkdir -p "$out/tri"
python3 - "$out/tri" <<'PY'
import json, math, random, sys
d_out = sys.argv[1]
random.seed(11)
R, rmax = 1.8e-3, 0.3e-3
d = 2 * rmax; dz = d * math.sqrt(2 / 3)
rows, ztop = [], 0.0
for layer in range(4):
    z = rmax + layer * dz
    sx, sy = (0.5 * d, 0.5 * d / math.sqrt(3)) if layer % 2 else (0.0, 0.0)
    for i in range(-6, 7):
        for j in range(-6, 7):
            x = i * d + 0.5 * j * d + sx; y = 0.5 * math.sqrt(3) * j * d + sy
            if math.hypot(x, y) + rmax > R: continue
            rows.append((len(rows), x, y, z, rmax * random.uniform(0.9, 1.0))); ztop = max(ztop, z + rmax)
open(f"{d_out}/scan_000.csv", "w").write("id,x,y,z,radius\n" + "".join(f"{i},{x:.9g},{y:.9g},{z:.9g},{r:.9g}\n" for i, x, y, z, r in rows))
open(f"{d_out}/load.csv", "w").write("axial_strain\n" + "".join(f"{0.005 * k:.4f}\n" for k in range(1, 5)))
json.dump({"format": "grainlab-experiment/1", "test": "triaxial",
           "description": "outputs fixture: triaxial in a flexible membrane",
           "specimen": {"shape": "cylinder", "radius": R, "height": ztop, "bottom_z": 0.0,
                        "confining_stress": 2.0e4, "lateral_boundary": "flexible_membrane"},
           "grain_material": {"density": 2650.0},
           "loading": {"moving_platen": "both", "axial_strain_rate": 10.0},
           "curves": "load.csv", "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}]},
          open(f"{d_out}/experiment.json", "w"), indent=1)
PY
cat > "$out/tri/model.toml" <<'TOML'
format = "grainlab-model/1"
[contact]
normal_stiffness = 1.0e5
friction = 0.5
[time]
density_scaling = 100.0
[membrane]
sphere_radius = 0.12e-3
bond_kn = 100.0
bond_ks = 100.0
grain_kn = 1.0e4
grain_ks = 4.0e3
TOML
g simulate --from-experiment "$out/tri" --model "$out/tri/model.toml" --out "$out/membrane" --vtk-frames 3 --threads 1
stamp membrane

# ---- weibull from strengths (exact Weibull quantiles: sigma0 = 20 MPa, m = 3)
python3 - "$out/weibull_in/strengths.csv" <<'PY'
import math, sys
n = 12
with open(sys.argv[1], "w") as f:
    f.write("strength\n")
    for i in range(1, n + 1):
        ps = 1 - (i - 0.3) / (n + 0.4)
        f.write(f"{20e6 * (-math.log(ps)) ** (1 / 3):.9e}\n")
PY
g weibull --input "$out/weibull_in/strengths.csv" --out "$out/weibull" > "$out/weibull_fit.txt"
stamp weibull

# ---- xrd load series (two grains, linear with noise-free slopes 400 and 250 N per %)
python3 - "$out/xrd_in/series.csv" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    f.write("test,particle,load_N,exx_pct,eyy_pct,ezz_pct,exy_pct,exz_pct,eyz_pct\n")
    for part, k in (("top", 400.0), ("bottom", 250.0)):
        for F in (0, 5, 10, 15, 20):
            f.write(f"1,{part},{F},0,0,{F / k:.6f},0,0,0\n")
PY
g xrd load-series "$out/xrd_in/series.csv" --out "$out/xrd" > "$out/xrd_fit.txt"
stamp xrd

# ---- reports (figures + 3-D renders where ParaView is installed)
# no 3-D renders here: the ParaView check runs every view script itself (the demo report shows renders)
for d in img pack sim weibull xrd; do g report "$out/$d" --no-renders > /dev/null; done
stamp reports

# ---- what each folder must hold
fail=0
need() { for f in "$@"; do [[ -s "$out/$f" ]] || { echo "FAIL: missing or empty $f"; fail=1; }; done; }
need img/labels.vti img/labels_vti_view.py img/surfaces.vtp img/surfaces_vtp_view.py img/grains.vtu img/grains_vtu_view.py \
     img/label_surfaces.vtp img/label_surfaces_vtp_view.py img/grey.vti img/tracks.csv img/report.html \
     pack/agglomerate.vtp pack/view.py pack/report.html \
     sim/particles.pvd sim/contacts.pvd sim/broken_bonds.pvd sim/walls.pvd sim/view.py sim/run.json sim/report.html \
     weibull/report.html xrd/load_series_fits.csv xrd/report.html
if command -v gnuplot >/dev/null; then
  need sim/figures/stress_strain.png sim/figures/load_displacement.png sim/figures/fracture.png \
       sim/figures/rotation_hist.png sim/figures/translation_hist.png \
       weibull/figures/weibull.png weibull/figures/survival.png \
       img/figures/tracks_rotation_hist.png img/figures/tracks_translation_hist.png img/figures/grains_sizes.png \
       xrd/figures/load_series_ezz_vs_load.png pack/figures/sphere_radii.png
fi
grep -q "broken_bonds.pvd" "$out/sim/view.py" || { echo "FAIL: sim/view.py does not show the broken bonds"; fail=1; }
python3 - "$out" <<'PY' || fail=1
import json, sys, csv
out = sys.argv[1]
s = json.load(open(out + "/sim/summary.json"))
problems = []
if s["bond_breaks"] < 1: problems.append("no bond broke in the simulate fixture: %s" % s["bond_breaks"])
rows = list(csv.reader(open(out + "/xrd/load_series_fits.csv")))
k = {r[1]: float(r[3]) for r in rows[1:]}
if abs(k["top"] - 400) > 0.5 or abs(k["bottom"] - 250) > 0.5: problems.append("load-series slopes %s" % k)
for p in problems: print("FAIL:", p)
print("fixture: %d bond breaks, %d particles, load-series k = %s" % (s["bond_breaks"], s["particles"], k))
sys.exit(1 if problems else 0)
PY
exit $fail
