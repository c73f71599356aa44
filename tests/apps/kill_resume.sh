#!/usr/bin/env bash
# Kill-and-resume test of `grainlab simulate` (docs/checkpoint.md):
#  1. an uninterrupted reference run;
#  2. the same run killed with SIGKILL at a random moment after its first checkpoint, then `--resume`d:
#     load.csv, scan_NNN.csv, the VTK series (.pvd: frame times) and summary.json (minus wall_seconds) must
#     be bitwise equal (VTK frames and history.h5 carry a provenance string with the creation time);
#  3. the same with SIGINT (2 threads): exit code 10 (interrupted), a checkpoint, no final outputs;
#     `--resume` ends bitwise equal to a 2-thread reference.
# Usage: kill_resume.sh GRAINLAB_EXE WORK_DIR [BUNDLE_DIR]
# The bundle defaults to ../shared/experiments/P1_wall_friction_public; when that is absent a small
# bundle is generated here, so the test never depends on the shared data.
set -euo pipefail

EXE=${1:?usage: kill_resume.sh GRAINLAB_EXE WORK_DIR [BUNDLE_DIR]}
WORK=${2:?usage: kill_resume.sh GRAINLAB_EXE WORK_DIR [BUNDLE_DIR]}
BUNDLE=${3:-}
STEPS=${KILL_RESUME_STEPS:-9000}
rm -rf "$WORK"
mkdir -p "$WORK"

fail() { echo "kill_resume: FAIL: $*" >&2; exit 1; }

if [ -z "$BUNDLE" ] || [ ! -f "$BUNDLE/experiment.json" ]; then
  # a small oedometer bundle: 6 hcp-like layers of grains (r 0.285-0.30 mm) in a mould of radius 1.8 mm
  BUNDLE="$WORK/bundle"
  mkdir -p "$BUNDLE"
  awk 'BEGIN {
    rmax = 0.3e-3; d = 2 * rmax; dz = d * sqrt(2 / 3); R = 1.8e-3; id = 0; ztop = 0; srand(3);
    print "id,x,y,z,radius" > "'"$BUNDLE"'/scan_000.csv";
    for (layer = 0; layer < 6; layer++) {
      z = rmax + layer * dz; sx = (layer % 2) ? 0.5 * d : 0; sy = (layer % 2) ? 0.5 * d / sqrt(3) : 0;
      for (i = -5; i <= 5; i++) for (j = -5; j <= 5; j++) {
        x = i * d + 0.5 * j * d + sx; y = 0.5 * sqrt(3) * j * d + sy;
        if (sqrt(x * x + y * y) + rmax > R) continue;
        r = rmax * (0.95 + 0.05 * rand());
        printf "%d,%.9e,%.9e,%.9e,%.9e\n", id++, x, y, z, r > "'"$BUNDLE"'/scan_000.csv";
        if (z + r > ztop) ztop = z + r;
      }
    }
    print "axial_strain,top_force" > "'"$BUNDLE"'/load.csv";
    for (k = 1; k <= 40; k++) printf "%.6f,0\n", 0.002 * k > "'"$BUNDLE"'/load.csv";
    printf "{\"format\": \"grainlab-experiment/1\", \"test\": \"oedometer\", \"description\": \"kill_resume test\",\n" \
      "\"specimen\": {\"shape\": \"cylinder\", \"radius\": %.9e, \"height\": %.9e, \"bottom_z\": 0.0},\n" \
      "\"grain_material\": {\"density\": 2650.0},\n" \
      "\"loading\": {\"moving_platen\": \"top\", \"axial_strain_rate\": 2.0},\n" \
      "\"curves\": \"load.csv\",\n" \
      "\"scans\": [{\"file\": \"scan_000.csv\", \"axial_strain\": 0.0}, {\"file\": \"scan_001.csv\", \"axial_strain\": 0.02}, {\"file\": \"scan_002.csv\", \"axial_strain\": 0.04}]}\n", R, ztop \
      > "'"$BUNDLE"'/experiment.json";
  }'
fi
echo "kill_resume: bundle $BUNDLE, --steps $STEPS"

# model with the physics that carries history: friction, wall friction, rolling resistance
MODEL="$WORK/model.toml"
cat > "$MODEL" <<'EOF'
format = "grainlab-model/1"
[contact]
law = "linear"
normal_stiffness = 2e5
friction = 0.5
[time]
density_scaling = 100
strain_rate = 5
[effects.wall_friction]
enabled = true
mu_wall = 0.2
[effects.rolling_resistance]
enabled = true
EOF

