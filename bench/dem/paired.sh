#!/usr/bin/env bash
# Paired speed check of two grainlab binaries on the shared problem (issue 10): runs A and B alternately
# (A B A B ...) on the same packing, REPEATS times each, and prints the medians, the ratio B/A of
# sphere-steps/s and both max RSS (kB). Used to show that an engine change does not slow the hot loop.
#   bench/dem/paired.sh A_BINARY B_BINARY [REPEATS=3] [STEPS=2000]
# Env: SIZES="10k 50k", THREADS="1"; A_LIB / B_LIB: LD_LIBRARY_PATH for a binary copied aside with its
# shared libraries (the binaries use RUNPATH, which LD_LIBRARY_PATH overrides).
set -euo pipefail
A=${1:?usage: paired.sh A_BINARY B_BINARY [REPEATS] [STEPS]}
B=${2:?usage: paired.sh A_BINARY B_BINARY [REPEATS] [STEPS]}
REPEATS=${3:-3}
STEPS=${4:-2000}
SHARED="$(cd "$(dirname "$0")/../../.." && pwd)/shared/bench"
median() { sort -g | awk '{a[NR]=$1} END {if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }
field() { sed -n "s/.*$1=\([^ ]*\).*/\1/p" | tail -1; }
one() {  # lib binary csv L T -> "rate rss"
  local out
  out=$( { LD_LIBRARY_PATH="$1" /usr/bin/time -f "RSS_KB=%M" "$2" --quiet bench dem --packing "$3" --box "$4,$4" \
           --steps "$STEPS" --timestep 5e-7 --threads "$5"; } 2>&1 )
  echo "$(echo "$out" | grep GRAINLAB_BENCH | field sphere_steps_per_s) $(echo "$out" | field RSS_KB)"
}
echo "| N | threads | A sphere-steps/s | B sphere-steps/s | B/A | A max RSS kB | B max RSS kB | runs (A; B) |"
echo "|---|---|---|---|---|---|---|---|"
for N in ${SIZES:-10k 50k}; do
  if [ "$N" = 10k ]; then L=0.016; else L=0.036; fi
  for T in ${THREADS:-1}; do
    ra=(); rb=(); ma=(); mb=()
    for r in $(seq "$REPEATS"); do
      read -r x m < <(one "${A_LIB:-}" "$A" "$SHARED/settled_$N.csv" $L $T); ra+=("$x"); ma+=("$m")
      read -r x m < <(one "${B_LIB:-}" "$B" "$SHARED/settled_$N.csv" $L $T); rb+=("$x"); mb+=("$m")
    done
    a=$(printf '%s\n' "${ra[@]}" | median); b=$(printf '%s\n' "${rb[@]}" | median)
    am=$(printf '%s\n' "${ma[@]}" | median); bm=$(printf '%s\n' "${mb[@]}" | median)
    awk -v N=$N -v T=$T -v a=$a -v b=$b -v am=$am -v bm=$bm -v la="${ra[*]}" -v lb="${rb[*]}" \
      'BEGIN {printf "| %s | %s | %.4g | %.4g | %.3f | %d | %d | %s; %s |\n", N, T, a, b, b/a, am, bm, la, lb}'
  done
done
