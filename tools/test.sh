#!/usr/bin/env bash
# The whole test suite, from a fresh clone: install the packages, check the formatting, then
# build and test the host (ASan + UBSan, assertions on), the host release build (tools,
# benchmarks, install), and the aarch64 cross build with its tests under qemu.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/check_format.sh
for preset in asan host-release aarch64; do
  echo "== $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset"
  ctest --preset "$preset" | tail -n 25
  test "${PIPESTATUS[0]}" -eq 0
done
