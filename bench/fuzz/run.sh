#!/usr/bin/env bash
# Builds the libFuzzer targets (preset "fuzz": clang-14, ASan + UBSan) and runs each for a bounded
# time from seed corpora (bench/fuzz/make_seeds.py: small valid files + heads of ../shared ImageD11
# references). Results: $WORK/summary.md (executions, coverage, findings) and crash inputs under
# $WORK/artifacts. Exit status 1 when any target found a crash, leak, timeout or OOM.
#
#   bench/fuzz/run.sh [SECONDS_PER_TARGET (default 60)] [TARGET ...]
#   env: GRAINLAB_FUZZ_BUILD (build-fuzz), GRAINLAB_FUZZ_WORK ($BUILD/fuzz-work), GRAINLAB_FUZZ_JOBS (build -j)
#        GRAINLAB_SHARED_DIR (../shared), GRAINLAB_FUZZ_NOBUILD=1 (use the built executables as they are)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${GRAINLAB_FUZZ_BUILD:-$ROOT/build-fuzz}
SECS=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=(csv scan_csv model_toml diagnose_model experiment_json nrrd metaimage tiff raw imaged11 fusion_csv)
SHARED=${GRAINLAB_SHARED_DIR:-$ROOT/../shared}
WORK=${GRAINLAB_FUZZ_WORK:-$BUILD/fuzz-work}

if [ -z "${GRAINLAB_FUZZ_NOBUILD:-}" ]; then
  [ -f "$BUILD/build.ninja" ] || (cd "$ROOT" && cmake --preset fuzz -B "$BUILD")
  cmake --build "$BUILD" --target $(printf 'fuzz_%s ' "${TARGETS[@]}") ${GRAINLAB_FUZZ_JOBS:+-j "$GRAINLAB_FUZZ_JOBS"}
fi

mkdir -p "$WORK/artifacts" "$WORK/logs"
rm -rf "$WORK/seeds"
python3 "$ROOT/bench/fuzz/make_seeds.py" "$WORK/seeds" "$([ -d "$SHARED" ] && echo "$SHARED")"

maxlen() {
  case "$1" in
    tiff|nrrd|metaimage|raw) echo 8192 ;;
    imaged11) echo 4096 ;;
    *) echo 2048 ;;
  esac
}

SUMMARY="$WORK/summary.md"
{
  echo "# grainlab fuzz run $(date -u +%Y-%m-%dT%H:%MZ), ${SECS} s per target"
  echo
  echo "| target | executions | exec/s | coverage (edges) | features | corpus | result |"
  echo "|---|---|---|---|---|---|---|"
} > "$SUMMARY"
status=0
for t in "${TARGETS[@]}"; do
  exe="$BUILD/fuzz/fuzz_$t"
  corpus="$WORK/corpus/$t"
  mkdir -p "$corpus"
  log="$WORK/logs/$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$exe" "$corpus" "$WORK/seeds/$t" -max_total_time="$SECS" -max_len="$(maxlen "$t")" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$WORK/artifacts/$t-" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ncorp=$(find "$corpus" -type f | wc -l)
  if [ $rc -eq 0 ]; then res="no findings"; else
    res="FINDING (rc $rc): $(grep -m1 -E 'ERROR: (libFuzzer|AddressSanitizer|LeakSanitizer)|runtime error|internal error' "$log" | cut -c1-160 | tr '|' '/')"
    status=1
  fi
  echo "| $t | ${execs:-?} | ${rate:-?} | ${cov:-?} | ${ft:-?} | $ncorp | $res |" >> "$SUMMARY"
  echo "fuzz_$t: ${execs:-?} executions, $res"
done
ls "$WORK/artifacts" | sed 's/^/artifact: /' >> "$SUMMARY" || true
cat "$SUMMARY"
exit $status
