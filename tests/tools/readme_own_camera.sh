#!/usr/bin/env bash
# README.md, "Use your own camera": its four commands, taken from the README as they stand (the
# indented lines after the heading), run on two real tetra3 frames (sky1.tiff, sky2.tiff) and
# three frames of a capped lens made here (16-bit TIFF: a level of 200 ADU with 3 ADU of noise
# and a few warm pixels): every step exits 0 and both frames are solved.
set -euo pipefail
zenith=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")  # the commands run in a work folder
root=$(cd "$(dirname "$0")/../.." && pwd)
if ! /usr/bin/python3 -c 'import PIL, numpy' 2>/dev/null; then
  echo "readme_own_camera: skipped: /usr/bin/python3 has no PIL and numpy (tools/setup.sh)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk '/^## Use your own camera/ { inside = 1; next }
     inside && /^## / { exit }
     inside && /^    / { print substr($0, 5); block = 1; next }
     inside && block { exit }' "$root/README.md" > "$work/commands.sh"
[[ $(grep -c . "$work/commands.sh") == 4 ]] || {
  echo "readme_own_camera: expected four commands in README.md, found:" >&2
  cat "$work/commands.sh" >&2
  exit 1
}
data=$root/tests/data/real/tetra3
cp "$data/2019-07-29T204726_Alt40_Azi-45_Try1.tiff" "$work/sky1.tiff"
cp "$data/2019-07-29T204726_Alt60_Azi135_Try1.tiff" "$work/sky2.tiff"
/usr/bin/python3 - "$work" <<'PY'
import sys
import numpy as np
from PIL import Image
rng = np.random.default_rng(16)
for k in (1, 2, 3):
    dark = rng.normal(200.0, 3.0, (768, 1024))
    dark[100, 200] += 400.0  # warm pixels of the sensor, in every frame
    dark[500, 700] += 900.0
    Image.fromarray(np.round(dark).astype(np.uint16)).save(f"{sys.argv[1]}/capped{k}.tiff")
PY
cd "$work"
zenith=$zenith bash -euo pipefail -x commands.sh
