"""Load does not change a grade: the same notebooks graded on a quiet machine and beside busy
processes get the same grades.csv.

Budgets are CPU seconds of the kernel, so a correct but slow function is judged by the work it
does, not by the machine's load. The busy processes are two per core, each started in a
session of its own (``setsid``): Linux shares the CPU between sessions first, so busy loops of
one session would barely slow the grader's; one session each is the load a shared machine has.
The corpus is the agreement corpus (tests/test_agreement.py) of the sets with function parts
that run many calls: every classic mistake, the tricks, a correct function near its budget.
"""
import csv
import os
import subprocess
import sys

import nbformat
import pytest

from test_agreement import corpus, notebook

SETS = ("zyz_euler", "composition")


def grade(name, folder, out):
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", name, str(folder),
                           "--out", str(out), "--jobs", str(os.cpu_count() or 1)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    with open(out / "grades.csv", newline="", encoding="utf-8") as f:
        return {row["student"]: row for row in csv.DictReader(f)}


@pytest.mark.slow
@pytest.mark.parametrize("name", SETS)
def test_the_same_grades_idle_and_under_load(name, tmp_path):
    folder = tmp_path / "subs"
    folder.mkdir()
    _, subs = corpus(name)
    for student, answers in subs.items():
        nbformat.write(notebook(name, answers), folder / f"{student}.ipynb")
    idle = grade(name, folder, tmp_path / "idle")
    busy = [subprocess.Popen(["setsid", sys.executable, "-c", "while True: pass"])
            for _ in range(2 * (os.cpu_count() or 1))]
    try:
        loaded = grade(name, folder, tmp_path / "loaded")
    finally:
        for p in busy:
            p.kill()
            p.wait()
    assert set(loaded) == set(idle) == set(subs)
    for student in subs:
        keep = {k: v for k, v in idle[student].items() if k != "seconds"}
        assert {k: loaded[student][k] for k in keep} == keep, student
