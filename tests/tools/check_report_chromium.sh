#!/usr/bin/env bash
# Opens an HTML report in headless Chromium (Debian `chromium`) and checks that every <img> loaded.
# Usage: check_report_chromium.sh REPORT.html [MIN_IMAGES]
# Exit: 0 all images rendered; 1 broken/missing images or no images; 77 Chromium absent (ctest SKIP).
set -euo pipefail
report="$(readlink -f "$1")"
min="${2:-1}"
browser="$(command -v chromium || command -v chromium-browser || true)"
if [[ -z "$browser" ]]; then echo "SKIP: chromium not installed (Debian package chromium)"; exit 77; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/check.html" <<HTML
<html><body><pre id="result">pending</pre>
<iframe id="f" src="file://$report" width="1200" height="900"></iframe>
<script>
window.addEventListener('load', function() {
  var d = document.getElementById('f').contentDocument;
  if (!d) { document.getElementById('result').textContent = 'RESULT noaccess'; return; }
  var imgs = d.images, bad = [];
  for (var i = 0; i < imgs.length; i++)
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad.push(imgs[i].getAttribute('src'));
  document.getElementById('result').textContent = 'RESULT images=' + imgs.length + ' broken=' + bad.length + ' [' + bad.join(',') + ']';
});
</script></body></html>
HTML
out="$(timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync --user-data-dir="$work/profile" \
  --allow-file-access-from-files --virtual-time-budget=10000 --dump-dom "file://$work/check.html" 2>/dev/null \
  | grep -o 'RESULT[^<]*' | head -n1 || true)"
echo "chromium: ${out:-no result}"
if [[ "$out" =~ images=([0-9]+)\ broken=0 ]] && (( BASH_REMATCH[1] >= min )); then exit 0; fi
exit 1
