"""A class is one folder: class.toml, gradebook.sqlite, and the files written from it.

No kernel runs here: results are stored in gradebooks directly, as grade stores them.
"""
import csv
import sqlite3
import zipfile
from datetime import datetime, timezone

import pytest

from rotlib.course import __main__ as course_cli
from rotlib.course.grade import classdir, submissions
from rotlib.course.grade.gradebook import SCHEMA_V1, VERSION, Gradebook
from rotlib.course.grade.options import Options

PARTS = ["compose_fixed", "my_zyz"]


def result(student, fixed, zyz, status="ok", **extra):
    parts = {"compose_fixed": {"points": fixed, "max": 2.0, "message": "", "notes": [],
                               "mistake": None},
             "my_zyz": {"points": zyz, "max": 5.0, "message": "", "notes": [], "mistake": None}}
    return {"student": student, "set": "zyz_euler", "parts": parts, "total": fixed + zyz,
            "max": 7.0, "status": status, "problems": [], **extra}


def rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


def shard(folder, results, settings=None):
    """A grade output folder with its gradebook, as `grade` leaves it."""
    book = Gradebook(folder / "gradebook.sqlite")
    for r in results:
        book.save("zyz_euler", r["student"], f"key-{r['student']}", r, digest="d")
    book.record_settings("zyz_euler", settings or {"grader": "1", "set_digest": "x",
                                                   "options": "o", "deadline": None,
                                                   "late_penalty": 0.0})
    return book


# -- class.toml ---------------------------------------------------------------------------------

def test_init_writes_a_commented_class_file_that_loads(tmp_path, capsys):
    folder = tmp_path / "klass"
    assert course_cli.main(["init", str(folder)]) == 0
    text = (folder / "class.toml").read_text()
    assert text.count("#") > 10 and "[late]" in text and "[sets.composition]" in text
    (folder / "roster.csv").write_text("student\nalice\n")
    klass = classdir.load(folder)
    assert klass.roster == folder / "roster.csv" and klass.lms == "none"
    assert klass.deadline("composition").isoformat().startswith("2027-03-01T23:59")
    assert course_cli.main(["init", str(folder)]) == 2          # never overwritten
    assert "exists already" in capsys.readouterr().err


def test_a_bad_class_file_is_named(tmp_path):
    (tmp_path / "class.toml").write_text('[late]\npenalty_per_day = 3\n')
    with pytest.raises(classdir.UsageError, match="fraction per day"):
        classdir.load(tmp_path)
    (tmp_path / "class.toml").write_text('[sets.a]\ndeadline = "soon"\n')
    with pytest.raises(classdir.UsageError, match="sets.a.deadline"):
        classdir.load(tmp_path)
    with pytest.raises(classdir.UsageError, match="rotlib.course init"):
        classdir.load(tmp_path / "nowhere")


# -- the gradebook ------------------------------------------------------------------------------

def test_migration_from_the_first_schema(tmp_path):
    path = tmp_path / "gradebook.sqlite"
    db = sqlite3.connect(path)
    db.executescript(SCHEMA_V1)
    db.execute("INSERT INTO results VALUES ('zyz_euler', 'ann', 'k', ?)",
               ('{"student": "ann", "set": "zyz_euler", "total": 3, "max": 7, '
                '"status": "ok"}',))
    db.execute("PRAGMA user_version = 1")
    db.commit()
    db.close()
    book = Gradebook(path)
    assert book.version() == VERSION
    assert book.results("zyz_euler")["ann"]["total"] == 3
    assert book.load("zyz_euler", "ann", "k")["status"] == "ok"


def test_a_newer_gradebook_is_refused(tmp_path):
    path = tmp_path / "gradebook.sqlite"
    sqlite3.connect(path).execute(f"PRAGMA user_version = {VERSION + 1}")
    with pytest.raises(ValueError, match="newer rotlib"):
        Gradebook(path)


