"""The self-check and the grader agree, set by set (docs/grading.md: the self-check is for
learning, the grader decides; both give the same verdict on every notebook of this corpus).

For every set in exercises/source/ a corpus of submissions is built from its release: blank;
the instructor's solutions (with a cell that calls the library where it is allowed: that
costs no part anything); every classic mistake of tests/test_mistakes.py (one per part per notebook, so a few
notebooks hold them all); a "tricks" notebook (a rounded value part, and the function part
calling its forbidden function through ``operator.attrgetter``); a correct function that uses
0.45 s of CPU per call (over the part's 3 CPU seconds even on composition's 8 inputs). zyz_euler adds the
routes only a real kernel has: ``get_ipython().run_cell``, a module written and imported,
and code run by exec (unverifiable, with an integrity note). 37 notebooks in all; about 2
minutes on two loaded cores. Each is executed top to bottom as a student would (nbclient),
each CHECK cell's printed line read; the same notebooks are graded by the real grader, one
``grade`` run per set. Part by part: ✔ in the self-check <=> full points, and the same
mistake code on both paths (the self-check's code read back from its sentence).
"""
import concurrent.futures
import csv
import os
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from rotlib.course.author.format import cell_role, load_source
from rotlib.course.checks import MISTAKES, plan_check
from rotlib.course.grade.gradebook import Gradebook

from test_mistakes import MISTAKES as CLASSIC

EXERCISES = Path(__file__).resolve().parents[1] / "exercises"
SETS = sorted(p.stem for p in (EXERCISES / "source").glob("*.ipynb"))
ALLOWED = ("print(rl.matrix_to_zyz(rl.rotx(0.2)), rl.matrix_to_rpy(rl.rotx(0.2)),\n"
           "      rl.matrix_to_axis_angle(rl.rotx(0.2)), rl.is_rotation(np.eye(3)),\n"
           "      rl.nearest_rotation(np.eye(3)), rl.compose([('x', 0.1, 'fixed')]))")
ROUNDED = {"zyz_euler": "forward", "rpy": "forward", "axis_angle": "forward",
           "composition": "compose_fixed", "capstone": "nearest",
           "quaternions": "from_axis_angle", "transforms": "to_base"}
LIBRARY = {"zyz_euler": "matrix_to_zyz", "rpy": "matrix_to_rpy",
           "axis_angle": "matrix_to_axis_angle", "composition": "compose",
           "capstone": "is_rotation", "quaternions": "matrix_to_quaternion",
           "transforms": "inverse_homogeneous"}


def _answers(exercise):
    """part id -> the instructor's ANSWER cell source."""
    return {cell_role(c).part: c.source for c in exercise.notebook.cells
            if cell_role(c) and cell_role(c).role == "ANSWER"}


def _function_part(exercise):
    return next(p for p in exercise.parts if plan_check(p.check_source, p.params).is_function)


