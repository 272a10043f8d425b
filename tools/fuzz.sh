#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/) with clang in build/fuzz and runs each one for a
# bounded time from its seed corpus. Usage: tools/fuzz.sh [seconds per target, default 30].
# Fails when a fuzzer finds a crash, a sanitizer report or a broken invariant.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_COMPILER=clang++ -DZENITH_BUILD_FUZZERS=ON \
  -DZENITH_BUILD_TOOLS=OFF -DZENITH_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/fuzz --target zenith_fuzzers -j2
# The longest input each target's mutations may grow to, bytes (a FITS file is at least two
# 2880-byte blocks; the catalog fuzzer fixes the CRCs of images up to 4096 bytes; a flash image
# whose six blocks each hold a whole 256-byte calibration record is 1680 bytes).
declare -A max_len=([nmea_fuzzer]=256 [command_fuzzer]=256 [store_fuzzer]=2048
  [pgm_fuzzer]=1024 [fits_fuzzer]=11520 [catalog_fuzzer]=4096)
for fuzzer in nmea_fuzzer command_fuzzer store_fuzzer pgm_fuzzer fits_fuzzer catalog_fuzzer; do
  echo "== $fuzzer (${seconds} s)"
  work=build/fuzz/corpus/$fuzzer
  mkdir -p "$work"
  status=0
  "build/fuzz/tests/fuzz/$fuzzer" -max_total_time="$seconds" -max_len="${max_len[$fuzzer]}" -timeout=10 \
    -print_final_stats=1 -artifact_prefix="build/fuzz/$fuzzer-" \
    "$work" "tests/fuzz/corpus/$fuzzer" >"build/fuzz/$fuzzer.log" 2>&1 || status=$?
  grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ +DONE|SUMMARY)' \
    "build/fuzz/$fuzzer.log" || true
  if [ "$status" -ne 0 ]; then
    tail -n 40 "build/fuzz/$fuzzer.log"
    echo "$fuzzer failed (log: build/fuzz/$fuzzer.log)"
    exit 1
  fi
done
echo "fuzz ok"
