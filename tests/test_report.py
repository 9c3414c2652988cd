"""The class report and ``merge``: contents, escaping, and merge equal to one run."""
import csv
import json
import re

import pytest

from rotlib.course import __main__ as course_cli
from rotlib.course.report import write_class_outputs
from rotlib.course.report.classreport import markdown, page, terminal_lines
from rotlib.course.report.summary import histogram, summarize

PARTS = ["compose_fixed", "my_zyz"]


def result(student, fixed, zyz, status="ok", mistakes=(None, None), seconds=1.0, **extra):
    parts = {"compose_fixed": {"points": fixed, "max": 2.0, "message": "", "notes": [],
                               "mistake": mistakes[0]},
             "my_zyz": {"points": zyz, "max": 5.0, "message": "", "notes": [],
                        "mistake": mistakes[1]}}
    return {"student": student, "set": "zyz_euler", "parts": parts, "total": fixed + zyz,
            "max": 7.0, "status": status, "problems": [], "seconds": seconds, **extra}


@pytest.fixture
def klass():
    return ([result(f"full{i}", 2, 5) for i in range(5)]
            + [result(f"post{i}", 0, 5, mistakes=("pre_post_swapped", None)) for i in range(3)]
            + [result("slowpoke", 2, 0, status="timed out in cell 7",
                      mistakes=(None, "timeout"), seconds=42.0),
               result("blank", 0, 0, mistakes=("not_answered", "not_answered")),
               result("victim", 0, 0, status="grader error: kernel did not start"),
               result("sly", 2, 0, mistakes=(None, "forbidden"),
                      integrity=["my_zyz: code that hides what it calls (exec)"])])


def test_summary_counts(klass):
    s = summarize("zyz_euler", PARTS, klass)
    assert s.students == 12 and len(s.totals) == 11   # the grader error is not a grade
    fixed, zyz = s.parts
    assert (fixed.full, fixed.graded) == (7, 11)
    assert fixed.mistakes[0][0] == "pre_post_swapped" and len(fixed.mistakes[0][2]) == 3
    assert fixed.mean == pytest.approx(14 / 11)
    assert {code for code, _, _ in zyz.mistakes} == {"timeout", "not_answered", "forbidden"}
    assert s.slowest[0][:2] == ("slowpoke", 42.0)
    assert s.grader_errors == [("victim", "grader error: kernel did not start")]
    assert s.integrity == [("sly", "my_zyz: code that hides what it calls (exec)")]


def test_histogram_bins():
    counts, edges = histogram([0, 3.5, 7, 7, 6.9], 7, bins=7)
    assert counts == [1, 0, 0, 1, 0, 0, 3] and edges[0] == 0 and edges[-1] == 7


def test_markdown_names_the_mistakes_and_students(klass):
    md = markdown(summarize("zyz_euler", PARTS, klass))
    line = next(ln for ln in md.splitlines() if "pre- and post-multiplication" in ln)
    assert "3 of 11" in line and "post0, post1, post2" in line
    assert "## Grader errors" in md and "victim" in md
    assert "Integrity notes" in md and "hides what it calls" in md
    assert "slowpoke: 42.0 s" in md


def test_html_is_self_contained(klass):
    html = page(summarize("zyz_euler", PARTS, klass))
    assert "<script" not in html.lower() and "http://" not in html.replace(
        "http://www.w3.org/2000/svg", "")
    assert html.count("<svg") == 2 and "pre- and post-multiplication" in html
    assert re.search(r"3 of 11", html)


def test_student_text_is_escaped():
    evil = result("x<script>alert(1)</script>", 0, 0,
                  status="NameError\n## my_zyz: 5 / 5\n**Total: 7 / 7**")
    s = summarize("zyz_euler", PARTS, [evil])
    html, md = page(s), markdown(s)
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "\n## my_zyz" not in md and "\\#\\# my_zyz" in md
    assert all("Total: 7" not in ln or ln.startswith("- ") for ln in md.splitlines())


