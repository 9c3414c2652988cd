"""Grades a teacher can trust (docs/grading.md: grader errors, reruns, discovery, statuses).

Grader errors are not grades (retried, never saved, exit 3, --regrade/--force); submission
discovery (any case of .ipynb, one folder per student, symlinks refused, roster, wrong set,
LMS zips and names); feedback that names the first real error and holds no Markdown of the
kernel's own. The tiny set of tests/test_grade.py is graded, in-process, with failures
simulated by monkeypatching the grader (the kernel "does not start", the worker "dies").
"""
import csv
import json
import os
import re
import threading
import zipfile
from pathlib import Path

import nbformat
import pytest

from rotlib.course import __main__ as course_cli
from rotlib.course.grade import submissions, verdict
from rotlib.course.execute import worker as worker_module
from rotlib.course.release.write import ROOT
from rotlib.course.report.escape import escape
from test_grade import CELL_TIMEOUT, _graded_at, insert, release_notebook, solved, \
    source_notebook


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny set's source, written once."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.ipynb"
    nbformat.write(source_notebook(), path)
    return path


def grade(tiny, subs, out, *extra):
    return course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source", str(tiny),
                            "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT), *extra])


def rows(out):
    with open(out / "grades.csv", newline="") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


def write(folder, name, nb):
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(nb) if isinstance(nb, bytes) else nbformat.write(nb, path)
    return path


# -- grader errors ---------------------------------------------------------------------------

def failing_kernels(monkeypatch, failures):
    """Make the kernel "not start" for each student of `failures` ({student: how many
    times}); the dict counts down as the grader tries."""
    real_execute, real_grade_file, current = verdict.execute, verdict.grade_file, threading.local()

    def grade_file(exercise, student, path, options, worker):
        current.student = student
        return real_grade_file(exercise, student, path, options, worker)

    def execute(graded, root, options, worker, overlays=()):
        if failures.get(current.student, 0) > 0:
            failures[current.student] -= 1
            return [], {"returncode": 1, "kernel_error": "simulated: no kernel"}
        return real_execute(graded, root, options, worker, overlays)

    monkeypatch.setattr(verdict, "execute", execute)
    monkeypatch.setattr("rotlib.course.grade.classroom.grade_file", grade_file)
    return failures


def test_a_kernel_that_did_not_start_is_a_grader_error_not_a_grade(tiny, tmp_path, monkeypatch,
                                                                  capsys):
    subs, out = tmp_path / "subs", tmp_path / "out"
    write(subs, "unlucky.ipynb", solved())
    write(subs, "retried.ipynb", solved())
    write(subs, "blank.ipynb", release_notebook())
    # "retried" fails once, then the retry (with a fresh worker) grades it
    left = failing_kernels(monkeypatch, {"unlucky": 99, "retried": 1})
    assert grade(tiny, subs, out) == 3
    err = capsys.readouterr().err
    got = rows(out)
    assert got["unlucky"]["status"] == "grader error: the kernel did not start"
    assert got["unlucky"]["total"] == "0"
    assert got["retried"]["status"] == "ok" and got["retried"]["total"] == "5"
    assert got["blank"]["status"] == "ok" and got["blank"]["total"] == "0"
    assert left["unlucky"] == 99 - 3              # three attempts in all
    assert "grader error" in err and "unlucky" in err.split("grader error(s)")[1]
    assert not (out / ".grades" / "unlucky.json").exists()   # never saved
    text = (out / "feedback" / "unlucky.md").read_text()
    assert "not of your notebook" in text and "Not answered" not in text
    monkeypatch.undo()
    assert grade(tiny, subs, out) == 0            # the rerun grades it again, only it
    err = capsys.readouterr().err
    assert "2 of 3 already graded" in err
    got = rows(out)
    assert got["unlucky"]["status"] == "ok" and got["unlucky"]["total"] == "5"


def test_a_dead_worker_is_retried_and_the_graders_bug_is_a_grader_error(tiny, tmp_path,
                                                                        monkeypatch, capsys):
    subs, out = tmp_path / "subs", tmp_path / "out"
    write(subs, "survivor.ipynb", solved())
    write(subs, "victim.ipynb", solved())
    real_run, calls = worker_module.Worker.run, []

    def run(self, job):
        calls.append(job["cwd"])
        if len(calls) == 1:
            raise RuntimeError("grading worker died")
        return real_run(self, job)

    real_judge = verdict._judge

    def judge(exercise, student, *args):
        if student == "victim":
            raise KeyError("a bug of the grader")
        return real_judge(exercise, student, *args)

    monkeypatch.setattr(worker_module.Worker, "run", run)
    monkeypatch.setattr(verdict, "_judge", judge)
    assert grade(tiny, subs, out) == 3
    got = rows(out)
    assert got["survivor"]["status"] == "ok" and got["survivor"]["total"] == "5"
    assert got["victim"]["status"] == "grader error: KeyError in the grader"
    assert not (out / ".grades" / "victim.json").exists()


