"""Written answers: collected in written.csv, graded by hand, merged with --manual."""
import csv
import json
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from rotlib.course import __main__ as course_cli
from rotlib.course.author.written import collect_answers, written_parts

SETUP = "import numpy as np\nimport rotlib as rl\nfrom rotlib.course.checks import check_matrix"
ANSWER = ("# ANSWER fixed\nR_a = None\n### BEGIN SOLUTION\nR_a = rl.rotz(0.5) @ rl.rotx(0.4)\n"
          "### END SOLUTION")
CHECK = '# CHECK fixed 2\ncheck_matrix(R_a, steps=[("x", 0.4, "current"), ("z", 0.5, "fixed")])'
PROMPT = "Why does a fixed-axis step pre-multiply?"
WRITTEN = "<!-- WRITTEN why_fixed 3 -->\n*Your answer (double-click to edit):*"


def source():
    cells = [new_markdown_cell("# Tiny set"), new_code_cell(SETUP), new_code_cell(ANSWER),
             new_code_cell(CHECK), new_markdown_cell(PROMPT), new_markdown_cell(WRITTEN)]
    for i, c in enumerate(cells):
        c["id"] = f"w-{i}"
    return new_notebook(cells=cells)


def student(text=None, solved=True):
    nb = source()
    nb.cells[2].source = "# ANSWER fixed\n" + ("R_a = rl.rotz(0.5) @ rl.rotx(0.4)" if solved
                                               else "R_a = None")
    if text is not None:
        nb.cells[5].source = WRITTEN + "\n" + text
    return nb


def test_parts_and_answers_are_found():
    parts = written_parts(source())
    assert [(p.id, p.points) for p in parts] == [("why_fixed", 3.0)]
    assert collect_answers(student("Because R_0 = R R_1 ..."), parts) == {
        "why_fixed": "Because R_0 = R R_1 ..."}
    assert collect_answers(student(), parts) == {"why_fixed": ""}
    nb = student("kept by its cell id")
    nb.cells[5].source = "kept by its cell id"   # the role line deleted
    assert collect_answers(nb, parts) == {"why_fixed": "kept by its cell id"}
    with pytest.raises(ValueError, match="malformed WRITTEN"):
        written_parts(new_notebook(cells=[new_markdown_cell("<!-- WRITTEN why -->")]))


def _write_rows(path, rows):
    """The teacher's filled-in copy of written.csv."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_collect_grade_by_hand_and_merge(tmp_path):
    src, subs, out = tmp_path / "tiny.ipynb", tmp_path / "subs", tmp_path / "out"
    nbformat.write(source(), src)
    subs.mkdir()
    nbformat.write(student("A fixed axis is an axis of frame 0, so the new rotation acts "
                           "first: R = R_new R."), subs / "ana.ipynb")
    nbformat.write(student(solved=False), subs / "ben.ipynb")
    common = ["grade", "tiny", str(subs), "--out", str(out), "--source", str(src)]
    assert course_cli.main(common) == 0
    written = _rows(out / "written.csv")
    assert [(r["student"], r["part"], r["points"]) for r in written] == [
        ("ana", "why_fixed", ""), ("ben", "why_fixed", "")]
    assert written[0]["answer"].startswith("A fixed axis")
    grades = {r["student"]: r for r in _rows(out / "grades.csv")}
    assert grades["ana"]["why_fixed"] == "0" and grades["ana"]["max"] == "5"
    assert "Awaiting your teacher's grade" in (out / "feedback" / "ana.md").read_text()
    # the teacher fills in the file and merges it
    written[0]["points"], written[0]["comment"] = "2.5", "Right idea; say which frame R_new is in."
    manual = _write_rows(tmp_path / "manual.csv", written)
    assert course_cli.main(common + ["--manual", str(manual)]) == 0
    grades = {r["student"]: r for r in _rows(out / "grades.csv")}
    assert grades["ana"]["why_fixed"] == "2.5" and grades["ana"]["total"] == "4.5"
    assert "Right idea; say which frame" in (out / "feedback" / "ana.md").read_text()
    assert "why_fixed | 3 | 1.25" in (out / "report.md").read_text()
    # written.csv kept the teacher's points ...
    (out / "written.csv").write_text(manual.read_text(encoding="utf-8"), encoding="utf-8")
    assert course_cli.main(common) == 0
    assert _rows(out / "written.csv")[0]["points"] == "2.5"
    # ... until the answer changes: a resubmission is graded by hand again
    nbformat.write(student("Another answer."), subs / "ana.ipynb")
    assert course_cli.main(common) == 0
    row = _rows(out / "written.csv")[0]
    assert row["answer"] == "Another answer." and row["points"] == "" and row["comment"] == ""


def test_a_notebook_of_another_set_beside_written_parts(tmp_path):
    """A wrong-set notebook (no written answers at all) gets a row like everyone else."""
    src, subs, out = tmp_path / "tiny.ipynb", tmp_path / "subs", tmp_path / "out"
    nbformat.write(source(), src)
    subs.mkdir()
    nbformat.write(student("An answer."), subs / "ana.ipynb")
    (subs / "max.ipynb").write_bytes(
        (Path(__file__).resolve().parents[1] / "exercises" / "release" / "zyz_euler.ipynb")
        .read_bytes())
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source",
                            str(src)]) == 0
    grades = {r["student"]: r for r in _rows(out / "grades.csv")}
    assert grades["max"]["status"] == "not the tiny set" and grades["max"]["why_fixed"] == "0"


def test_rows_without_written_answers_after_rows_with_them():
    """apply_manual in either order of the results: an ungraded row after a graded one gets
    the blank written parts too (a loop variable once shadowed the blank default, so the
    grader crashed with KeyError on grades.csv whenever the wrong-set row came second)."""
    from rotlib.course.grade.manual import apply_manual
    graded = {"student": "ana", "parts": {"p1": {"points": 1.0, "max": 1.0}}, "total": 1.0,
              "max": 1.0, "written": {"w": {"text": "An answer.", "max": 2.0}}}
    ungraded = {"student": "max", "parts": {"p1": {"points": 0.0, "max": 1.0}}, "total": 0.0,
                "max": 1.0}
    for order in (("ana", "max"), ("max", "ana")):
        rows = {"ana": graded, "max": ungraded}
        out = apply_manual({k: rows[k] for k in order}, {})
        assert set(out["max"]["parts"]) == {"p1", "w"} and out["max"]["max"] == 3.0


def test_hand_grades_stay_without_manual_and_multiline_answers_keep_them(tmp_path):
    src, subs, out = tmp_path / "tiny.ipynb", tmp_path / "subs", tmp_path / "out"
    nbformat.write(source(), src)
    subs.mkdir()
    nbformat.write(student("First line,\nsecond line; =1+1 is not a formula here."),
                   subs / "ana.ipynb")
    common = ["grade", "tiny", str(subs), "--out", str(out), "--source", str(src)]
    assert course_cli.main(common) == 0
    rows = _rows(out / "written.csv")
    rows[0]["points"], rows[0]["comment"] = "3", "Good."
    filled = _write_rows(tmp_path / "filled.csv", rows)
    assert course_cli.main(common + ["--manual", str(filled)]) == 0
    assert course_cli.main(common) == 0                  # later run, no --manual
    grades = {r["student"]: r for r in _rows(out / "grades.csv")}
    assert grades["ana"]["why_fixed"] == "3" and grades["ana"]["total"] == "5"