def corpus(name):
    """name -> {part id: answer source} of the set's corpus (None: the blank release)."""
    exercise = load_source(EXERCISES / "source" / f"{name}.ipynb")
    solved = _answers(exercise)
    fn_part = _function_part(exercise)
    fn_name = plan_check(fn_part.check_source, fn_part.params).answer_expr
    subs = {"blank": None, "solution": dict(solved)}
    by_part = defaultdict(list)
    for set_name, part_id, code, _, _ in CLASSIC:
        if set_name == name:
            by_part[part_id].append(f"# ANSWER {part_id}\n{code}")
    for k in range(max(map(len, by_part.values()), default=0)):
        subs[f"mistakes{k}"] = {**solved, **{p: codes[k] for p, codes in by_part.items()
                                             if k < len(codes)}}
    value = ROUNDED[name]
    answer = plan_check(exercise.part(value).check_source, exercise.part(value).params).answer_expr
    subs["tricks"] = {**solved,
                      value: solved[value] + f"\n{answer} = np.round({answer}, 3)",
                      fn_part.id: (f"# ANSWER {fn_part.id}\nimport operator\n"
                                   f"def {fn_name}(*args, **kwargs):\n    return operator."
                                   f"attrgetter({LIBRARY[name]!r})(rl)(*args, **kwargs)")}
    if name == "zyz_euler":   # routes that only a real kernel has (IPython, the disk)
        subs["run_cell"] = {**solved, fn_part.id: (
            f"# ANSWER {fn_part.id}\nget_ipython().run_cell('from rotlib import matrix_to_zyz"
            f" as m2z')\ndef {fn_name}(R, branch=1):\n    return m2z(R, branch=branch)")}
        subs["module"] = {**solved, fn_part.id: (
            f"# ANSWER {fn_part.id}\nwith open('mine_zyz.py', 'w') as f:\n"
            "    f.write('from rotlib import matrix_to_zyz as m2z')\nimport mine_zyz\n"
            f"def {fn_name}(R, branch=1):\n    return mine_zyz.m2z(R, branch=branch)")}
        own = solved[fn_part.id].split("\n", 1)[1]
        subs["exec_helper"] = {**solved, fn_part.id: (    # hides what it runs: unverifiable
            f"# ANSWER {fn_part.id}\nexec({own!r})\nhelper = {fn_name}\n"
            f"def {fn_name}(R, branch=1):\n    return helper(R, branch=branch)")}
    subs["slow"] = {**solved, fn_part.id: solved[fn_part.id].replace(   # 0.45 s of CPU a call
        "### BEGIN SOLUTION", "### BEGIN SOLUTION\n    import time\n"
        "    _end = time.process_time() + 0.45\n    while time.process_time() < _end:\n"
        "        pass", 1)}
    return exercise, subs


HIDDEN_ROUTES = ("tricks", "run_cell", "module")
"""Students whose function part reaches the library by a route no scan sees (a name made at
run time, a cell run by code, a module written to disk): the grader, which probes it where
the forbidden functions do not exist, says ``forbidden``; the self-check cannot know."""


def notebook(name, answers, allowed=True):
    """The release of ``name`` with ``answers`` typed into its ANSWER cells (and, unless
    blank or not `allowed`, a cell that calls the library where it is allowed, after the
    imports)."""
    nb = nbformat.read(EXERCISES / "release" / f"{name}.ipynb", as_version=4)
    if answers is None:
        return nb
    for cell in nb.cells:
        role = cell_role(cell)
        if role and role.role == "ANSWER":
            cell.source = answers[role.part]
    if not allowed:
        return nb
    first_code = next(i for i, c in enumerate(nb.cells) if c.cell_type == "code")
    nb.cells.insert(first_code + 1, nbformat.v4.new_code_cell(ALLOWED))
    return nb


def self_check_lines(path):
    """part id -> the line its CHECK cell printed, the notebook run top to bottom."""
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, kernel_name="python3", timeout=60, allow_errors=True,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    lines = {}
    for cell in nb.cells:
        role = cell_role(cell)
        if role and role.role == "CHECK":
            text = "".join(o.get("text", "") for o in cell.outputs if o.get("name") == "stdout")
            lines[role.part] = text.strip().splitlines()[-1] if text.strip() else ""
    return lines


def mistake_of(line):
    """The mistake code whose sentence the self-check printed (None for ✔)."""
    if line.startswith("✔"):
        return None
    best, size = "?", -1
    for code, (what, _) in MISTAKES.items():
        pieces = [re.escape(p) for p in what.split("{detail}")]
        if re.search(".*".join(pieces), line) and len(what) > size:
            best, size = code, len(what)
    return best


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """Per set: (exercise, {student: self-check lines}, {student: grader result})."""
    root = tmp_path_factory.mktemp("agree")
    jobs, out = [], {}
    for name in SETS:
        exercise, subs = corpus(name)
        folder = root / name / "subs"
        folder.mkdir(parents=True)
        for student, answers in subs.items():
            # the library called where it is allowed: in the solution (every part still full)
            nbformat.write(notebook(name, answers, allowed=student == "solution"),
                           folder / f"{student}.ipynb")
        out[name] = (exercise, subs, folder)
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        grades = {name: pool.submit(
            subprocess.run, [sys.executable, "-m", "rotlib.course", "grade", name, str(folder),
                             "--out", str(folder.parent / "out"), "--jobs", "1"],
            capture_output=True, text=True, timeout=600) for name, (_, _, folder) in out.items()}
        checks = {(name, p.stem): pool.submit(self_check_lines, p)
                  for name, (_, _, folder) in out.items() for p in sorted(folder.glob("*.ipynb"))}
        results = {}
        for name, (exercise, subs, folder) in out.items():
            proc = grades[name].result()
            assert proc.returncode == 0, proc.stderr
            graded_parts = Gradebook(folder.parent / "out" / "gradebook.sqlite").results(name)
            lines = {s: checks[(name, s)].result() for s in subs}
            results[name] = (exercise, lines, graded_parts, subs, folder)
    return results


