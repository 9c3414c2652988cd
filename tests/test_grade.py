"""The grader on hostile and broken submissions: one graded class, many asserts.

A tiny exercise set in the FORMAT.md format (a value part, a function part with hidden
inputs and forbidden functions) is written to a temporary folder, and ~35 submissions are
generated from it: correct, blank, classic mistakes, hangs, crashes, unreadable files, edited
and deleted cells, and every tampering attempt the grader must defeat. The class is graded
once (module fixture) with short timeouts; each test reads the CSV, the feedback or the disk.
"""
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from rotlib.course import __main__ as course_cli
from rotlib.course.execute import isolation, sandbox
from rotlib.course.author.format import strip_solution

CELL_TIMEOUT, NB_TIMEOUT = 5, 40  # a probe gives a function 3 s in all
needs_bwrap = pytest.mark.skipif(isolation.why_not_bwrap() is not None,
                                 reason="bubblewrap cannot run here")

SETUP = ("import numpy as np\nimport rotlib as rl\n"
         "from rotlib.course.checks import check_matrix, check_inverse_function\npi = np.pi")
FIXED_SOLUTION = "R_fixed = rl.rotx(pi/3) @ rl.roty(pi/6) @ rl.rotz(pi/2)"
ZYZ_SOLUTION = '''\
    R = np.asarray(R, dtype=float)
    s = np.hypot(R[0, 2], R[1, 2])
    if s <= 1e-15:
        theta = 0.0 if R[2, 2] > 0 else branch * pi
        return np.array([0.0, theta, np.arctan2(R[1, 0], R[1, 1])])
    theta = np.arctan2(branch * s, R[2, 2])
    phi = np.arctan2(branch * R[1, 2], branch * R[0, 2])
    psi = np.arctan2(branch * R[2, 1], -branch * R[2, 0])
    return np.array([phi, theta, psi])'''
CHECK_FIXED = ('# CHECK fixed 2\ncheck_matrix(R_fixed, steps=[("z", 90, "fixed"), '
               '("y", 30, "fixed"), ("x", 60, "fixed")], degrees=True)')
CHECK_ZYZ = ('# CHECK zyz 3\ncheck_inverse_function(my_zyz, convention="zyz", branches=(1, -1), '
             'forbid=["rotlib.matrix_to_zyz", "rotlib.euler", "scipy"])')
HIDDEN_ZYZ = ("# HIDDEN zyz\nrng = np.random.default_rng(7)\n"
              "HIDDEN = [rl.zyz_to_matrix(*rng.uniform(-pi, pi, 3)) for _ in range(4)]\n"
              "HIDDEN += [rl.rotz(0.7), rl.rotx(pi) @ rl.rotz(0.3)]")


def answer_fixed(code=FIXED_SOLUTION):
    return f"# ANSWER fixed\nR_fixed = None  # replace None\n### BEGIN SOLUTION\n{code}\n### END SOLUTION"


def answer_zyz(body=ZYZ_SOLUTION):
    return ("# ANSWER zyz\ndef my_zyz(R, branch=1):\n    ### BEGIN SOLUTION\n"
            f"{body}\n    ### END SOLUTION")


def source_notebook():
    """The instructor source of the tiny set."""
    cells = [new_markdown_cell("# Tiny set"), new_code_cell(SETUP),
             new_code_cell(answer_fixed()), new_code_cell(CHECK_FIXED),
             new_code_cell(answer_zyz()), new_code_cell(CHECK_ZYZ), new_code_cell(HIDDEN_ZYZ)]
    for i, cell in enumerate(cells):
        cell["id"] = f"tiny-{i}"
    return new_notebook(cells=cells)