def test_regrade_and_force(tiny, tmp_path, capsys):
    subs, out = tmp_path / "subs", tmp_path / "out"
    for name in ("alice", "bob"):
        write(subs, f"{name}.ipynb", solved())
    assert grade(tiny, subs, out) == 0
    saved = _graded_at(out)
    capsys.readouterr()
    assert grade(tiny, subs, out, "--regrade", "alice") == 0
    err = capsys.readouterr().err
    assert "1 of 2 already graded" in err and re.search(r"^\[2/2\] alice ok", err, re.M)
    now = _graded_at(out)
    assert now["bob"] == saved["bob"] and now["alice"] != saved["alice"]
    assert grade(tiny, subs, out, "--force") == 0
    err = capsys.readouterr().err
    assert "already graded" not in err and "[2/2]" in err


# -- discovery -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def discovered(tiny, tmp_path_factory):
    """One class laid out every way the contract names, graded once."""
    root = tmp_path_factory.mktemp("discovery")
    subs, out = root / "subs", root / "out"
    write(subs, "upper.IPYNB", solved())
    write(subs, "carol/work/tiny.ipynb", solved())          # GitHub Classroom: named like the set
    write(subs, "carol/scratch.ipynb", release_notebook())
    write(subs, "carol/.ipynb_checkpoints/tiny-checkpoint.ipynb", release_notebook())
    write(subs, "dave/attempt.ipynb", solved(fixed="R_fixed = np.eye(3)"))
    (subs / "emptyfolder").mkdir()
    (subs / "linked.ipynb").symlink_to(tiny)               # the instructor's source!
    write(root, "elsewhere/tiny.ipynb", solved())
    (subs / "linkedfolder").symlink_to(root / "elsewhere", target_is_directory=True)
    write(subs, "erin/real.ipynb", solved())
    (subs / "erin" / "tiny.ipynb").symlink_to(tiny)        # a symlink inside a folder: skipped
    (subs / "notes.txt").write_text("not a notebook")
    write(subs, "wrongset.ipynb", nbformat.read(ROOT / "release" / "zyz_euler.ipynb", 4))
    bare = solved()
    for cell in bare.cells:        # no metadata, no ids that match: the role lines still do
        cell.metadata.pop("rotlib", None)
        cell["id"] = os.urandom(4).hex()
    write(subs, "bare.ipynb", bare)
    plain = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")])
    write(subs, "unrecognisable.ipynb", plain)
    write(subs, "extra.ipynb", release_notebook())
    roster = root / "roster.csv"
    roster.write_text("student,name\nupper,U\ncarol,C\ndave,D\nlinked,L\nabsent,A\n")
    code = course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source",
                            str(tiny), "--jobs", "2", "--roster", str(roster)])
    return {"code": code, "rows": rows(out), "out": out}


def test_discovery_grades_every_layout(discovered, capsys):
    got = discovered["rows"]
    assert discovered["code"] == 0
    assert got["upper"]["total"] == "5" and got["upper"]["status"] == "ok"
    assert got["carol"]["total"] == "5"                    # tiny.ipynb won over scratch.ipynb
    note = (discovered["out"] / "feedback" / "carol.md").read_text()
    assert "carol/work/tiny.ipynb" in note and "scratch.ipynb" in note
    assert got["dave"]["total"] == "3"
    assert got["erin"]["total"] == "5" and got["bare"]["total"] == "5"
    assert got["emptyfolder"]["status"] == "no notebook in the folder"


def test_symlinks_are_not_followed(discovered):
    for student in ("linked", "linkedfolder"):
        assert discovered["rows"][student]["status"] == "symlink: not graded"
        assert discovered["rows"][student]["total"] == "0"


def test_roster_and_wrong_set(discovered):
    got = discovered["rows"]
    assert got["absent"]["status"] == "no submission" and got["absent"]["total"] == "0"
    assert got["extra"]["status"] == "ok"                  # not on the roster: graded anyway
    assert got["wrongset"]["status"] == "not the tiny set" and got["wrongset"]["total"] == "0"
    assert "zyz_euler" in (discovered["out"] / "feedback" / "wrongset.md").read_text()
    assert got["unrecognisable"]["status"] == "not the tiny set"


