#!/usr/bin/env bash
# Fails when a document of the repository names a file that is not there, so that a new reader
# can follow every link. Checked: README.md, docs/*.md and every other Markdown file of the
# repository (module READMEs, formats, protocols). In each, every relative Markdown link
# [text](path) must resolve from the document's folder, and every backquoted repository path
# (`firmware/PROTOCOL.md`: a path under one of the repository's top-level folders or under a
# folder beside the document, or a *.md name) must resolve from the repository root or the
# document's folder. Web links, anchors, globs, placeholders (*, <, {, ...) and absolute or ../
# paths in backquotes (places on a machine) are not repository paths and are skipped.
# Usage: check_document_links.sh ROOT
set -euo pipefail
root=$1
python3 - "$root" <<'PY'
import os, re, subprocess, sys

root = os.path.abspath(sys.argv[1])
try:
    listed = subprocess.run(["git", "-C", root, "ls-files", "--cached", "--others",
                             "--exclude-standard"], check=True, capture_output=True,
                            text=True).stdout.split("\n")
except (OSError, subprocess.CalledProcessError):
    listed = [os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root)
              for f in fs]
documents = sorted(f for f in listed if f.endswith(".md") and not f.startswith(("build/", "out/"))
                   and os.path.isfile(os.path.join(root, f)))
top_level = {d for d in os.listdir(root) if os.path.isdir(os.path.join(root, d))
             and not d.startswith(".") and d not in ("build", "out")}

link = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
code = re.compile(r"`([^`\s]+)`")
placeholder = re.compile(r"[*<>{}$|]|\.\.\.")

def exists(path):
    return os.path.exists(os.path.normpath(path))

failures = []
for doc in documents:
    folder = os.path.dirname(os.path.join(root, doc))
    in_code_block = False
    for number, line in enumerate(open(os.path.join(root, doc), encoding="utf-8"), 1):
        if line.lstrip().startswith("```"):
            in_code_block = not in_code_block
        if in_code_block or line.startswith("    "):
            continue  # code blocks show commands and output, not links
        for target in link.findall(line):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue
            path = target.split("#", 1)[0]
            if path and not exists(os.path.join(folder, path)):
                failures.append(f"{doc}:{number}: link ({target}) does not resolve")
        for text in code.findall(line):
            text = text.rstrip(".,;:")
            # Absolute and ../ paths in backquotes are places on a machine (the installed
            # tree, a program's folder), not files of the repository.
            if placeholder.search(text) or text.startswith(("/", "~", "-", "..")) or "=" in text:
                continue
            first = text.split("/", 1)[0]
            if doc.count("/") == 0 and first in ("build", "out"):
                continue  # build outputs in the tree, not files of the repository
            looks_like_path = ("/" in text and (first in top_level or
                                                os.path.isdir(os.path.join(folder, first)))) or \
                              (text.endswith(".md") and "/" not in text)
            if not looks_like_path:
                continue
            if not (exists(os.path.join(root, text)) or exists(os.path.join(folder, text))):
                failures.append(f"{doc}:{number}: `{text}` is not a file of the repository")

for f in failures:
    print("FAIL " + f)
print(f"{len(documents)} documents checked, {len(failures)} broken links")
sys.exit(1 if failures else 0)
PY
