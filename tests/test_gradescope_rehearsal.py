"""Gradescope's autograder rehearsed end to end in a fake /autograder tree.

The zip's content (as make_zip.sh lays it out) goes to ROOT/source, setup.sh runs with
AUTOGRADER_ROOT=ROOT (without apt-get, on this test's own environment instead of a fresh
venv), then run_autograder grades ROOT/submission into ROOT/results/results.json.
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import fake_container

PROJECT = Path(__file__).resolve().parents[1]
GRADESCOPE = PROJECT / "exercises" / "gradescope"


def fake_root(tmp_path, set_name, visibility):
    root = tmp_path / "autograder"
    source = root / "source"
    source.mkdir(parents=True)
    for name in ("rotlib", "exercises"):
        shutil.copytree(PROJECT / name, source / name,
                        ignore=shutil.ignore_patterns("__pycache__", ".ipynb_checkpoints", "*.so"))
    for name in ("environment.txt", "pyproject.toml", "setup.py"):
        shutil.copyfile(PROJECT / name, source / name)
    for name in ("setup.sh", "run_autograder"):
        shutil.copyfile(GRADESCOPE / name, source / name)
    (source / "SET").write_text(set_name + "\n")
    (source / "VISIBILITY").write_text(visibility + "\n")
    (root / "submission").mkdir()
    (root / "results").mkdir()
    return root


def test_setup_and_run_autograder_in_a_fake_root():
    wrap = fake_container.prefix()   # Gradescope's container: a Python every user may run
    if wrap is None:
        pytest.skip("no container-like view can be made here (needs root and bubblewrap)")
    with fake_container.open_folder() as folder:   # as /autograder: the kernel's uid gets in
        rehearse(folder, wrap)


def rehearse(tmp_path, wrap):
    root = fake_root(tmp_path, "zyz_euler", "after_due_date")
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "ROTLIB_AG_NO_APT": "1",
           "ROTLIB_AG_VENV": sys.prefix}
    setup = subprocess.run(["bash", str(root / "source" / "setup.sh")], env=env,
                           capture_output=True, text=True, timeout=120)
    assert setup.returncode == 0, setup.stderr
    assert "setup: ready (Python 3." in setup.stdout
    # two notebooks: the one named like the set is graded, and the results say so
    release = PROJECT / "exercises" / "release" / "zyz_euler.ipynb"
    shutil.copyfile(release, root / "submission" / "zyz_euler.ipynb")
    scratch = json.loads(release.read_text())
    scratch["cells"] = scratch["cells"] * 3   # bigger: the largest would win otherwise
    for i, cell in enumerate(scratch["cells"]):
        cell["id"] = f"scratch-{i}"
    (root / "submission" / "scratch.ipynb").write_text(json.dumps(scratch))
    shutil.copyfile(GRADESCOPE / "run_autograder", root / "run_autograder")
    run = subprocess.run(wrap + ["bash", str(root / "run_autograder")], env=env, capture_output=True,
                         text=True, timeout=240)
    assert run.returncode == 0, run.stderr
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 and results["tests"]
    assert {t["visibility"] for t in results["tests"]} == {"after_due_date"}
    assert results["visibility"] == "visible"
    assert "Graded notebook: zyz_euler.ipynb." in results["output"]
    assert all(t["status"] == "failed" for t in results["tests"])