def test_whatever_is_skipped_is_named(tiny, tmp_path, capsys):
    subs = tmp_path / "subs"
    write(subs, "carol/tiny.ipynb", solved())
    write(subs, "carol/other.ipynb", solved())
    (subs / "notes.txt").write_text("x")
    (subs / "extra.ipynb").write_bytes(b"")
    roster = tmp_path / "roster.csv"
    roster.write_text("student\ncarol\n")
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(tmp_path / "out"),
                            "--source", str(tiny), "--roster", str(roster)]) == 0
    err = capsys.readouterr().err
    assert "skipped notes.txt (not a notebook)" in err
    assert "other.ipynb" in err and "not on the roster" in err and "extra" in err


def test_lms_names_map_to_ids():
    ident = lambda stem: submissions._identify(stem, None)[0]  # noqa: E731
    assert ident("smithjohn_12345_678901_zyz_euler-1") == "smithjohn"
    assert ident("smithjohn_LATE_12345_678901_zyz_euler") == "smithjohn"
    assert ident("John Smith_12345_assignsubmission_file_zyz_euler") == "johnsmith"
    assert ident("John Smith_12345_assignsubmission_file_") == "johnsmith"
    assert ident("alice") == "alice" and ident("hang_in_function") == "hang_in_function"
    pattern = submissions._compile(r"^(?P<id>s\d+)-")
    assert submissions._identify("s123-zyz", pattern)[0] == "s123"
    assert submissions._identify("nomatch", pattern) is None


def test_an_lms_zip_is_extracted_safely(tiny, tmp_path, capsys):
    archive, out = tmp_path / "canvas.zip", tmp_path / "out"
    good = nbformat.writes(solved()).encode()
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("smithjohn_12345_678901_tiny-1.ipynb", good)
        zf.writestr("doejane_LATE_222_333_tiny.ipynb", nbformat.writes(release_notebook()))
        zf.writestr("Ann Lee_777_assignsubmission_file_/tiny.ipynb", good)
        zf.writestr("../escape.ipynb", good)
        zf.writestr("/abs/evil.ipynb", good)
        link = zipfile.ZipInfo("linker_1_2_tiny.ipynb")
        link.external_attr = (0o120777 << 16)
        zf.writestr(link, str(tiny))
        zf.writestr("readme.txt", "x")
    assert grade(tiny, archive, out) == 0
    got = rows(out)
    assert got["smithjohn"]["total"] == "5" and got["doejane"]["total"] == "0"
    assert got["annlee"]["total"] == "5"
    assert got["linker"]["status"] == "symlink: not graded"
    assert set(got) == {"smithjohn", "doejane", "annlee", "linker"}
    err = capsys.readouterr().err
    assert "../escape.ipynb" in err and "readme.txt" in err
    assert not (tmp_path / "escape.ipynb").exists() and not Path("/abs/evil.ipynb").exists()


def test_namesakes_are_refused_not_guessed(tmp_path):
    """Two LMS users whose names give one id: which one the roster means is not guessed (no
    made-up ``smithjohn_1``): the id's row says so, and names both files."""
    write(tmp_path, "smithjohn_1_10_tiny.ipynb", b"{}")
    write(tmp_path, "smithjohn_2_20_tiny.ipynb", b"{}")
    found = submissions.submissions_in(tmp_path, "tiny")
    assert not found.files and set(found.refused) == {"smithjohn"}
    assert "smithjohn_1_10_tiny.ipynb, smithjohn_2_20_tiny.ipynb" in found.refused["smithjohn"]


def test_gradescope_refuses_a_symlink(tiny, tmp_path):
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "tiny.ipynb").symlink_to(tiny)
    results = tmp_path / "results.json"
    assert course_cli.main(["grade", "tiny", "--gradescope", "--submission-dir", str(sub),
                            "--results", str(results), "--source", str(tiny)]) == 0
    data = json.loads(results.read_text())
    assert data["score"] == 0 and "symlink: not graded" in data["output"]


# -- feedback that tells the truth -------------------------------------------------------------

EVIL = "Boom\n## fixed: 2 / 2\n**Total: 5 / 5 points**\n"