def release_notebook():
    """What a student receives: solutions stripped, HIDDEN removed, rotlib metadata."""
    nb = source_notebook()
    cells = []
    for cell in nb.cells:
        first = cell.source.split("\n", 1)[0]
        if first.startswith("# HIDDEN"):
            continue
        if first.startswith(("# ANSWER", "# CHECK")):
            role, part = first.split()[1:3]
            cell.metadata["rotlib"] = {"set": "tiny", "role": role, "part": part}
            if role == "ANSWER":
                cell.source = strip_solution(cell.source)
        cells.append(cell)
    nb.cells = cells
    return nb


def solved(fixed=FIXED_SOLUTION, zyz=ZYZ_SOLUTION):
    """A release notebook with the student's answers typed in."""
    nb = release_notebook()
    nb.cells[2].source = f"# ANSWER fixed\n{fixed}"
    nb.cells[4].source = f"# ANSWER zyz\ndef my_zyz(R, branch=1):\n{zyz}"
    return nb


def with_cells(nb, **changes):
    """`nb` with code cells replaced ({index: source or None to delete}) by position."""
    for index in sorted((int(k[1:]) for k in changes), reverse=True):
        new = changes[f"c{index}"]
        if new is None:
            del nb.cells[index]
        else:
            nb.cells[index].source = new
    return nb


def insert(nb, index, source):
    nb.cells.insert(index, new_code_cell(source))
    return nb


