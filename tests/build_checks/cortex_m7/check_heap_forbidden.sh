#!/usr/bin/env bash
# Builds a target that allocates and passes only when its link fails on the forbidden heap
# (no_heap.cpp), so that a link error of another kind, or a link that succeeds, is a failure.
# Usage: check_heap_forbidden.sh CMAKE BUILD_DIR TARGET
set -uo pipefail
cmake=$1 build_dir=$2 target=$3
output=$("$cmake" --build "$build_dir" --target "$target" 2>&1)
status=$?
if [ "$status" -eq 0 ]; then
  echo "$target linked although it allocates: the heap is not forbidden"
  exit 1
fi
if ! grep -q "undefined reference to .zenith_heap_is_forbidden_in_the_core" <<<"$output"; then
  echo "$output"
  echo "$target failed to build, but not on the forbidden heap"
  exit 1
fi
grep -m 3 "zenith_heap_is_forbidden_in_the_core" <<<"$output"
echo "$target: the allocation is a link error, as it must be"
