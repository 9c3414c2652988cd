#!/usr/bin/env bash
# Build the autograder zip for one exercise set, in the current folder:
#     exercises/gradescope/make_zip.sh zyz_euler [VISIBILITY]  ->  ./autograder-zyz_euler.zip
# VISIBILITY of the part tests on Gradescope: visible (default), hidden, after_due_date,
# after_published. SECRET_FILE: the class secret of a set with per-student numbers (the zip
# is the teacher's upload, never shown to students; Gradescope's submission metadata names
# the student whose numbers are drawn).
# The zip holds rotlib, environment.txt, pyproject.toml, setup.py and this set's source and release only (no
# other set's solutions, no per-student copies) and,
# at its top level, Gradescope's setup.sh and run_autograder.
set -euo pipefail
set_name="${1:?usage: make_zip.sh SET_NAME [VISIBILITY] [SECRET_FILE]}"
visibility="${2:-visible}"
secret="${3:-}"   # a set with per-student numbers: the class secret travels in the zip
case "$visibility" in visible|hidden|after_due_date|after_published) ;;
    *) echo "visibility is visible, hidden, after_due_date or after_published" >&2; exit 2;; esac
root="$(cd "$(dirname "$0")/../.." && pwd)"
test -f "$root/exercises/source/$set_name.ipynb" || { echo "no set $set_name" >&2; exit 2; }
stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
# only this set: no other set's solutions, no per-student copies, nothing uncommitted of others
mkdir -p "$stage/exercises/source" "$stage/exercises/release" "$stage/exercises/gradescope"
cp -r "$root/rotlib" "$root/environment.txt" "$root/pyproject.toml" "$root/setup.py" "$stage/"
cp "$root/exercises/source/$set_name.ipynb" "$stage/exercises/source/"
cp "$root/exercises/release/$set_name.ipynb" "$stage/exercises/release/" 2>/dev/null || true
cp "$root/exercises/gradescope/"* "$stage/exercises/gradescope/"
cp "$root/README.md" "$stage/" 2>/dev/null || true
cp "$root/exercises/gradescope/setup.sh" "$root/exercises/gradescope/run_autograder" "$stage/"
echo "$set_name" > "$stage/SET"
echo "$visibility" > "$stage/VISIBILITY"
if [ -n "$secret" ]; then cp "$secret" "$stage/SECRET"; fi
out="$PWD/autograder-$set_name.zip"
# no compiled files of this machine: setup.sh builds rotlib's C loop there (or goes without)
(cd "$stage" && find . -name __pycache__ -prune -exec rm -rf {} + && find . -name '*.so' -delete \
  && zip -qr "$out" .)
echo "wrote autograder-$set_name.zip"
