#!/usr/bin/env bash
# Writes docs/images/grade-report.png, the screenshot of the HTML report that
# examples/grading/README.md shows: `shadepipe grade --format html` on the example's
# submissions that make a mistake and compile (so that the first scene on the page fails,
# with its heatmap), opened in headless Chromium (no network) at 1000 x 960.
#   scripts/report-screenshot.sh [SHADEPIPE]   (default build/server/shadepipe)
# Chromium's PNG is re-encoded with 6 bits per channel (the text and the renders look the
# same; the file shrinks from about 165 to 125 KB). Fails when it is over 150 KB (it is
# committed).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/server/shadepipe}"
browser="$(command -v chromium || command -v chromium-browser || true)"
[ -n "$browser" ] || { echo "report-screenshot: chromium is not installed" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
only=()
for s in gouraud_for_phong light_not_in_eye_space no_nl_gate pow_zero_zero unnormalized_normal; do
  only+=(--only "$s")
done
"$bin" grade examples/grading/assignment.json examples/grading/submissions -o "$work/out" -q \
  --format html "${only[@]}" >/dev/null

# Port 9 on loopback refuses: with every other name unresolvable, nothing leaves the machine.
"$browser" --headless --no-sandbox --disable-gpu --no-first-run --hide-scrollbars \
  --disable-background-networking --disable-component-update --disable-sync \
  --host-resolver-rules="MAP * ~NOTFOUND, EXCLUDE 127.0.0.1" --proxy-server=127.0.0.1:9 \
  --user-data-dir="$work/profile" --virtual-time-budget=10000 --window-size=1000,960 \
  --screenshot="$work/shot.png" "file://$work/out/report.html" 2>/dev/null

# tests/grading/report_check.py reads the PNG; 6 bits per channel, the Up filter where it
# helps, zlib level 9.
mkdir -p docs/images
python3 - "$work/shot.png" docs/images/grade-report.png <<'PY'
import struct, sys, zlib
sys.path.insert(0, "tests/grading")
from report_check import png_pixels

width, height, rows = png_pixels(open(sys.argv[1], "rb").read())
raw, prev = bytearray(), bytes(width * 3)
for row in rows:
    line = bytes(c & 0xFC for p in row for c in p[:3])
    up = bytes((a - b) & 255 for a, b in zip(line, prev))
    raw += b"\2" + up if sum(min(b, 256 - b) for b in up) < sum(line) else b"\0" + line
    prev = line


def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


with open(sys.argv[2], "wb") as out:
    out.write(b"\x89PNG\r\n\x1a\n"
              + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
              + chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + chunk(b"IEND", b""))
PY
size=$(stat -c %s docs/images/grade-report.png)
echo "report-screenshot: docs/images/grade-report.png, $((size / 1024)) KB"
[ "$size" -le $((150 * 1024)) ] || { echo "report-screenshot: over 150 KB" >&2; exit 1; }
