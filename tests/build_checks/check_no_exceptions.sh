#!/usr/bin/env bash
# Fails when a core library references the C++ exception runtime (__cxa_throw,
# __cxa_allocate_exception): the core is built with -fno-exceptions and must stay free of it.
set -euo pipefail
nm_tool=$1
shift
[ $# -gt 0 ] || { echo "no core archives given"; exit 1; }
status=0
for archive in "$@"; do
  hits=$("$nm_tool" -u -C "$archive" | grep -E '__cxa_throw|__cxa_allocate_exception' || true)
  if [ -n "$hits" ]; then
    echo "FAIL $archive references the exception runtime:"; echo "$hits"; status=1
  else
    echo "ok   $(basename "$archive")"
  fi
done
exit $status
