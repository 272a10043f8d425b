#!/usr/bin/env bash
# The whole test suite, from a fresh clone: install the packages, check the formatting, build
# and test the host with ASan + UBSan (assertions on; the tools, the install layout and the
# CLI end to end included), the aarch64 and armhf (32-bit, with 64-bit time_t and off_t) cross
# builds with their tests under qemu, the Cortex-M7 core images (size printed, heap a link
# error, run under qemu-arm), and a bounded run of every libFuzzer target.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/check_format.sh
for preset in asan aarch64 armhf cortex-m7; do
  echo "== $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset"
  ctest --preset "$preset" | tail -n 25
  test "${PIPESTATUS[0]}" -eq 0
done
echo "== fuzz"
bash tools/fuzz.sh "${ZENITH_FUZZ_SECONDS:-20}"
