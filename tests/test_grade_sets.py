"""The grader end to end on the five real exercise sets: the instructor's source (as if a
student had handed in the solutions) earns full marks, the release as handed out earns zero
with status ok, and the feedback holds no stored output of the instructor's run."""
import csv
import shutil
from pathlib import Path

import pytest

from rotlib.course import __main__ as course_cli
from rotlib.course.grade.exercise import load_set
from rotlib.course.release.write import ROOT

SETS = sorted(p.stem for p in (ROOT / "source").glob("*.ipynb"))


def test_there_are_five_sets():
    assert len(SETS) >= 5


@pytest.mark.parametrize("name", SETS)
def test_source_full_marks_release_zero(name, tmp_path):
    subs, out = tmp_path / "subs", tmp_path / "out"
    subs.mkdir()
    shutil.copyfile(ROOT / "source" / f"{name}.ipynb", subs / "solutions.ipynb")
    shutil.copyfile(ROOT / "release" / f"{name}.ipynb", subs / "handed_out.ipynb")
    assert course_cli.main(["grade", name, str(subs), "--out", str(out), "--jobs", "2"]) == 0
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    solutions, handed_out = rows["solutions"], rows["handed_out"]
    written = sum(w.points for w in load_set(name).written)
    assert solutions["status"] == "ok"   # full marks but for the written parts (by hand)
    assert float(solutions["total"]) == float(solutions["max"]) - written
    assert handed_out["status"] == "ok" and float(handed_out["total"]) == 0
    text = Path(out / "feedback" / "handed_out.md").read_text()
    assert "Not answered" in text and "Traceback" not in text
