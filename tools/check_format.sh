#!/usr/bin/env bash
# Fails when a C++ source differs from .clang-format (clang-format --dry-run -Werror).
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files --cached --others --exclude-standard -- \
  'calib/*.h' 'calib/*.cpp' 'catalog/*.h' 'catalog/*.cpp' 'hal/*.h' 'hal/*.cpp' \
  'firmware/*.h' 'firmware/*.cpp' 'tools/*.h' 'tools/*.cpp' 'tests/*.h' 'tests/*.cpp')
clang-format --dry-run -Werror "${files[@]}"
echo "format ok (${#files[@]} files)"
