#!/usr/bin/env bash
# `grainlab diagnose` with its simulations over MPI ranks gives the same diagnosis as with threads.
# usage: check_mpi_diagnose.sh GRAINLAB_EXE EXPERIMENT_DIR WORK_DIR   (exit 77 = skipped)
set -euo pipefail
GL=$1; EXP=$2; WORK=$3
command -v mpirun >/dev/null || { echo "SKIP: mpirun not installed (Debian openmpi-bin)"; exit 77; }
[ -f "$EXP/experiment.json" ] || { echo "SKIP: $EXP not present"; exit 77; }
rm -rf "$WORK"; mkdir -p "$WORK"
# CI runs as root in a container; OpenMPI refuses that unless told
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
"$GL" --quiet diagnose "$EXP" --forward column --threads 2 --no-plots --out "$WORK/threads"
mpirun --oversubscribe -np 3 "$GL" --quiet diagnose "$EXP" --forward column --no-plots --out "$WORK/mpi"
python3 - "$WORK/threads/diagnosis.json" "$WORK/mpi/diagnosis.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
volatile = {"runtime_s", "threads"}
def strip(x):
    if isinstance(x, dict): return {k: strip(v) for k, v in x.items() if k not in volatile}
    if isinstance(x, list): return [strip(v) for v in x]
    return x
sa, sb = strip(a), strip(b)
if sa != sb:
    for k in sorted(set(sa) | set(sb)):
        if sa.get(k) != sb.get(k): print("differs:", k, json.dumps(sa.get(k))[:300], "vs", json.dumps(sb.get(k))[:300])
    sys.exit(1)
print("MPI diagnosis == threaded diagnosis; missing_physics:", [m["name"] for m in a["missing_physics"]],
      "simulations:", a.get("simulations"), b.get("simulations"))
PY
[ ! -e "$WORK/mpi/.tmp" ] || { echo "stray temp output"; exit 1; }
echo "OK"
