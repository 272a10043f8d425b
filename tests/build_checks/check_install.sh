#!/usr/bin/env bash
# Installs the build tree into a temporary prefix and checks the layout: programs under bin/,
# the default catalog and pattern database under share/zenith/.
set -euo pipefail
build_dir=$1
shift
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build_dir" --prefix "$prefix" >/dev/null
status=0
for f in "$@"; do
  if [ -e "$prefix/$f" ]; then echo "ok   $f"; else echo "FAIL $f is not installed"; status=1; fi
done
exit $status
