#!/usr/bin/env bash
# The main job, simulated end to end: a factory calibration of a sensor on a level base at the
# seed paper's site and time. Installs the packages, builds the host release, then runs each
# stage that exists and says plainly which stages are not built yet.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset host-release >/dev/null
cmake --build --preset host-release
bin=build/host-release/tools/zenith/zenith
out=build/demo
mkdir -p "$out"

if [ ! -x "$bin" ]; then
  echo "demo: the zenith CLI is not built yet; nothing of the calibration pipeline can run."
  echo "demo: what exists is tested by tools/test.sh."
  exit 1
fi
has() { "$bin" "$1" --help >/dev/null 2>&1; }

if has catalog; then
  echo "== on-board catalog"
  "$bin" catalog info
fi
for stage in simulate calibrate attitude; do
  has "$stage" || { echo "demo: 'zenith $stage' is not built yet; the demo stops here."; exit 1; }
done
