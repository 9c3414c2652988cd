"""`import rotlib` stays light: the numeric core imports only numpy.

Checked in a fresh interpreter, since this test process has imported everything already.
"""

import json
import subprocess
import sys

import pytest

HEAVY = ["sympy", "matplotlib"]
OTHERS = ["scipy", "nbformat", "nbclient", "nbval", "IPython", "pytest", "hypothesis"]


def modules_after(statement):
    """Top-level module names in sys.modules after running `statement` in a new python."""
    code = f"{statement}; import sys, json; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    return {name.split(".")[0] for name in json.loads(out.splitlines()[-1])}


@pytest.fixture(scope="module")
def after_import():
    return modules_after("import rotlib; rotlib.rotx(0.1); rotlib.matrix_to_zyz(rotlib.rotz(1))")


@pytest.mark.parametrize("name", HEAVY)
def test_import_rotlib_does_not_import_sympy_or_matplotlib(after_import, name):
    assert name not in after_import


@pytest.mark.parametrize("name", OTHERS)
def test_core_imports_only_numpy(after_import, name):
    assert name not in after_import


def test_the_check_can_see_an_import():
    # the probe works: importing the symbolic twins does bring sympy in
    assert "sympy" in modules_after("import rotlib.symbolic")
    assert "numpy" in modules_after("import rotlib")
