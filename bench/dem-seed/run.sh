#!/bin/sh
# Seed reproductions of dem-scenarios (issue 5): Weibull sigma0 of single-particle crushing (Table 6.1)
# and an SMT_1-like oedometer with agglomerates (Tables 7.1-7.3). Usage: bench/dem-seed/run.sh BUILD_DIR [N_CRUSH]
# (env: DS = density scaling of the crushing study, default 1000; THREADS; HCP=1 adds the hcp baseline)
set -e
B=${1:-build}; N=${2:-40}
G="$B/apps/grainlab"
D=$(dirname "$0")
W=${TMPDIR:-/tmp}/grainlab-dem-seed; rm -rf "$W"; mkdir -p "$W"
echo "== Weibull: $N random BPM agglomerates d = 0.6-0.8 mm, Rmin 0.035/0.045 mm, Rmax/Rmin 1.2, Table 6.1"
DS=${DS:-1000}
sed "s/^density_scaling = .*/density_scaling = $DS/" "$D/table6_1_random.toml" > "$W/table6_1_random.toml"
/usr/bin/time -f "%e s wall, %U s user" "$G" -q weibull --crush "$N" --model "$W/table6_1_random.toml" --packing random \
  --rmin 0.035e-3,0.045e-3 ${THREADS:+--threads $THREADS} --out "$W/weibull_random"
if [ -n "$HCP" ]; then
  echo "== Weibull (session-1 baseline): $N hcp agglomerates, sub-sphere radius ${SUBR:-0.08e-3} m"
  "$G" -q weibull --crush "$N" --model "$D/table6_1.toml" --sub-radius ${SUBR:-0.08e-3} --out "$W/weibull"
fi
echo "== SMT_1-like oedometer: compaction of a loose cloud, then agglomerates (Table 7.3)"
python3 "$D/make_smt1_like.py" "$W/loose" 239 1
"$G" -q simulate --from-experiment "$W/loose" --model "$D/compact.toml" --out "$W/compacted" --no-vtk --no-hdf5
python3 "$D/make_smt1_bundle.py" "$W/compacted/scan_001.csv" "$W/smt1"
/usr/bin/time -f "%e s wall, %U s user" "$G" simulate --from-experiment "$W/smt1" --model "$D/table7_3.toml" \
  --out "$W/smt1_run" --vtk-frames 4 ${THREADS:+--threads $THREADS}
python3 - "$W/smt1_run/load.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
eps = [float(r["axial_strain"]) for r in rows]; sig = [float(r["axial_stress"]) for r in rows]
fr = [float(r["fractured_fraction"]) for r in rows]; bb = [float(r["broken_bond_fraction"]) for r in rows]
# yield: strain of the largest drop in tangent stiffness (max of -d2 sigma/d eps2 on a smoothed curve)
k = [(sig[i + 4] - sig[i - 4]) / (eps[i + 4] - eps[i - 4]) for i in range(4, len(eps) - 4)]
drop = [(k[i - 4] - k[i + 4], eps[i + 4]) for i in range(4, len(k) - 4)]
onset = next((e for e, f in zip(eps, fr) if f > 0.01), None)
bond_onset = next((e for e, b in zip(eps, bb) if b > 0), None)
for i in range(0, len(rows), 10):
    print(f"eps {eps[i]:.4f} sigma {sig[i]/1e6:8.3f} MPa fractured {fr[i]*100:5.1f} % broken bonds {bb[i]*100:5.2f} %")
print(f"yield (max stiffness drop) near strain {max(drop)[1]:.4f}; fracture onset (>1 % fractured) {onset}; first bond break {bond_onset}")
PY