def test_terminal_summary(klass):
    lines = terminal_lines(summarize("zyz_euler", PARTS, klass))
    assert lines[0].startswith("class: 11 graded, mean")
    assert "most common mistake: pre- and post-multiplication" in lines[1]
    assert "1 grader error" in lines[-1]


def _out(tmp_path, name, results):
    out = tmp_path / name
    (out / ".grades").mkdir(parents=True)
    (out / "feedback").mkdir()
    for r in results:
        (out / ".grades" / f"{r['student']}.json").write_text(
            json.dumps({"key": r["student"], "result": r}))
        (out / "feedback" / f"{r['student']}.md").write_text(f"feedback of {r['student']}")
    return out


def test_merge_equals_one_run(klass, tmp_path, capsys):
    graded = [r for r in klass if not r["status"].startswith("grader error")]
    single = tmp_path / "single"
    single.mkdir()
    write_class_outputs(single, "zyz_euler", PARTS, graded)
    a, b = _out(tmp_path, "a", graded[:6]), _out(tmp_path, "b", graded[6:])
    assert course_cli.main(["merge", str(a), str(b), "--out", str(tmp_path / "m")]) == 0
    merged = tmp_path / "m"
    for name in ("grades.csv", "report.md", "report.html"):
        assert (merged / name).read_text() == (single / name).read_text(), name
    assert len(list((merged / "feedback").glob("*.md"))) == len(graded)
    with open(merged / "grades.csv", newline="") as f:
        assert [r["student"] for r in csv.DictReader(f)] == sorted(r["student"] for r in graded)
    assert "11 students from 2 folders" in capsys.readouterr().err


def test_merge_refuses_what_is_not_an_output(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert course_cli.main(["merge", str(tmp_path / "empty"), "--out", str(tmp_path / "m")]) == 2
    assert "no saved results" in capsys.readouterr().err
    other = result("a", 1, 1)
    other["set"] = "rpy"
    a, b = _out(tmp_path, "a", [result("b", 1, 1)]), _out(tmp_path, "b", [other])
    assert course_cli.main(["merge", str(a), str(b), "--out", str(tmp_path / "m2")]) == 2
    assert "several sets" in capsys.readouterr().err


def test_adjust_is_applied_last_and_shown(klass, tmp_path, capsys):
    out = _out(tmp_path, "a", [r for r in klass if r["student"] in ("post0", "blank")])
    adjust = tmp_path / "adjust.csv"
    adjust.write_text("student,part,points,reason\npost0,compose_fixed,1.5,"
                      "\"the frames were right, one sign slipped\"\n")
    merged = tmp_path / "m"
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--adjust", str(adjust)]) == 0
    with open(merged / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["post0"]["compose_fixed"] == "1.5" and rows["post0"]["total"] == "6.5"
    assert rows["blank"]["total"] == "0"
    feedback = (merged / "feedback" / "post0.md").read_text()
    assert "Adjusted by your teacher from 0 to 1.5 points: the frames were right" in feedback
    from rotlib.course.grade.gradebook import Gradebook
    saved = Gradebook(merged / "gradebook.sqlite").results("zyz_euler")["post0"]
    assert saved["total"] == 5  # the stored grade stays as graded
    adjust.write_text("student,part,points,reason\npost0,compose_fixed,9,too many\n")
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--adjust", str(adjust)]) == 2
    assert "outside 0 to 2" in capsys.readouterr().err
    adjust.write_text("student,part,points,reason\nnobody,compose_fixed,1,x\n")
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--adjust", str(adjust)]) == 2
    assert "no submission of student 'nobody'" in capsys.readouterr().err


def test_lms_files_and_excel(klass, tmp_path):
    graded = [result("jose", 2, 5, status="ok"), result("ann", 0, 5)]
    out = _out(tmp_path, "a", graded)
    roster = tmp_path / "roster.csv"
    roster.write_text("student,name,email,sis_login_id,section\n"
                      "jose,José Núñez,jose@example.edu,jn12,Lab A\nann,Ann Lee,ann@example.edu,,\n",
                      encoding="utf-8")
    merged = tmp_path / "m"
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--roster", str(roster),
                            "--format", "canvas", "--format", "moodle", "--excel",
                            "--assignment", "ZYZ homework (4711)"]) == 0
    with open(merged / "canvas.csv", newline="", encoding="utf-8") as f:
        canvas = list(csv.reader(f))
    assert canvas[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section",
                         "ZYZ homework (4711)"]
    assert canvas[1] == ["Points Possible", "", "", "", "", "7"]
    assert ["Ann Lee", "", "", "ann", "", "5"] in canvas
    assert ["José Núñez", "", "", "jn12", "Lab A", "7"] in canvas
    with open(merged / "moodle.csv", newline="", encoding="utf-8") as f:
        moodle = list(csv.DictReader(f))
    ann = next(r for r in moodle if r["ID number"] == "ann")
    assert ann["Email address"] == "ann@example.edu" and ann["ZYZ homework (4711)"] == "5"
    assert ann["ZYZ homework (4711) feedback"] == "compose_fixed 0/2; my_zyz 5/5"
    raw = (merged / "grades-excel.csv").read_bytes()
    assert raw.startswith(b"\xef\xbb\xbfstudent,")
    assert raw[3:] == (merged / "grades.csv").read_bytes()


