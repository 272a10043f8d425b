#!/usr/bin/env bash
# Zenith side by side with what a user would pick instead, on the same simulated frames, in one
# run, ours and the peer alternately frame by frame: centroiding vs SEP, identification vs
# astrometry.net solve-field (with and without the prior's position hint), calibration residuals
# vs astropy's fit_wcs_from_points and astrometry.net's SIP fit. Installs the peers
# (tools/setup.sh --compare), builds the host release, prints the table with ratios (ours /
# theirs) and the machine, and writes it to out/compare/table.md (raw numbers: results.json).
#   tools/compare.sh [FRAMES]    default 12 frames (a few minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-12}
bash tools/setup.sh --compare
cmake --preset host-release >/dev/null
build=build/host-release
cmake --build "$build" --target zenith zenith_compare_runner -j2
out=out/compare
work=$out/frames
rm -rf "$work"
mkdir -p "$work"
tools/compare/machine.sh "$build" > "$out/machine.txt"
# Debian's python3-sep and python3-astropy belong to the system interpreter.
/usr/bin/python3 -W ignore tools/compare/compare.py --zenith "$build/bin/zenith" \
  --runner "$build/bin/zenith_compare_runner" --catalog "$build/share/zenith/stars.zcat" \
  --camera tests/tools/data/truth_camera.json --work "$work" --out "$out" \
  --machine "$out/machine.txt" --frames "$frames"