# run OUT THREADS [extra args...]; run_bg: the same in the background, with $! = grainlab's own pid
run() {
  local out=$1 threads=$2
  shift 2
  "$EXE" --quiet simulate --from-experiment "$BUNDLE" --model "$MODEL" --out "$out" --steps "$STEPS" \
    --threads "$threads" --vtk-frames 4 "$@"
}
run_bg() {
  local out=$1 threads=$2
  shift 2
  (exec "$EXE" --quiet simulate --from-experiment "$BUNDLE" --model "$MODEL" --out "$out" --steps "$STEPS" \
    --threads "$threads" --vtk-frames 4 "$@") &
}

compare() {  # compare REF OUT
  local ref=$1 out=$2 f n=0
  for f in "$ref"/load.csv "$ref"/scan_*.csv "$ref"/*.pvd; do
    [ -f "$f" ] || continue
    cmp -s "$f" "$out/${f#"$ref"/}" || fail "$out/${f#"$ref"/} differs from the uninterrupted run"
    n=$((n + 1))
  done
  [ "$n" -ge 6 ] || fail "too few outputs compared in $ref ($n)"
  cmp -s <(grep -v '"wall_seconds"' "$ref/summary.json") <(grep -v '"wall_seconds"' "$out/summary.json") ||
    fail "$out/summary.json differs from the uninterrupted run (beyond wall_seconds)"
  echo "kill_resume: $out: $n files + summary.json bitwise equal to $ref"
}

wait_for_checkpoint() {  # wait_for_checkpoint OUT PID
  local i
  for i in $(seq 1 600); do
    [ -f "$1/checkpoint.h5" ] && return 0
    kill -0 "$2" 2>/dev/null || fail "the run ended before writing a checkpoint (raise KILL_RESUME_STEPS)"
    sleep 0.01
  done
  fail "no checkpoint after 6 s"
}

t0=$(date +%s)
# --- 1. reference (no periodic checkpoints: they must not change the result)
run "$WORK/ref1" 1 --no-checkpoint || fail "reference run failed"
[ -f "$WORK/ref1/summary.json" ] || fail "reference wrote no summary.json"

# --- 2. SIGKILL at a random moment after the first checkpoint, then --resume
run_bg "$WORK/kill" 1 --checkpoint-every 500
pid=$!
wait_for_checkpoint "$WORK/kill" "$pid"
sleep "$(printf '0.%02d' $((RANDOM % 25)))"  # 0-0.24 s: mid-run also on a fast machine (the run takes > 0.5 s)
kill -9 "$pid" 2>/dev/null || true
set +e
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 137 ] || fail "the run ended (exit $rc) before SIGKILL; raise KILL_RESUME_STEPS"
[ ! -f "$WORK/kill/summary.json" ] || fail "a killed run left a summary.json"
echo "kill_resume: killed with SIGKILL after its first checkpoint; resuming"
run "$WORK/kill" 1 --checkpoint-every 500 --resume || fail "--resume after SIGKILL failed"
compare "$WORK/ref1" "$WORK/kill"
ls -a "$WORK/kill" | grep -q '\.tmp' && fail "temporary files left in $WORK/kill"

# --- 3. SIGINT with 2 threads: exit code 10, a checkpoint and no final outputs; --resume
run "$WORK/ref2" 2 --no-checkpoint || fail "2-thread reference run failed"
run_bg "$WORK/int" 2 --checkpoint-every 700
pid=$!
wait_for_checkpoint "$WORK/int" "$pid"
sleep "$(printf '0.%02d' $((RANDOM % 25)))"
kill -INT "$pid" 2>/dev/null || true
set +e
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 10 ] || fail "SIGINT: exit code $rc, expected 10 (interrupted)"
[ -f "$WORK/int/checkpoint.h5" ] || fail "SIGINT: no checkpoint written"
[ ! -f "$WORK/int/load.csv" ] && [ ! -f "$WORK/int/summary.json" ] || fail "SIGINT: final outputs written by an interrupted run"
run "$WORK/int" 2 --checkpoint-every 700 --resume --keep-checkpoint || fail "--resume after SIGINT failed"
compare "$WORK/ref2" "$WORK/int"

# --- refusal: resuming with other options is an error naming the checkpoint (exit code 5)
set +e
run "$WORK/int" 1 --resume 2>"$WORK/refuse.err"
rc=$?
set -e
[ "$rc" -eq 5 ] || fail "resume with another --threads: exit code $rc, expected 5 ($(cat "$WORK/refuse.err"))"
grep -q "checkpoint.h5" "$WORK/refuse.err" || fail "the refusal does not name the checkpoint: $(cat "$WORK/refuse.err")"

echo "kill_resume: PASS in $(( $(date +%s) - t0 )) s"
rm -rf "$WORK"