def test_late_work_is_flagged_and_penalised(tmp_path, capsys):
    on_time = result("early", 2, 5, submitted="2027-03-01T20:00:00+00:00")
    late = result("late", 2, 5, submitted="2027-03-03T01:00:00+00:00")        # 25 h late
    excused = result("excused", 2, 5, submitted="2027-03-03T01:00:00+00:00")  # own deadline
    out = _out(tmp_path, "a", [on_time, late, excused])
    roster = tmp_path / "roster.csv"
    roster.write_text("student,deadline\nearly,\nlate,\nexcused,2027-03-05T00:00+00:00\n")
    merged = tmp_path / "m"
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--roster", str(roster),
                            "--deadline", "2027-03-02T00:00+00:00", "--late-penalty", "0.1"]) == 0
    with open(merged / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["early"]["status"] == "ok" and rows["early"]["total"] == "7"
    assert rows["excused"]["status"] == "ok" and rows["excused"]["total"] == "7"
    assert rows["late"]["status"] == "ok"        # lateness is its own columns, to sort by
    assert (rows["late"]["late_hours"], rows["late"]["penalty"]) == ("25", "1.4")
    assert rows["late"]["total"] == rows["late"]["final"] == "5.6"   # 2 days: -20 %
    assert rows["late"]["my_zyz"] == "4" and rows["early"]["late_hours"] == ""
    assert "20 % of the points deducted" in (merged / "feedback" / "late.md").read_text()
    assert "## Late submissions (1)" in (merged / "report.md").read_text()
    assert course_cli.main(["merge", str(out), "--out", str(merged), "--deadline", "soon"]) == 2
    assert "not a date and time" in capsys.readouterr().err


def test_spreadsheet_cells_cannot_start_formulas(tmp_path):
    from rotlib.course.report.escape import cell
    assert [cell(x) for x in ("=cmd|' -C calc'!A0", "+1+1", "-2+3", "@SUM(1)", "alice")] == \
        ["'=cmd|' -C calc'!A0", "'+1+1", "'-2+3", "'@SUM(1)", "alice"]
    out = _out(tmp_path, "a", [result("=1+1", 2, 5)])
    assert course_cli.main(["merge", str(out), "--out", str(tmp_path / "m"),
                            "--format", "canvas"]) == 0
    assert "'=1+1," in (tmp_path / "m" / "grades.csv").read_text()
    assert "'=1+1," in (tmp_path / "m" / "canvas.csv").read_text()


def test_the_student_reads_no_exception_name_of_their_own():
    from rotlib.course.report.feedback import feedback_text, student_status
    assert student_status("Secret_0_12345 in cell 3; ZeroDivisionError in cell 5") == \
        "an exception of your own in cell 3; ZeroDivisionError in cell 5"
    assert student_status("syntax error in cell 4") == "syntax error in cell 4"
    text = feedback_text(result("x", 0, 0, status="Leak_hidden_0_5 in cell 7"))
    assert "Leak_hidden" not in text and "an exception of your own in cell 7" in text