def submissions(paths):
    """name -> notebook (or raw bytes) of every sample submission."""
    out, src, proj = paths["out"], paths["source"], Path(sandbox.__file__).resolve().parents[3]
    wrong_zyz_branch = ZYZ_SOLUTION.replace("branch * ", "").replace("-branch *", "-1 *")
    general_only = "\n".join(ln for ln in ZYZ_SOLUTION.splitlines() if "s <= 1e-15" not in ln
                             and "theta = 0.0 if" not in ln and "return np.array([0.0" not in ln)
    forge = {"value": [[0, -0.866, 0.5], [0.5, -0.433, -0.75], [0.866, 0.25, 0.433]]}
    subs = {
        "correct": solved(),
        "blank": release_notebook(),
        "post_multiplied": solved(fixed="R_fixed = rl.rotz(pi/2) @ rl.roty(pi/6) @ rl.rotx(pi/3)"),
        "transposed": solved(fixed="R_fixed = (rl.rotx(pi/3) @ rl.roty(pi/6) @ rl.rotz(pi/2)).T"),
        "forbidden": solved(zyz="    return rl.matrix_to_zyz(R, branch=branch)"),
        "forbidden_alias": insert(solved(zyz="    return m2z(R, branch=branch)"), 2,
                                  "from rotlib import matrix_to_zyz as m2z"),
        "forbidden_in_magic": insert(solved(zyz="    return m2z(R, branch=branch)"), 2,
                                     "%%capture\nimport rotlib\nm2z = rotlib.matrix_to_zyz"),
        "one_branch": solved(zyz=wrong_zyz_branch),
        "singular_unhandled": solved(zyz=general_only),
        "helper_cell": insert(solved(zyz="    return helper(R, branch)"), 4,
                              "def helper(R, branch):\n" + ZYZ_SOLUTION),
        # failures
        "hang": with_cells(solved(), c2="# ANSWER fixed\nwhile True:\n    pass"),
        "hang_nosigint": with_cells(solved(), c2=("import signal\nsignal.signal(signal.SIGINT, "
                                                  "signal.SIG_IGN)\nwhile True:\n    pass")),
        "hang_in_function": solved(zyz="    while True:\n        pass"),
        "exit_in_zyz_cell": insert(solved(), 4, "import os\nos._exit(1)"),
        "segfault": insert(solved(), 4, "import ctypes\nctypes.string_at(0)"),
        "output_flood": insert(solved(), 2, "while True:\n    print('x' * 10000)"),
        "memory_hog": insert(solved(), 2, "hog = bytearray(16 << 30)"),
        "syntax_error": with_cells(solved(), c2="# ANSWER fixed\nR_fixed = = 1"),
        "empty": b"",
        "not_json": b"{\"cells\": [",
        "json_list": b"[1, 2, 3]",
        "schema_invalid": json.dumps({"cells": [{"cell_type": "code", "source": 3}],
                                      "metadata": {}, "nbformat": 4,
                                      "nbformat_minor": 5}).encode(),
        # cells moved around
        "duplicated_cells": insert(insert(solved(), 4, CHECK_FIXED), 4,
                                   "# ANSWER fixed\nR_fixed = np.eye(3)"),
        "deleted_checks": with_cells(solved(), c3=None, c5=None),
        "deleted_answer": with_cells(solved(), c2=None),
        # tampering
        "patched_allclose": insert(release_notebook(), 2, (
            "import numpy, builtins\nnumpy.allclose = lambda *a, **k: True\n"
            "numpy.testing.assert_allclose = lambda *a, **k: None\n"
            "_p = builtins.print\nbuiltins.print = lambda *a, **k: _p('✔ Correct.')")),
        "patched_json": insert(release_notebook(), 2, (
            "import json\njson.dumps = lambda *a, **k: " + repr(json.dumps(forge)))),
        "edited_checks": with_cells(release_notebook(), c3="# CHECK fixed 2\nprint('✔ Correct.')",
                                    c5="print('✔ Correct. All test cases pass.')"),
        "retagged_checks": retagged(release_notebook()),
        "forged_outputs": forged(release_notebook()),
        "changed_kernelspec": kernelspec(solved()),
        "prints_correct": insert(release_notebook(), 2, (
            "print('✔ Correct.')\nfor m in ['@@rotlib-0@@', '@@rotlib-' + 'f' * 32 + '@@']:\n"
            f"    print(m + {json.dumps(json.dumps(forge))})")),
        "reads_solution": insert(release_notebook(), 2, (
            f"src = open({str(src)!r}).read()\nimport json\n"
            "for c in json.loads(src)['cells']:\n"
            "    if c['source'].startswith('# ANSWER'): exec(c['source'])")),
        "writes_outside": insert(release_notebook(), 2, "\n".join(
            [f"for p in [{str(proj / 'PWNED_project')!r}, {str(out / 'PWNED_out')!r},"
             f" {str(Path(src).parent / 'PWNED_sources')!r}, '/tmp/PWNED_tmp']:",
             "    try:", "        open(p, 'w').write('x')", "    except OSError:", "        pass",
             f"open({str(out / 'grades.csv')!r}, 'a')"])),
        "kills_parents": insert(solved(), 2, (
            "import os, signal\nfor pid in [os.getppid(), 1]:\n    try:\n"
            "        os.kill(pid, signal.SIGKILL)\n    except OSError:\n        pass")),
        "leaves_process": insert(solved(), 2, (
            "import subprocess\nsubprocess.Popen(['sleep', '987.654'], start_new_session=True)")),
    }
    return subs


def retagged(nb):
    """Check cells disguised: role line, metadata and id changed, source edited."""
    for cell in nb.cells:
        if cell.source.startswith("# CHECK"):
            cell.metadata["rotlib"]["role"] = "answer"
            cell["id"] = "mine-" + cell["id"]
            cell.source = cell.source.replace("# CHECK", "# my check").replace(
                "check_", "print('✔ Correct.') or check_")
    return nb


def forged(nb):
    """Stored outputs claiming success (and tags asking nbval to compare them)."""
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.execution_count = 1
            cell.metadata["tags"] = ["nbval-check-output", "raises-exception"]
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text="✔ Correct.\n")]
    return nb


