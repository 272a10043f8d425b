#!/usr/bin/env bash
# Builds zenith_bench (host-release preset), runs every benchmark with repetitions and writes
# the JSON to out/bench/bench.json, then prints the table of medians with their targets and
# the machine (also written to out/bench/table.md).
#   tools/bench.sh [REPETITIONS] [FILTER]    defaults: 5 repetitions, every benchmark
set -euo pipefail
cd "$(dirname "$0")/.."
repetitions=${1:-5}
filter=${2:-.}
build=build/host-release
out=out/bench
mkdir -p "$out"
cmake --preset host-release >/dev/null
cmake --build "$build" --target zenith_bench -j2
tools/compare/machine.sh "$build" > "$out/machine.txt"
"$build/tests/bench/zenith_bench" --benchmark_filter="$filter" \
  --benchmark_repetitions="$repetitions" --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/bench.json" --benchmark_out_format=json >/dev/null
/usr/bin/python3 tools/compare/bench_table.py "$out/bench.json" "$out/machine.txt" |
  tee "$out/table.md"