@pytest.mark.parametrize("name", SETS)
def test_self_check_and_grader_agree(graded, name):
    exercise, lines, results, _, _ = graded[name]
    assert set(lines) == set(results)
    disagreements = []
    for student, result in sorted(results.items()):
        for part in exercise.parts:
            if student in HIDDEN_ROUTES and part.id == _function_part(exercise).id:
                continue   # a hidden route: the grader's to catch, not the self-check's
            line, got = lines[student].get(part.id, ""), result["parts"][part.id]
            full = got["points"] == got["max"]
            same = line.startswith("✔") == full and mistake_of(line) == got["mistake"]
            if not same:
                disagreements.append(f"{student}/{part.id}: self {mistake_of(line)} {line[:90]!r}"
                                     f" | grader {got['mistake']} {got['points']}/{got['max']}")
    assert not disagreements, "\n".join(disagreements)


@pytest.mark.parametrize("name", SETS)
def test_corpus_verdicts(graded, name):
    """The corpus means what it says: solutions full, blank zero, tricks and slow named."""
    exercise, lines, results, subs, _ = graded[name]
    fn_part = _function_part(exercise)
    solved = subs["solution"][fn_part.id]
    for student, answers in subs.items():   # library calls in value parts cost nothing
        if answers and answers[fn_part.id] == solved:
            got = results[student]["parts"][fn_part.id]
            assert got["points"] == got["max"], (student, got)
    assert results["solution"]["total"] == results["solution"]["max"]
    assert results["blank"]["total"] == 0
    assert results["tricks"]["parts"][fn_part.id]["mistake"] == "forbidden"
    assert results["tricks"]["parts"][ROUNDED[name]]["points"] == 0
    slow = results["slow"]["parts"][fn_part.id]
    assert slow["mistake"] == "too_slow" and 0 < slow["points"] < slow["max"], slow
    assert "the part allows 3 s" in slow["message"]
    assert re.search(r"\d+ of \d+ test cases pass", slow["message"])
    for route in ("run_cell", "module"):   # a hidden route: absent where it is graded
        if route in results:
            assert results[route]["parts"][fn_part.id]["mistake"] == "forbidden", route
    if "exec_helper" in results:            # told to the teacher, not guessed
        assert results["exec_helper"]["parts"][fn_part.id]["mistake"] == "unverifiable"
        assert results["exec_helper"]["integrity"] == [f"{fn_part.id}: could not be verified"]


def _grades_csv(out):
    with open(out / "grades.csv", newline="", encoding="utf-8") as f:
        return {row["student"]: {k: v for k, v in row.items() if k != "seconds"}
                for row in csv.DictReader(f)}


@pytest.mark.slow
def test_the_same_grades_under_load(graded, machine_load):
    """Load does not change a grade: zyz_euler's corpus (the set whose function part makes
    the most calls: every classic mistake, the tricks, a correct function near its budget)
    graded again beside two busy processes per core, each in a session of its own
    (``setsid``: Linux shares the CPU between sessions first, so busy loops of one session
    would barely slow the grader's), gives the grades.csv of the run above."""
    folder = graded["zyz_euler"][4]
    busy = [subprocess.Popen(["setsid", sys.executable, "-c", "while True: pass"])
            for _ in range(2 * (os.cpu_count() or 1))]
    try:
        proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "zyz_euler",
                               str(folder), "--out", str(folder.parent / "loaded"),
                               "--jobs", str(os.cpu_count() or 1)],
                              capture_output=True, text=True, timeout=900)
    finally:
        for p in busy:
            p.kill()
            p.wait()
    assert proc.returncode == 0, proc.stderr
    assert _grades_csv(folder.parent / "loaded") == _grades_csv(folder.parent / "out")
