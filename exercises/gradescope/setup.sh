#!/usr/bin/env bash
# Gradescope's setup, for its Ubuntu 22.04 and 24.04 base images: a Python >= 3.11 (the pins
# need it; 22.04's python3 is 3.10) in a virtual environment of its own (24.04 refuses pip
# into the system Python, PEP 668), the pinned environment, and bubblewrap for the sandbox.
#
# AUTOGRADER_ROOT (default /autograder) rehearses it in a folder of your own;
# ROTLIB_AG_NO_APT=1 only says what apt-get would install; ROTLIB_AG_VENV=DIR uses an existing
# environment instead of creating $AUTOGRADER_ROOT/venv and installing into it.
set -euo pipefail
root="${AUTOGRADER_ROOT:-/autograder}"

usable() {  # a Python >= 3.11 that can make a venv
    "$1" -c 'import sys, ensurepip, venv; sys.exit(sys.version_info < (3, 11))' 2>/dev/null
}
pick_python() {
    for p in python3.13 python3.12 python3.11 python3; do
        if command -v "$p" >/dev/null && usable "$p"; then echo "$p"; return 0; fi
    done
    return 1
}

packages=()
command -v bwrap >/dev/null || packages+=(bubblewrap)
# the kernels' filter against new processes (rotlib/course/execute/nofork.py); used where it
# matches the venv's Python (24.04), else the grader's first line says it is missing
ls /usr/lib/python3/dist-packages/seccomp*.so >/dev/null 2>&1 || packages+=(python3-seccomp)
if [ -z "${ROTLIB_AG_VENV:-}" ] && ! pick_python >/dev/null; then
    if command -v python3 >/dev/null && python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
        packages+=(python3-venv)              # 24.04: python3.12 without ensurepip
    else
        packages+=(python3.11 python3.11-venv)  # 22.04: python3 is 3.10
    fi
fi
if [ ${#packages[@]} -gt 0 ]; then
    if [ -n "${ROTLIB_AG_NO_APT:-}" ]; then
        echo "setup: would apt-get install ${packages[*]}"
    else
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -q && apt-get install -y -q "${packages[@]}"
    fi
fi

if [ -n "${ROTLIB_AG_VENV:-}" ]; then
    ln -sfn "$ROTLIB_AG_VENV" "$root/venv"
else
    python="$(pick_python)"
    "$python" -m venv "$root/venv"
    cd "$root/source"
    # the [course] section of environment.txt: what grading needs (no test or bench tools)
    "$root/venv/bin/python" -m pip install -q -r <(sed -n '/^# \[course\]/,/^# \[test\]/p' environment.txt)
fi
"$root/venv/bin/python" -c "import rotlib.course.grade" && echo "setup: ready ($("$root/venv/bin/python" --version))"