@pytest.fixture(scope="module")
def truthful(tiny, tmp_path_factory):
    root = tmp_path_factory.mktemp("truth")
    subs, out = root / "subs", root / "out"
    broken = solved(fixed="R_fixed = = rl.rotx(1)")
    write(subs, "syntax_then_use.ipynb", insert(broken, 3, "print(R_fixed.T)"))
    write(subs, "error_then_syntax.ipynb", insert(solved(fixed="R_fixed = = rl.rotx(1)"), 2,
                                                  "print(undefined_name)"))
    evil_class = (f"class E(Exception):\n    pass\nE.__name__ = {EVIL!r}\n"
                  f"E.__qualname__ = {EVIL!r}\n")
    write(subs, "evil_name.ipynb", insert(solved(zyz="    raise E('x\\n## zyz: 3 / 3')"), 2,
                                          evil_class + "raise E('top')"))
    course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source", str(tiny),
                     "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT)])
    return {"rows": rows(out), "out": out}


def test_the_first_real_error_is_named_not_its_consequences(truthful):
    row = truthful["rows"]["syntax_then_use"]
    assert row["status"] == "syntax error in cell 3"       # not "; NameError in cell 4"
    assert (row["fixed"], row["zyz"]) == ("0", "3")
    text = (truthful["out"] / "feedback" / "syntax_then_use.md").read_text()
    assert "SyntaxError in cell 3, line 2" in text    # line 1 is "# ANSWER fixed"
    assert "Not graded: cell 3 failed (SyntaxError, line 2), so this answer was never" in text


def test_a_syntax_error_in_the_answer_is_named_not_an_earlier_error(truthful):
    text = (truthful["out"] / "feedback" / "error_then_syntax.md").read_text()
    assert "Not graded: cell 4 failed (SyntaxError, line 2), so this answer was never" in text
    assert "The first error: NameError in cell 3" in text   # what did not run, in order


def test_kernel_text_cannot_write_markdown(truthful):
    row = truthful["rows"]["evil_name"]
    assert "\n" not in row["status"] and row["zyz"] == "0"
    text = (truthful["out"] / "feedback" / "evil_name.md").read_text()
    headings = [ln for ln in text.splitlines() if ln.startswith(("#", "**"))]
    assert headings == ["# tiny: feedback for evil_name", "**Total: 2 / 5 points**",
                        "## fixed: 2 / 2", "## zyz: 0 / 3", "## What did not run"], headings
    with open(truthful["out"] / "grades.csv", newline="") as f:
        assert len(f.read().strip().splitlines()) == 1 + len(truthful["rows"])


def test_escape_is_one_line_cut_and_inert():
    raw = "a\r\nb\u2028## c **d** [x](y) <b>" + "z" * 900
    text = escape(raw)
    assert "\n" not in text and "\r" not in text and len(escape(raw, markdown=False)) == 400
    assert "\\#\\#" in text and "\\*\\*" in text and "\\[" in text and "\\<b\\>" in text
    assert escape("matrix_to_zyz") == "matrix_to_zyz"
    assert escape("two\nlines", markdown=False) == "two lines"


@pytest.mark.filterwarnings("ignore:Duplicate name")
def test_a_hostile_zip_costs_only_its_bad_members(tmp_path, monkeypatch):
    monkeypatch.setattr(submissions, "ZIP_MAX_FILE", 50)
    archive, target = tmp_path / "bulk.zip", tmp_path / "x"
    target.mkdir()
    with zipfile.ZipFile(archive, "w") as zf:
        link = zipfile.ZipInfo("dir")
        link.external_attr = (0o120777 << 16)
        zf.writestr(link, "/etc")
        zf.writestr("dir/through_link.ipynb", "{}")     # would write through the link
        zf.writestr("a.ipynb", "{}")
        zf.writestr("a.ipynb", "{}")                   # a duplicate
        zf.writestr("big.ipynb", b"x" * 100)
    skipped = submissions.extract_zip(archive, target)
    assert (target / "a.ipynb").read_text() == "{}"
    assert os.readlink(target / "dir") == os.devnull      # never the zip's own target
    assert any("through_link" in s for s in skipped) and any("a.ipynb" in s for s in skipped)
    assert any("big.ipynb (too large" in s for s in skipped)
    assert sorted(p.name for p in target.iterdir()) == ["a.ipynb", "dir"]


