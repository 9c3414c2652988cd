"""rotlib is typed: inline hints on the public API, a ``py.typed`` marker shipped with the
package, and ``mypy --strict rotlib`` clean (rotlib/course excluded: pyproject.toml).

mypy runs in a subprocess with its cache in a temporary folder, so every run checks from
scratch (about 15 s of CPU).
"""

import inspect
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import rotlib
from rotlib import rigid, symbolic

ROOT = Path(__file__).resolve().parent.parent

pytest.importorskip("mypy")


@pytest.fixture(scope="module")
def mypy_run(tmp_path_factory):
    """One mypy run over rotlib and a caller's script (what its type checker sees)."""
    folder = tmp_path_factory.mktemp("mypy")
    user = folder / "user.py"
    user.write_text("import rotlib\nreveal_type(rotlib.matrix_to_zyz(rotlib.rotz(1.0)))\n")
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(folder / "cache"),
         "--no-error-summary", "rotlib", str(user)],
        cwd=ROOT, capture_output=True, text=True, timeout=240)


def test_mypy_strict_is_clean(mypy_run):
    assert mypy_run.returncode == 0, mypy_run.stdout + mypy_run.stderr
    assert "error:" not in mypy_run.stdout, mypy_run.stdout


def test_a_caller_gets_float_arrays(mypy_run):
    assert "user.py:2: note: Revealed type is" in mypy_run.stdout, mypy_run.stdout
    assert "numpy.float64" in mypy_run.stdout.split("Revealed type is", 1)[1], mypy_run.stdout


def _public_functions(module, names):
    for name in names:
        obj = getattr(module, name)
        if inspect.isfunction(obj):
            yield f"{module.__name__}.{name}", obj


PUBLIC = (list(_public_functions(rotlib, rotlib.__all__))
          + list(_public_functions(symbolic, [n for n in dir(symbolic) if not n.startswith("_")
                                              and getattr(getattr(symbolic, n), "__module__", "")
                                              == "rotlib.symbolic"]))
          + list(_public_functions(rigid, [n for n in dir(rigid) if not n.startswith("_")
                                           and getattr(getattr(rigid, n), "__module__", "")
                                           == "rotlib.rigid"])))


@pytest.mark.parametrize("name, fn", PUBLIC, ids=[name for name, _ in PUBLIC])
def test_public_function_is_annotated(name, fn):
    signature = inspect.signature(fn)
    unannotated = [p.name for p in signature.parameters.values()
                   if p.annotation is inspect.Parameter.empty]
    assert not unannotated, f"{name}: parameters without a type: {unannotated}"
    assert signature.return_annotation is not inspect.Signature.empty, f"{name}: no return type"


def test_py_typed_marker_is_shipped():
    assert (ROOT / "rotlib" / "py.typed").is_file()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in config["tool"]["setuptools"]["package-data"]["rotlib"]

