#!/usr/bin/env bash
# Fails when a shipped file points into the reference folder outside the repository, which a
# clone does not have: the repository must stand alone, and its documents are in docs/.
# outside-reference-ok: this check has to name what it looks for:
# the `shared/` tree beside the repository. Every file of the repository is searched (tracked and untracked
# but not ignored, outside .git, build/ and out/). A hit is allowed only in a test under tests/
# whose line, or the line before it, says why with "outside-reference-ok: <reason>".
# Usage: check_no_outside_references.sh ROOT
set -euo pipefail
root=$1
cd "$root"
# Spelled in two pieces so that this script does not match itself.
needle="shared""/"
if git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  files() { git ls-files -z --cached --others --exclude-standard; }
else
  files() { find . -path ./.git -prune -o -path ./build -prune -o -path ./out -prune \
    -o -type f -print0; }
fi
status=0
while IFS= read -r -d '' file; do
  file=${file#./}
  case $file in build/* | out/*) continue ;; esac
  [ -f "$file" ] || continue
  while IFS= read -r hit; do
    line=${hit%%:*}
    if [[ $file == tests/* ]]; then
      previous=$((line > 1 ? line - 1 : 1))
      if sed -n "${previous},${line}p" "$file" | grep -qE 'outside-reference-ok: *[^ ]'; then
        continue
      fi
    fi
    echo "FAIL $file:$hit"
    status=1
  done < <(grep -nIF -- "$needle" "$file" || true)
done < <(files)
if [ $status -ne 0 ]; then
  echo "the lines above point outside the repository: link the page in docs/ instead (or, in a"
  echo "test that must name it, say why with 'outside-reference-ok: <reason>' on or above the line)"
else
  echo "no references outside the repository"
fi
exit $status
