#!/usr/bin/env bash
# Scaling of the shared DEM benchmark with N, packings in the same state (issue 10, "cost grows ~linearly
# with N"). Run by hand:
#   bench/dem/scaling.sh BUILD_DIR [STEPS=2000] [THREADS="1 2"]
# Env: SIZES="1k 5k 10k 20k 50k 200k" picks rows; REPEATS=1 (median of REPEATS runs); GL=binary overrides
# BUILD_DIR/apps/grainlab (e.g. an old binary for a paired run).
#
# Packings. Session 5's 200k packing was a plain 2x2 tiling of settled_50k without walls between the tiles:
# its seams relaxed, it moved more and rebuilt its lists more often, which confounded the exponent. Here the
# larger packings are MIRROR tilings of the settled packings: the copy beside the wall x = L is the mirror
# image x -> 2L - x (and likewise in y), so every sphere that rested on a side wall now rests on its own
# mirror image (same position, the contact at the old wall plane) and the outer walls of the tiling are
# the old walls, in place. Nothing has room to move: the state is the settled one everywhere.
#   10k  = settled_10k (L 0.016)          20k  = settled_10k mirrored in x (box 0.032 x 0.016)
#   50k  = settled_50k (L 0.036)          200k = settled_50k mirrored in x and y (box 0.072 x 0.072)
#   1k, 5k = corner cuts of settled_10k with the two new walls snug on the outermost kept spheres
#            (they have cut faces that can relax a little; they are fitted apart from the rest)
# Every row reports the neighbour rebuilds and contacts (the state check), wall time per sphere-step and
# per contact-step, and the max RSS. Exponent b of wall ∝ N^b fitted by least squares on log-log over
# the mirror/settled rows (10k..200k) and over all rows.
set -euo pipefail
BUILD=${1:?usage: scaling.sh BUILD_DIR [STEPS] [THREADS]}
STEPS=${2:-2000}
THREADS=${3:-"1 2"}
REPEATS=${REPEATS:-1}
GL=${GL:-"$BUILD/apps/grainlab"}
SHARED="$(cd "$(dirname "$0")/../../.." && pwd)/shared/bench"
[ -x "$GL" ] || { echo "missing $GL" >&2; exit 2; }
[ -f "$SHARED/settled_10k.csv" ] || { echo "missing $SHARED/settled_10k.csv" >&2; exit 2; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

python3 - "$SHARED" "$TMP" "${SIZES:-1k 5k 10k 20k 50k 200k}" <<'PY'
import sys, math
shared, tmp, sizes = sys.argv[1], sys.argv[2], sys.argv[3].split()
def load(name):
    rows = [l.split(',') for l in open(f"{shared}/{name}").read().split('\n')[1:] if l.strip()]
    return [(float(r[1]), float(r[2]), float(r[3]), float(r[4])) for r in rows]
def write(name, sel, lx, ly):
    with open(f"{tmp}/{name}.csv", "w") as f:
        f.write("id,x,y,z,radius\n")
        for i, p in enumerate(sel): f.write(f"{i},{p[0]:.17g},{p[1]:.17g},{p[2]:.17g},{p[3]:.17g}\n")
    open(f"{tmp}/{name}.box", "w").write(f"{lx!r},{ly!r}")
def mirror(pts, L, nx, ny):
    out = []
    for a in range(nx):
        for b in range(ny):
            for (x, y, z, r) in pts:
                out.append((x if a == 0 else 2 * L - x, y if b == 0 else 2 * L - y, z, r))
    return out
p10 = load("settled_10k.csv"); L10 = 0.016
p50 = load("settled_50k.csv"); L50 = 0.036
for s in sizes:
    if s in ("1k", "5k"):
        n = 1000 if s == "1k" else 5000
        c = L10 * math.sqrt(n / len(p10))
        sel = [p for p in p10 if p[0] + p[3] <= c and p[1] + p[3] <= c]
        lx = max(p[0] + p[3] for p in sel); ly = max(p[1] + p[3] for p in sel)
        write(f"{s}_cut", sel, lx, ly)
    elif s == "10k": write("10k_settled", p10, L10, L10)
    elif s == "20k": write("20k_mirror", mirror(p10, L10, 2, 1), 2 * L10, L10)
    elif s == "50k": write("50k_settled", p50, L50, L50)
    elif s == "100k": write("100k_mirror", mirror(p50, L50, 2, 1), 2 * L50, L50)
    elif s == "200k": write("200k_mirror", mirror(p50, L50, 2, 2), 2 * L50, 2 * L50)
    else: sys.exit(f"unknown size {s}")
PY

median() { sort -g | awk '{a[NR]=$1} END {if (NR==0) print "nan"; else if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }
field() { sed -n "s/.*$1=\([^ ,]*\).*/\1/p" | tail -1; }

echo "## DEM scaling with N ($(date -u +%F\ %H:%M) UTC, $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg), $STEPS steps, median of $REPEATS, $GL)"
echo
echo "| N | packing | threads | wall (s) | sphere-steps/s | ns per sphere-step | contacts | ns per contact-step | rebuilds | max RSS (MB) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
: > "$TMP/fit"
for f in $(wc -l "$TMP"/*.csv | grep -v " total$" | sort -n | awk '{print $2}'); do  # by N
  name=$(basename "$f" .csv); box=$(cat "$TMP/$name.box"); nn=$(( $(wc -l < "$f") - 1 ))
  for T in $THREADS; do
    walls=(); out=""
    for r in $(seq "$REPEATS"); do
      out=$( { /usr/bin/time -f "RSS_KB=%M" "$GL" bench dem --packing "$f" --box "$box" --steps "$STEPS" \
               --timestep 5e-7 --threads "$T"; } 2>&1 )
      walls+=("$(echo "$out" | grep GRAINLAB_BENCH | field wall)")
    done
    w=$(printf '%s\n' "${walls[@]}" | median)
    c=$(echo "$out" | grep GRAINLAB_BENCH | field contacts)
    rb=$(echo "$out" | field rebuilds)
    rss=$(echo "$out" | field RSS_KB)
    echo "$nn $T $w $name" >> "$TMP/fit"
    awk -v n=$nn -v name=$name -v T=$T -v w=$w -v s=$STEPS -v c=$c -v rb=$rb -v rss=$rss 'BEGIN {
      printf "| %d | %s | %d | %.2f | %.3g | %.1f | %d | %.1f | %d | %.1f |\n",
        n, name, T, w, n*s/w, 1e9*w/(n*s), c, 1e9*w/(c*s), rb, rss/1024 }'
  done
done
echo
python3 - "$TMP/fit" <<'PY'
import sys, math
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
def fit(sel):
    if len(sel) < 2: return float('nan')
    xs = [math.log(float(r[0])) for r in sel]; ys = [math.log(float(r[2])) for r in sel]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
for T in sorted({r[1] for r in rows}):
    same = [r for r in rows if r[1] == T and not r[3].endswith("_cut")]
    allr = [r for r in rows if r[1] == T]
    print(f"Exponent b (wall ∝ N^b), {T} thread(s): {fit(same):.3f} over the settled/mirror packings "
          f"({', '.join(r[0] for r in same)}), {fit(allr):.3f} over all rows")
PY