def test_merge_of_shards_equals_one_run(tmp_path):
    """Roster rows, late work, written points, adjustments and integrity notes survive a
    merge with no option given again."""
    klass = [result(f"s{i}", 2, 5, submitted="2027-03-01T20:00:00+00:00") for i in range(4)]
    klass.append(result("late", 2, 5, submitted="2027-03-03T01:00:00+00:00"))  # 25 h late
    klass.append(result("writer", 2, 5, written={"why": {"text": "Because.", "max": 3.0}}))
    roster = tmp_path / "roster.csv"
    roster.write_text("student\n" + "\n".join(r["student"] for r in klass) + "\nabsent\n")
    adjust = tmp_path / "adjust.csv"
    adjust.write_text("student,part,points,reason\ns1,compose_fixed,1,sign slip\n")
    settings = {"grader": "1", "set_digest": "x", "options": "o",
                "deadline": "2027-03-02T00:00:00+00:00", "late_penalty": 0.1,
                "grace_hours": 0.0, "late_cap": 1.0, "extensions": {},
                "outputs": {"formats": ["canvas"], "assignment": "HW 1", "excel": False}}
    single, a, b = tmp_path / "single", tmp_path / "a", tmp_path / "b"
    for folder, part in ((single, klass), (a, klass[:3]), (b, klass[3:])):
        book = shard(folder, part, settings)
        book.set_integrity("zyz_euler", {"s0": ["my_zyz: right for s2's numbers"]}
                           if folder != b else {})
        book.mark("zyz_euler", "writer", "why", "Because.", 2.0, "Say why.")
    for folder in (single, a, b):   # the adjustment's student is in shard a
        extra = ["--adjust", str(adjust)] if folder != b else []
        assert course_cli.main(["report", "--out", str(folder), "--roster", str(roster),
                                *extra]) == 0
    assert course_cli.main(["merge", str(a), str(b), "--out", str(tmp_path / "m")]) == 0
    merged, one = rows(tmp_path / "m" / "grades.csv"), rows(single / "grades.csv")
    assert merged == one and len(merged) == 7
    assert merged["absent"]["status"] == "no submission"
    assert merged["late"]["total"] == "5.6" and merged["late"]["late_hours"] == "25"
    assert merged["late"]["penalty"] == "1.4" and merged["late"]["status"] == "ok"
    assert merged["writer"]["why"] == "2" and merged["s1"]["compose_fixed"] == "1"
    assert "right for s2's numbers" in (tmp_path / "m" / "report.md").read_text()
    assert "Say why." in (tmp_path / "m" / "feedback" / "writer.md").read_text()
    assert "HW 1" in (tmp_path / "m" / "canvas.csv").read_text()    # as the shards were told


