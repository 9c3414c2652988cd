#!/usr/bin/env bash
# Gradescope's setup: install the pinned environment and rotlib from the course checkout
# that the autograder zip unpacks into /autograder/source.
set -euo pipefail
apt-get update -q && apt-get install -y -q python3 python3-pip
cd /autograder/source
python3 -m pip install -q -r environment.txt
