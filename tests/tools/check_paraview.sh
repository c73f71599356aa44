#!/usr/bin/env bash
# Opens every output named in SPEC.json with ParaView's own Python (pvbatch under xvfb-run), checks
# arrays and time steps, renders PNGs and checks they are not blank (tests/paraview/check_outputs.py).
# Usage: check_paraview.sh RUN_DIR SPEC.json
# Exit: 0 pass; 1 fail; 77 ParaView absent (ctest SKIP, with the reason printed).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
run_dir="$1"; spec="$2"
pvbatch="$(command -v pvbatch || true)"
if [[ -z "$pvbatch" ]]; then echo "SKIP: pvbatch not found (Debian package paraview)"; exit 77; fi
cache="${GRAINLAB_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/grainlab}"
pvpy="${GRAINLAB_PV_PYTHON:-$cache/paraview-python/root/usr/lib/python3/dist-packages}"
if [[ ! -d "$pvpy/paraview" ]]; then
  if python3 -c "import paraview" 2>/dev/null; then pvpy=""; else
    echo "SKIP: ParaView Python modules not found (run scripts/setup, which unpacks python3-paraview into $cache)"; exit 77
  fi
fi
xvfb="$(command -v xvfb-run || true)"
if [[ -z "$xvfb" ]]; then echo "SKIP: xvfb-run not found (Debian package xvfb)"; exit 77; fi
export PYTHONPATH="${pvpy}${PYTHONPATH:+:$PYTHONPATH}"
# pvbatch aborts at exit in some builds after a successful script; trust the script's own verdict line
log="$(mktemp)"
# 24-bit screen (xvfb-run's default is 8-bit, which some GLX visual choices refuse); one retry when
# pvbatch dies before checking anything (a display that was not ready), never when a check failed.
run_checks() {
  timeout 300 "$xvfb" -a -s "-screen 0 1280x1024x24" "$pvbatch" --force-offscreen-rendering \
    "$here/../paraview/check_outputs.py" "$run_dir" "$spec" >"$log" 2>&1
}
set +e
run_checks
rc=$?
if [[ $rc -ne 0 ]] && ! grep -qE "^(OK|FAIL) " "$log"; then
  echo "pvbatch exited with $rc before any check; retrying once"
  sleep 2
  run_checks
  rc=$?
fi
set -e
grep -E "^(OK|FAIL) " "$log" || true
if grep -q "^FAIL " "$log"; then tail -n 20 "$log"; rm -f "$log"; exit 1; fi
if ! grep -q "^ALL-OK" "$log"; then echo "pvbatch did not finish the checks (rc=$rc)"; tail -n 30 "$log"; rm -f "$log"; exit 1; fi
rm -f "$log"
exit 0
