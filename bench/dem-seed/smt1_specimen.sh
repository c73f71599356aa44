#!/usr/bin/env bash
# The SMT_1-like bundle shared by bench/dem/smt1_281.sh and bench/dem-seed/oedometer_seating.sh:
# 239 loose rigid grains (make_smt1_like.py, e0 0.632), compacted as rigid spheres (compact.toml), turned
# into an oedometer bundle at the compacted positions (make_smt1_bundle.py), its load.csv cut to STRAIN
# in 0.05 % rows and its scans to those at or below STRAIN.
#   bench/dem-seed/smt1_specimen.sh GRAINLAB_EXE WORK_DIR STRAIN      -> WORK_DIR/smt1
set -euo pipefail
G=${1:?usage: smt1_specimen.sh GRAINLAB_EXE WORK_DIR STRAIN}; W=${2:?}; STRAIN=${3:?}
D=$(cd "$(dirname "$0")" && pwd)
python3 "$D/make_smt1_like.py" "$W/loose" 239 1 >/dev/null
"$G" -q simulate --from-experiment "$W/loose" --model "$D/compact.toml" --out "$W/compacted" --no-vtk --no-hdf5
python3 "$D/make_smt1_bundle.py" "$W/compacted/scan_001.csv" "$W/smt1"
python3 - "$W/smt1" "$STRAIN" <<'PY'
import sys, json
d, e = sys.argv[1], float(sys.argv[2])
n = int(round(e / 0.0005))
open(f"{d}/load.csv", "w").write("axial_strain\n" + "".join(f"{0.0005 * k:.6f}\n" for k in range(1, n + 1)))
j = json.load(open(f"{d}/experiment.json")); j["scans"] = [s for s in j["scans"] if s["axial_strain"] <= e]
json.dump(j, open(f"{d}/experiment.json", "w"), indent=1)
PY