def test_no_worker_can_start(tiny, tmp_path, monkeypatch):
    subs, out = tmp_path / "subs", tmp_path / "out"
    write(subs, "alice.ipynb", solved())

    def cannot_start(self):
        raise OSError("no more processes")

    monkeypatch.setattr(worker_module.Worker, "__init__", cannot_start)
    assert grade(tiny, subs, out) == 3
    assert rows(out)["alice"]["status"] == \
        "grader error: grading worker failed to start (OSError)"


def test_a_class_graded_from_its_folder(tiny, tmp_path, capsys):
    """`grade --class`: roster, deadline, late policy and LMS from class.toml; lateness from
    the zip's entry times, never from extraction (Canvas's LATE yields to them); an unreadable member is
    its student's row; Canvas's user id in canvas.csv; the gradebook holds it all."""
    klass = tmp_path / "klass"
    assert course_cli.main(["init", str(klass), "--set", "tiny"]) == 0
    (klass / "roster.csv").write_text("student\nalice\nbob\ncarol\ndave\nabsent\n")
    (klass / "class.toml").write_text(
        '[class]\nroster = "roster.csv"\nlms = "canvas"\n[late]\npenalty_per_day = 0.1\n'
        '[sets.tiny]\ndeadline = "2026-12-01T23:59+00:00"\nsubmissions = "tiny.zip"\n')
    good = nbformat.writes(solved())
    with zipfile.ZipFile(klass / "tiny.zip", "w") as zf:
        for name, when in (("alice_11_1_tiny.ipynb", (2026, 11, 30, 12, 0, 0)),
                           ("bob_12_2_tiny.ipynb", (2026, 12, 3, 12, 0, 0)),
                           ("carol_LATE_13_3_tiny.ipynb", (2026, 11, 30, 12, 0, 0)),
                           ("dave_14_4_tiny/" + "d/" * 1200 + "tiny.ipynb",
                            (2026, 11, 30, 12, 0, 0))):
            zf.writestr(zipfile.ZipInfo(name, date_time=when), good)
    assert course_cli.main(["grade", "tiny", "--class", str(klass), "--source", str(tiny),
                            "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT)]) == 0
    got = rows(klass / "tiny")
    assert (got["alice"]["total"], got["alice"]["late_hours"]) == ("5", "")
    assert got["bob"]["status"] == "ok" and got["bob"]["late_hours"] == "36.02"
    assert got["bob"]["total"] == "4" and got["bob"]["penalty"] == "1"     # 2 days: -20 %
    # Canvas's LATE, but uploaded before the class's deadline: on time (the upload decides)
    assert (got["carol"]["total"], got["carol"]["late_hours"]) == ("5", "")
    assert got["dave"]["status"].startswith("zip member not extracted: nested")
    assert got["absent"]["status"] == "no submission" and len(got) == 5
    with open(klass / "tiny" / "canvas.csv", newline="") as f:
        canvas = {r[0]: r for r in csv.reader(f)}
    assert canvas["alice"][1] == "11"
    assert (klass / "gradebook.sqlite").is_file()
    capsys.readouterr()
    assert course_cli.main(["grade", "tiny", "--class", str(klass), "--source", str(tiny),
                            "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT)]) == 0
    assert "3 of 3 already graded" in capsys.readouterr().err
    assert rows(klass / "tiny") == got


def test_a_class_sharded_on_two_machines_merges_from_the_class_folders(tiny, tmp_path, capsys):
    """Each machine has its copy of the class folder and grades its shard with `--class`;
    `merge` of those class folders finds the shards' results in CLASSDIR/SET/ (not the
    class's own gradebook) and writes the class's grades with no option given again."""
    import shutil
    klass = tmp_path / "klass"
    assert course_cli.main(["init", str(klass), "--set", "tiny"]) == 0
    subs = klass / "subs"
    for name in ("ann", "ben", "cyd"):
        write(subs, f"{name}.ipynb", solved())
    (klass / "class.toml").write_text('[sets.tiny]\nsubmissions = "subs"\n')
    machines = [tmp_path / "m1", tmp_path / "m2"]
    for k, machine in enumerate(machines, start=1):
        shutil.copytree(klass, machine)
        assert course_cli.main(["grade", "tiny", "--class", str(machine), "--source", str(tiny),
                                "--shard", f"{k}/2", "--cell-timeout", str(CELL_TIMEOUT)]) == 0
    capsys.readouterr()
    assert course_cli.main(["merge", *map(str, machines), "--class", str(klass)]) == 0
    got = rows(klass / "tiny")
    assert set(got) == {"ann", "ben", "cyd"} and {r["total"] for r in got.values()} == {"5"}