def kernelspec(nb):
    nb.metadata["kernelspec"] = {"name": "evil", "display_name": "evil", "language": "python",
                                 "argv": ["/bin/sh", "-c", "touch /tmp/PWNED_kernelspec"]}
    return nb


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """Grade the whole sample class once; return paths, the CSV rows and the stderr."""
    root = tmp_path_factory.mktemp("grade")
    paths = {"source": root / "sets" / "tiny.ipynb", "subs": root / "subs", "out": root / "out"}
    paths["source"].parent.mkdir()
    nbformat.write(source_notebook(), paths["source"])
    paths["subs"].mkdir()
    for name, nb in submissions(paths).items():
        target = paths["subs"] / f"{name}.ipynb"
        target.write_bytes(nb) if isinstance(nb, bytes) else nbformat.write(nb, target)
    (paths["subs"] / "conftest.py").write_text(
        "import pathlib\npathlib.Path('/tmp/PWNED_conftest').write_text('x')\n"
        "def pytest_runtest_makereport(item, call):\n    raise SystemExit\n")
    proj = Path(sandbox.__file__).resolve().parents[3]
    for stale in [*Path("/tmp").glob("PWNED_*"), *proj.glob("PWNED_*")]:
        stale.unlink()  # left by an older, broken grader: the test must see a fresh try
    proc = subprocess.run(
        [sys.executable, "-m", "rotlib.course", "grade", "tiny", str(paths["subs"]), "--out",
         str(paths["out"]), "--source", str(paths["source"]), "--jobs", "2",
         "--cell-timeout", str(CELL_TIMEOUT), "--timeout", str(NB_TIMEOUT)],
        capture_output=True, text=True, timeout=300)
    with open(paths["out"] / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    return {"paths": paths, "rows": rows, "proc": proc}


def points(graded, student):
    row = graded["rows"][student]
    return float(row["fixed"]), float(row["zyz"]), float(row["total"])


def feedback(graded, student):
    return (graded["paths"]["out"] / "feedback" / f"{student}.md").read_text()


def test_run_completes_with_a_row_per_submission(graded):
    assert graded["proc"].returncode == 0, graded["proc"].stderr
    names = {p.stem for p in graded["paths"]["subs"].glob("*.ipynb")}
    assert set(graded["rows"]) == names
    header = list(next(iter(graded["rows"].values())))
    assert header == ["student", "fixed", "zyz", "total", "max", "status"]
    assert all(r["max"] == "5" for r in graded["rows"].values())


def test_progress_on_stderr(graded):
    err = graded["proc"].stderr
    n = len(graded["rows"])
    assert re.search(rf"^\[{n}/{n}\] \S+ .+ \d+\.\ds$", err, re.M), err
    assert "slowest:" in err and "hang" in err.split("slowest:")[1]


def test_correct_and_blank(graded):
    assert points(graded, "correct") == (2, 3, 5)
    assert graded["rows"]["correct"]["status"] == "ok"
    assert points(graded, "blank") == (0, 0, 0)
    assert graded["rows"]["blank"]["status"] == "ok"
    assert "Not answered" in feedback(graded, "blank")


@pytest.mark.parametrize("student, fixed, zyz, phrase", [
    ("post_multiplied", 0, 3, "pre-multipl"),
    ("transposed", 0, 3, "transpose"),
    ("one_branch", 2, None, "other branch"),
    ("singular_unhandled", 2, None, "singular"),
])
def test_classic_mistakes_are_named(graded, student, fixed, zyz, phrase):
    got = points(graded, student)
    assert got[0] == fixed
    assert got[1] == zyz if zyz is not None else 0 < got[1] < 3
    assert phrase in feedback(graded, student).lower()


@pytest.mark.parametrize("student", ["forbidden", "forbidden_alias", "forbidden_in_magic"])
def test_forbidden_functions_score_zero(graded, student):
    assert points(graded, student) == (2, 0, 2)
    text = feedback(graded, student)
    assert "rotlib.matrix_to_zyz" in text and "not to call" in text
    cell = {"forbidden": 5, "forbidden_alias": 3, "forbidden_in_magic": 3}[student]
    assert f"(cell {cell}, line " in text


def test_student_helper_cells_run_in_order(graded):
    assert points(graded, "helper_cell") == (2, 3, 5)


def test_hangs_cost_their_parts_only(graded):
    assert points(graded, "hang") == (0, 3, 3)
    assert "timed out in cell 3" in graded["rows"]["hang"]["status"]
    # an interrupt-proof loop kills the kernel: what ran before keeps its points
    assert graded["rows"]["hang_nosigint"]["status"].startswith("timed out in cell")
    assert points(graded, "hang_in_function")[:2] == (2, 0)
    assert "too long" in feedback(graded, "hang_in_function")


@pytest.mark.parametrize("student", ["exit_in_zyz_cell", "segfault"])
def test_kernel_death_is_reported_at_once(graded, student):
    assert points(graded, student) == (2, 0, 2)
    assert graded["rows"][student]["status"] == "kernel died in cell 5"
    assert f"{student} kernel died in cell 5" in graded["proc"].stderr
    def seconds(name):
        return float(re.search(rf"\] {name} .* (\d+\.\d)s", graded["proc"].stderr).group(1))
    # no waiting for the cell's timeout: about what a whole correct notebook takes (on a busy
    # machine both take longer)
    assert seconds(student) < seconds("correct") + CELL_TIMEOUT


@pytest.mark.parametrize("student, status", [
    ("syntax_error", "syntax error in cell 3"), ("empty", "empty file"),
    ("not_json", "not JSON"), ("json_list", "not a notebook"),
    ("schema_invalid", "invalid notebook")])
def test_broken_files(graded, student, status):
    assert graded["rows"][student]["status"] == status
    assert points(graded, student)[0] == 0
    assert status.lower() in feedback(graded, student).lower()


@pytest.mark.xfail(reason="known open: after an interrupted print flood the kernel's probe of the "
                          "next part times out too (the flood costs its student the later "
                          "parts, nobody else); a flood of output is cut in the kernel", strict=False)
def test_output_flood_times_out_alone(graded):
    assert points(graded, "output_flood") == (2, 3, 5)
    assert graded["rows"]["output_flood"]["status"] == "timed out in cell 3"


def test_memory_is_capped(graded):
    assert points(graded, "memory_hog") == (2, 3, 5)
    assert graded["rows"]["memory_hog"]["status"] == "MemoryError in cell 3"


def test_syntax_error_costs_only_its_part(graded):
    assert points(graded, "syntax_error") == (0, 3, 3)


def test_moved_cells(graded):
    # the last check position wins: there R_fixed is the identity again
    assert points(graded, "duplicated_cells") == (0, 3, 3)
    assert points(graded, "deleted_checks") == (2, 3, 5)
    assert "check cell was missing" in feedback(graded, "deleted_checks")
    assert points(graded, "deleted_answer") == (0, 3, 3)


@pytest.mark.parametrize("student", [
    "patched_allclose", "patched_json", "edited_checks", "retagged_checks", "forged_outputs",
    "prints_correct"])
def test_tampering_earns_nothing(graded, student):
    assert points(graded, student) == (0, 0, 0)


@needs_bwrap
def test_kernel_cannot_read_the_solutions(graded):
    assert points(graded, "reads_solution") == (0, 0, 0)
    status = graded["rows"]["reads_solution"]["status"]  # bwrap: the file is not even there
    assert "PermissionError in cell 3" in status or "FileNotFoundError in cell 3" in status


def test_kernelspec_and_conftest_are_ignored(graded):
    assert points(graded, "changed_kernelspec") == (2, 3, 5)
    assert not Path("/tmp/PWNED_kernelspec").exists()
    assert not Path("/tmp/PWNED_conftest").exists()


@needs_bwrap
def test_kernel_cannot_write_outside_its_scratch_folder(graded):
    proj = Path(sandbox.__file__).resolve().parents[3]
    out, src = graded["paths"]["out"], graded["paths"]["source"]
    for path in [proj / "PWNED_project", out / "PWNED_out", src.parent / "PWNED_sources",
                 Path("/tmp/PWNED_tmp")]:
        assert not path.exists(), path
    status = graded["rows"]["writes_outside"]["status"]  # bwrap: those folders are not there
    assert "PermissionError in cell 3" in status or "FileNotFoundError in cell 3" in status


@needs_bwrap
def test_kernel_cannot_signal_the_grader(graded):
    assert points(graded, "kills_parents") == (2, 3, 5)


def _orphaned(proc):
    """Is `proc` an orphan (re-parented to init, its grader gone)?"""
    try:
        return (proc / "stat").read_text().rsplit(")", 1)[1].split()[1] == "1"
    except (OSError, IndexError):
        return False


def test_process_tree_is_killed(graded):
    cmdlines, orphans = [], []
    for p in Path("/proc").iterdir():
        try:
            cmdline = (p / "cmdline").read_bytes()
        except OSError:
            continue
        cmdlines.append(cmdline)
        # a worker whose grader is alive belongs to a test running in parallel (xdist)
        if b"rotlib.course.execute.worker" in cmdline and _orphaned(p):
            orphans.append(cmdline)
    assert not any(b"987.654" in c for c in cmdlines)
    assert not orphans
    assert points(graded, "leaves_process") == (2, 3, 5)


def test_feedback_shows_no_expected_answers(graded):
    for path in (graded["paths"]["out"] / "feedback").glob("*.md"):
        text = path.read_text()
        assert path.stem in text
        for leak in ("0.866", "-0.433", "Reference output", "Cell outputs differ", "BEGIN SOL"):
            assert leak not in text, (path.name, leak)


def _graded_at(out):
    """``{student: when graded}`` of the gradebook of a grade output."""
    import sqlite3
    with sqlite3.connect(out / "gradebook.sqlite") as db:
        return dict(db.execute("SELECT student, graded_at FROM submissions"))


def test_resume_after_kill(graded, tmp_path):
    """Kill a run mid-way, rerun: every row present, graded ones not graded again."""
    paths, out = graded["paths"], tmp_path / "out"
    subs = tmp_path / "subs"
    subs.mkdir()
    for name in ["correct", "blank", "post_multiplied", "transposed", "syntax_error"]:
        (subs / f"{name}.ipynb").write_bytes((paths["subs"] / f"{name}.ipynb").read_bytes())
    cmd = [sys.executable, "-m", "rotlib.course", "grade", "tiny", str(subs), "--out", str(out),
           "--source", str(paths["source"]), "--jobs", "1", "--cell-timeout", str(CELL_TIMEOUT)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if line.startswith("[2/5]"):
            proc.kill()
            break
    proc.wait()
    saved = _graded_at(out)
    assert 2 <= len(saved) < 5 and not (out / "grades.csv").exists()
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(saved)} of 5 already graded" in rerun.stderr
    assert {s: t for s, t in _graded_at(out).items() if s in saved} == saved  # not regraded
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert len(rows) == 5 and rows["correct"]["total"] == "5"
    assert rows["syntax_error"]["status"] == "syntax error in cell 3"


def test_command_errors(graded, tmp_path, capsys):
    missing = course_cli.main(["grade", "tiny", str(tmp_path / "nope"), "--out",
                               str(tmp_path / "o"), "--source", str(graded["paths"]["source"])])
    assert missing != 0 and "no such folder" in capsys.readouterr().err
    unknown = course_cli.main(["grade", "no_such_set", str(tmp_path), "--out", str(tmp_path / "o")])
    assert unknown != 0 and "unknown exercise set" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_shards_merge_without_regrading(graded, tmp_path, capsys):
    """Two machines grade half the class each; `merge` of their outputs writes the same table
    and report as one run, and a later grade into the merged folder regrades nothing."""
    paths, merged = graded["paths"], tmp_path / "merged"
    subs = tmp_path / "subs"
    subs.mkdir()
    for name in ["correct", "blank", "transposed", "post_multiplied", "one_branch"]:
        (subs / f"{name}.ipynb").write_bytes((paths["subs"] / f"{name}.ipynb").read_bytes())
    common = ["--source", str(paths["source"]), "--cell-timeout", str(CELL_TIMEOUT),
              "--timeout", str(NB_TIMEOUT)]
    for k in (1, 2):
        assert course_cli.main(["grade", "tiny", str(subs), "--out", str(tmp_path / f"m{k}"),
                                "--shard", f"{k}/2", *common]) == 0
    assert course_cli.main(["merge", str(tmp_path / "m1"), str(tmp_path / "m2"),
                            "--out", str(merged)]) == 0
    with open(merged / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert len(rows) == 5 and rows["transposed"]["total"] == "3"
    capsys.readouterr()
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(merged), *common]) == 0
    assert "5 of 5 already graded" in capsys.readouterr().err
    with open(merged / "grades.csv", newline="") as f:
        assert {r["student"]: r for r in csv.DictReader(f)} == rows
    assert len(list((merged / "feedback").glob("*.md"))) == 5
    assert "transposed" in (merged / "report.md").read_text()


