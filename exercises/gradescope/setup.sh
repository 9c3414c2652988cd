#!/usr/bin/env bash
# Gradescope's setup: install the pinned environment and rotlib from the course checkout
# that the autograder zip unpacks into /autograder/source. bubblewrap gives each student's
# kernel its own namespaces and user (README, "What you can trust"); where the container
# does not allow it the grader falls back to Landlock and says so in its output.
set -euo pipefail
apt-get update -q && apt-get install -y -q python3 python3-pip bubblewrap
cd /autograder/source
python3 -m pip install -q -r environment.txt
