#!/usr/bin/env bash
# Prints the machine a measurement ran on, one "key: value" per line: CPU model, cores, load
# average (1, 5, 15 min), kernel, compiler, date (UTC). Sourced by tools/bench.sh and
# tools/compare.sh; $1 is the build directory (its compiler is reported).
set -euo pipefail
build=${1:-}
cpu=$(grep -m1 '^model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
compiler=unknown
if [ -n "$build" ] && [ -f "$build/CMakeCache.txt" ]; then
  cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
  compiler=$("$cxx" --version | head -1)
fi
echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo "cpu: $cpu"
echo "cores: $(nproc)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "kernel: $(uname -sr)"
echo "compiler: $compiler"