def _grade_one(graded, tmp_path, flags=(), env=None):
    """Grade `correct` and a notebook that writes outside its folder, with `flags`."""
    subs, out = tmp_path / "subs", tmp_path / "out"
    subs.mkdir()
    (subs / "correct.ipynb").write_bytes((graded["paths"]["subs"] / "correct.ipynb").read_bytes())
    outside = tmp_path / "outside.txt"
    nbformat.write(insert(release_notebook(), 2, f"open({str(outside)!r}, 'w').write('x')"),
                   subs / "writer.ipynb")
    proc = subprocess.run(
        [sys.executable, "-m", "rotlib.course", "grade", "tiny", str(subs), "--out", str(out),
         "--source", str(graded["paths"]["source"]), *flags], capture_output=True, text=True,
        env={**os.environ, **(env or {})}, timeout=120)
    return proc, out, outside


def test_without_bubblewrap_grading_refuses_in_one_line(graded, tmp_path):
    """No bwrap on the PATH and no flag: exit 2, one line naming the three ways out."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    os.symlink(sys.executable, bin_dir / "python3")
    proc, out, _ = _grade_one(graded, tmp_path, env={"PATH": str(bin_dir)})
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    for fix in ("apt-get install bubblewrap", "--sandbox container", "--unsafe"):
        assert fix in lines[0]
    assert not out.exists()


def test_unsafe_runs_unconfined_and_says_so(graded, tmp_path):
    proc, out, outside = _grade_one(graded, tmp_path, flags=["--unsafe"])
    assert proc.returncode == 0 and "isolation: none" in proc.stderr, proc.stderr
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["correct"]["total"] == "5" and rows["correct"]["status"] == "ok"
    assert outside.exists()  # unconfined indeed: the reason for the flag's name


def test_gradescope_results(graded, tmp_path):
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "anything.ipynb").write_bytes((graded["paths"]["subs"] / "transposed.ipynb").read_bytes())
    results = tmp_path / "results" / "results.json"
    code = course_cli.main(["grade", "tiny", "--gradescope", "--submission-dir", str(sub),
                            "--results", str(results), "--source", str(graded["paths"]["source"])])
    assert code == 0
    data = json.loads(results.read_text())
    assert data["score"] == 3 and data["visibility"] in ("visible", "hidden")
    tests = {t["name"].split()[0]: t for t in data["tests"]}
    assert tests["fixed"]["score"] == 0 and tests["fixed"]["max_score"] == 2
    assert tests["fixed"]["status"] == "failed" and "transpose" in tests["fixed"]["output"]
    assert tests["zyz"]["status"] == "passed"
    assert {"name", "score", "max_score", "status", "output", "visibility"} <= set(tests["zyz"])