def test_merge_refuses_shards_graded_differently(tmp_path, capsys):
    shard(tmp_path / "a", [result("x", 1, 1)], {"options": "cell=10", "deadline": None})
    shard(tmp_path / "b", [result("y", 1, 1)], {"options": "cell=10",
                                               "deadline": "2027-03-02T00:00:00+00:00"})
    assert course_cli.main(["merge", str(tmp_path / "a"), str(tmp_path / "b"),
                            "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert "different settings: deadline" in err and not (tmp_path / "m").exists()


def test_a_rerun_keeps_a_grade_when_the_student_is_missing(tmp_path):
    from rotlib.course.grade.classroom import _Store

    class Ex:
        name, digest = "zyz_euler", "d"
    book = shard(tmp_path, [result("ann", 2, 5)])
    store = _Store(tmp_path, Ex, Options(), book)
    store.save_row("ann", result("ann", 0, 0, status="no submission"),
                   submissions.Found())
    assert book.results("zyz_euler")["ann"]["total"] == 7


# -- written.csv round trips --------------------------------------------------------------------

@pytest.mark.parametrize("encoding", ["utf-8-sig", "cp1252", "utf-8"])
def test_a_spreadsheet_saved_written_csv_keeps_its_points(tmp_path, encoding, capsys):
    answer = "Die Drehung um z₀ kommt zuerst – R = R_neu R" if encoding != "cp1252" else \
        "Die Drehung um die feste Achse kommt zuerst – R = R_neu · R (José)"
    out = tmp_path / "out"
    book = shard(out, [result("ana", 2, 5, written={"why": {"text": answer, "max": 3.0}}),
                       result("ben", 2, 5, written={"why": {"text": "x", "max": 3.0}})])
    book.mark("zyz_euler", "ben", "why", "x", 1.0, "")
    filled = tmp_path / "filled.csv"
    with open(filled, "w", newline="", encoding=encoding) as f:
        w = csv.writer(f, lineterminator="\r\n")
        w.writerow(["student", "part", "answer", "points", "comment"])
        w.writerow(["ana", "why", answer, "2", "Gut – fast."])
        w.writerow(["ben", "why", "x", "", ""])         # a blank never erases ben's point
    assert course_cli.main(["report", "--out", str(out), "--manual", str(filled)]) == 0
    got = rows(out / "grades.csv")
    assert got["ana"]["why"] == "2" and got["ben"]["why"] == "1"
    assert "Gut – fast." in (out / "feedback" / "ana.md").read_text()
    assert "not changed" in capsys.readouterr().err


def test_a_lossy_cp1252_save_and_semicolons_keep_the_marks_and_skips_are_named(tmp_path,
                                                                                capsys):
    """Excel saving as cp1252 turns θ and − into '?'; a European Excel separates with ';'.
    The marks still apply; a row whose answer is not the student's current one is named."""
    out = tmp_path / "out"
    answer = "θ − π/2 is where the pitch locks"
    shard(out, [result("ana", 2, 5, written={"why": {"text": answer, "max": 3.0}}),
                result("ben", 2, 5, written={"why": {"text": "new answer", "max": 3.0}})])
    filled = tmp_path / "filled.csv"
    lossy = answer.encode("cp1252", "replace").decode("cp1252")
    filled.write_bytes(("student;part;answer;points;comment\r\n"
                        f"ana;why;{lossy};2,5;ok\r\nben;why;old answer;3;\r\n").encode("cp1252"))
    assert course_cli.main(["report", "--out", str(out), "--manual", str(filled)]) == 0
    got, err = rows(out / "grades.csv"), capsys.readouterr().err
    assert got["ana"]["why"] == "2.5" and got["ben"]["why"] == "0"
    assert "1 mark(s) applied" in err and "1 mark(s) not applied" in err and "  ben, why" in err


def test_changing_a_stored_point_needs_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    book = shard(out, [result("ana", 2, 5, written={"why": {"text": "A.", "max": 3.0}})])
    book.mark("zyz_euler", "ana", "why", "A.", 3.0, "")
    filled = tmp_path / "filled.csv"
    filled.write_text("student,part,answer,points,comment\nana,why,A.,1,\n")
    assert course_cli.main(["report", "--out", str(out), "--manual", str(filled)]) == 0
    assert rows(out / "grades.csv")["ana"]["why"] == "3"
    assert "ana, why: 3 points -> 1 points" in capsys.readouterr().err
    assert course_cli.main(["report", "--out", str(out), "--manual", str(filled),
                            "--overwrite"]) == 0
    assert rows(out / "grades.csv")["ana"]["why"] == "1"


def test_a_file_in_no_known_encoding_names_the_fix(tmp_path, capsys):
    out = tmp_path / "out"
    shard(out, [result("ana", 2, 5)])
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"student,part,answer,points,comment\nana,why,\x81\x8d\x8f\x90,1,\n")
    assert course_cli.main(["report", "--out", str(out), "--manual", str(bad)]) == 2
    assert "save it as 'CSV UTF-8'" in capsys.readouterr().err


# -- zips, member by member ---------------------------------------------------------------------

def _entry(name, when=(2026, 11, 30, 12, 0, 0)):
    return zipfile.ZipInfo(name, date_time=when)


def test_zip_members_keep_their_upload_times(tmp_path):
    archive = tmp_path / "canvas.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(_entry("smithjohn_12345_678_zyz_euler.ipynb"), "{}")
        zf.writestr(_entry("doejane_LATE_222_333_zyz_euler.ipynb", (2026, 11, 29, 9, 0, 0)),
                    "{}")
    target = tmp_path / "x"
    target.mkdir()
    got = submissions.read_zip(archive, target)
    found = submissions.submissions_in(target, "zyz_euler", None, got.failed, got.times)
    when = datetime.fromisoformat(found.uploads["smithjohn"]["time"])
    assert when == datetime(2026, 11, 30, 12, 0).astimezone()
    assert found.uploads["smithjohn"]["origin"] == "zip entry"
    assert found.uploads["doejane"]["late_marker"] is True
    assert found.lms_ids == {"smithjohn": "12345", "doejane": "222"}


def test_lateness_from_upload_times_not_extraction(tmp_path):
    from rotlib.course.grade.late import apply_lateness, parse_deadline
    due = parse_deadline("2026-12-01T23:59+00:00")
    on_time = result("a", 2, 5, submitted="2026-11-30T12:00:00+00:00")
    after = result("b", 2, 5, submitted="2026-12-02T01:00:00+00:00")
    marked = result("c", 2, 5, submitted="2026-11-30T12:00:00+00:00", late_marker=True)
    unknown = result("d", 2, 5, late_marker=True)        # no upload time: the marker decides
    graced_marked = result("e", 2, 5, submitted="2026-12-02T00:30:00+00:00", late_marker=True)
    out = apply_lateness({"a": on_time, "b": after, "c": marked, "d": unknown}, due,
                         penalty=0.1)
    assert out["a"]["total"] == 7 and "late_hours" not in out["a"]
    assert out["b"]["total"] == 6.3 and out["b"]["late_hours"] == 1.02
    assert out["c"]["total"] == 7 and "late_hours" not in out["c"]   # Canvas's due date is not ours
    assert out["d"]["total"] == 6.3 and out["d"]["late_hours"] == 0
    extended = apply_lateness({"c": marked}, due, penalty=0.1,
                              extensions={"c": "2026-12-05T23:59+00:00"})
    assert extended["c"]["total"] == 7
    assert apply_lateness({"e": graced_marked}, due, penalty=0.1, grace_hours=2)["e"]["total"] == 7
    capped = apply_lateness({"b": result("b", 2, 5, submitted="2026-12-20T00:00:00+00:00")},
                            due, penalty=0.1, cap=0.3)
    assert capped["b"]["total"] == 4.9
    graced = apply_lateness({"b": after}, due, penalty=0.1, grace_hours=2)
    assert graced["b"]["total"] == 7


def test_unreadable_members_are_their_students_rows(tmp_path):
    archive = tmp_path / "moodle.zip"
    deep = "/".join(["d"] * 1200)
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("Ann Lee_1_assignsubmission_file_/" + deep + "/x.ipynb", "{}")
        zf.writestr("Bob Ray_2_assignsubmission_file_/zyz_euler.ipynb", "{}")
        zf.writestr("Cy Dee_3_assignsubmission_file_/bad\udcff.ipynb".encode(
            "utf-8", "surrogateescape").decode("latin-1"), "{}")
    # a name of invalid UTF-8 with the UTF-8 flag set (as a broken LMS writes it)
    data = archive.read_bytes().replace("bad\xc3\xbf".encode("latin-1"),
                                        b"bad\xff\xff")
    archive.write_bytes(data)
    big = tmp_path / "big.zip"
    with zipfile.ZipFile(big, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("Di Fox_4_assignsubmission_file_/zyz_euler.ipynb",
                    b" " * (submissions.ZIP_MAX_FILE + 1))
    target = tmp_path / "x"
    target.mkdir()
    got = submissions.read_zip(archive, target)
    found = submissions.submissions_in(target, "zyz_euler", None, got.failed, got.times)
    assert "nested" in found.refused["annlee"] and "bobray" in found.files
    assert "not valid UTF-8" in found.refused["cydee"]
    target2 = tmp_path / "y"
    target2.mkdir()
    got = submissions.read_zip(big, target2)
    found = submissions.submissions_in(target2, "zyz_euler", None, got.failed, got.times)
    assert "too large" in found.refused["difox"] and "32 MB" in found.refused["difox"]


def test_two_submissions_for_one_id_are_refused_for_it(tmp_path):
    (tmp_path / "A.L.I.C.E Smith_202_assignsubmission_file_zyz_euler.ipynb").write_text("{}")
    (tmp_path / "Alice Smith_101_assignsubmission_file_zyz_euler.ipynb").write_text("{}")
    (tmp_path / "Bob Ray_7_assignsubmission_file_zyz_euler.ipynb").write_text("{}")
    found = submissions.submissions_in(tmp_path, "zyz_euler")
    assert set(found.files) == {"bobray"}
    assert found.refused["alicesmith"].startswith("refused: 2 submissions map to this id")


def test_canvas_csv_keeps_the_canvas_user_id(tmp_path):
    from rotlib.course.report.lms import canvas_rows
    graded = [result("smithjohn", 2, 5, lms_id="12345"), result("ann", 0, 5)]
    roster = {"ann": {"student": "ann", "sis_login_id": "al7"}}
    rows = canvas_rows(graded, "HW", roster)
    assert ["smithjohn", "12345", "", "", "", "7"] in rows
    assert ["ann", "", "", "al7", "", "5"] in rows


def test_the_report_tells_roster_submitted_and_graded_apart(tmp_path):
    out = tmp_path / "out"
    book = shard(out, [result("ann", 2, 5, written={"why": {"text": "A.", "max": 3.0}}),
                       result("bob", 0, 5, written={"why": {"text": "B.", "max": 3.0}})])
    book.mark("zyz_euler", "ann", "why", "A.", 3.0, "Good.")
    roster = tmp_path / "roster.csv"
    roster.write_text("student\nann\nbob\ncy\ndee\n")
    adjust = tmp_path / "adjust.csv"
    adjust.write_text("student,part,points,reason\nbob,compose_fixed,1,regrade request\n")
    assert course_cli.main(["report", "--out", str(out), "--roster", str(roster),
                            "--adjust", str(adjust)]) == 0
    md = (out / "report.md").read_text()
    assert "4 on the roster, 2 submitted, 2 graded" in md
    assert "| why | 3 | 2 | 1 | 3.00 | 1 |" in md          # answered, marked, mean, pending
    assert "## Adjustments (1)" in md and "bob, compose_fixed: 0 → 1 points: regrade" in md
    html = (out / "report.html").read_text()
    assert "<h2>Written parts</h2>" in html and "<h2>Adjustments (1)</h2>" in html


def test_gradescope_results_say_which_points_wait_for_manual_grading():
    from rotlib.course.report.gradescope import results_json
    r = result("ann", 2, 5, written={"why_lock": {"text": "Because.", "max": 2.0}})
    data = results_json(r, 1.0)
    assert data["score"] == 7 and sum(t["max_score"] for t in data["tests"]) == 7
    hand = next(t for t in data["tests"] if t["name"].startswith("why_lock"))
    assert hand["max_score"] == 0 and "2 points pending manual grading" in hand["output"]
    assert "Pending manual grading: why_lock (2 pt)" in data["output"]


def test_a_class_of_several_sets_has_a_gradebook_view(tmp_path):
    klass = tmp_path / "klass"
    assert course_cli.main(["init", str(klass)]) == 0
    (klass / "class.toml").write_text("[class]\n")
    book = Gradebook(klass / "gradebook.sqlite")
    for set_name, total in (("zyz_euler", 2), ("rpy", 5)):
        r = result("ann", total, 0)
        r["set"] = set_name
        book.save(set_name, "ann", "k", r)
    assert course_cli.main(["report", "--class", str(klass)]) == 0
    assert "| ann | 5 / 7 | 2 / 7 | 7 / 14 |" in (klass / "gradebook.md").read_text()
    assert "Gradebook (every set)" in (klass / "zyz_euler" / "report.md").read_text()
    assert "<h2>Gradebook" in (klass / "rpy" / "report.html").read_text()
