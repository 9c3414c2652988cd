#!/usr/bin/env bash
# Build the autograder zip for one exercise set, in the current folder:
#     exercises/gradescope/make_zip.sh zyz_euler [VISIBILITY]  ->  ./autograder-zyz_euler.zip
# VISIBILITY of the part tests on Gradescope: visible (default), hidden, after_due_date,
# after_published.
# The zip holds the course checkout (rotlib, exercises, environment.txt, pyproject.toml) and,
# at its top level, Gradescope's setup.sh and run_autograder.
set -euo pipefail
set_name="${1:?usage: make_zip.sh SET_NAME [VISIBILITY]}"
visibility="${2:-visible}"
case "$visibility" in visible|hidden|after_due_date|after_published) ;;
    *) echo "visibility is visible, hidden, after_due_date or after_published" >&2; exit 2;; esac
root="$(cd "$(dirname "$0")/../.." && pwd)"
test -f "$root/exercises/source/$set_name.ipynb" || { echo "no set $set_name" >&2; exit 2; }
stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
cp -r "$root/rotlib" "$root/exercises" "$root/environment.txt" "$root/pyproject.toml" "$stage/"
cp "$root/README.md" "$stage/" 2>/dev/null || true
cp "$root/exercises/gradescope/setup.sh" "$root/exercises/gradescope/run_autograder" "$stage/"
echo "$set_name" > "$stage/SET"
echo "$visibility" > "$stage/VISIBILITY"
out="$PWD/autograder-$set_name.zip"
(cd "$stage" && find . -name __pycache__ -prune -exec rm -rf {} + && zip -qr "$out" .)
echo "wrote autograder-$set_name.zip"
