#!/usr/bin/env bash
# Fails when a module includes a project header it may not use. The allowed directions
# (DEVELOPERS.md): calib -> nothing; hal -> nothing; catalog -> calib;
# firmware, tools -> calib, catalog, hal. System and library headers (<...>) are not checked.
set -euo pipefail
root=$1
status=0
check() {
  local module=$1 allowed=$2
  # The layout is fixed: a module folder that is not there is a failure, not a pass.
  if [ ! -d "$root/$module" ]; then
    echo "FAIL $module/: no such module folder under $root"; status=1
    return 0
  fi
  while IFS= read -r line; do
    file=${line%%:*}
    inc=$(sed -E 's/.*#include "([^/"]+)\/.*/\1/' <<<"$line")
    if ! grep -qw "$inc" <<<"$allowed"; then
      echo "FAIL ${file#$root/}: includes \"$inc/...\" (allowed: $allowed)"; status=1
    fi
  done < <(grep -rHE '^#include "[^"]+/' "$root/$module" --include='*.h' --include='*.cpp' || true)
}
check calib "calib"
check hal "hal"
check catalog "calib catalog"
check firmware "calib catalog hal firmware"
check tools "calib catalog hal firmware tools"
[ $status -eq 0 ] && echo "module dependencies ok"
exit $status
