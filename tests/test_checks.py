"""The checkers: full marks for the sources, zero for the releases, every correct form
accepted, the probe robust, forbidden functions found. Helpers here are shared with
test_mistakes.py."""
import contextlib
import io
import json
import linecache
import re
from pathlib import Path

import numpy as np
import pytest

import rotlib as rl
from rotlib.course.checks import (check_angles, check_axis_angle, check_inverse_function,
                                  check_rotation_angle, forbidden_uses, plan_check)
from rotlib.course.author.format import cell_role, load_source

EXERCISES = Path(__file__).resolve().parents[1] / "exercises"
SETS = sorted(p.stem for p in (EXERCISES / "source").glob("*.ipynb"))
MARKER = "@@ROTLIB-TEST-7f3a@@"


def run_cells(sources, tag="cell"):
    """Execute student cells in order in a fresh namespace, sources kept for ``inspect`` and
    in ``In`` (IPython's input history, which the self-check scopes forbidden names in)."""
    ns = {"__name__": "__main__", "In": [""]}
    for i, src in enumerate(sources):
        ns["In"].append(src)
        name = f"<{tag}-{i}>"
        linecache.cache[name] = (len(src), None, src.splitlines(True), name)
        with contextlib.redirect_stdout(io.StringIO()), np.errstate(all="ignore"):
            exec(compile(src, name, "exec"), ns)   # a wrong answer may divide by zero
    return ns


def student_cells(notebook, replace=None):
    """The code cells a student's run executes: no CHECK, no HIDDEN; ``replace`` maps part ids
    to new ANSWER code."""
    cells = []
    for cell in notebook.cells:
        role = cell_role(cell)
        if cell.cell_type != "code" or (role and role.role != "ANSWER"):
            continue
        if role and replace and role.part in replace:
            cells.append(f"# ANSWER {role.part}\n{replace[role.part]}")
        else:
            cells.append(cell.source)
    return cells


def probe(ns, part):
    """Emit the part's values from ``ns`` as the graded run would, and judge them."""
    plan = plan_check(part.check_source, getattr(part, "params", None))
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(plan.emit_code(part.hidden_source, MARKER), ns)
    lines = [ln for ln in out.getvalue().splitlines() if ln.startswith(MARKER)]
    assert len(lines) == 1, out.getvalue()
    cells = list(enumerate(ns.get("In", [""])[1:], start=1))   # what ran before the check
    return plan.judge(lines[0][len(MARKER):], part.hidden_source, cells), lines[0]


def self_check(ns, part, tag="check"):
    """What the CHECK cell prints in the student's kernel (its text in ``linecache``, as
    IPython keeps a cell's)."""
    source = part if isinstance(part, str) else part.check_source
    name = f"<{tag}-{abs(hash(source))}>"
    linecache.cache[name] = (len(source), None, source.splitlines(True), name)
    out = io.StringIO()
    ns.setdefault("In", [""]).append(source)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(source, name, "exec"), ns)
    finally:
        ns["In"].pop()
    return out.getvalue().strip()


@pytest.fixture(scope="module", params=SETS)
def exercise(request):
    return load_source(EXERCISES / "source" / f"{request.param}.ipynb")


def test_five_sets_with_four_to_eight_parts(exercise):
    assert len(SETS) >= 5
    assert 4 <= len(exercise.parts) <= 8
    assert all(p.points > 0 for p in exercise.parts)
    intro = exercise.notebook.cells[0].source
    assert "Practises" in intro
    links = re.findall(r"\(\.\./\.\./(notebooks/[\w.]+\.ipynb)\)", intro)
    assert links and all((EXERCISES.parent / link).exists() for link in links), links


def test_source_answers_get_full_marks(exercise):
    ns = run_cells(student_cells(exercise.notebook))
    for part in exercise.parts:
        verdict, _ = probe(ns, part)
        assert verdict.score == 1.0, (part.id, verdict)
        assert verdict.mistake is None
        assert self_check(ns, part).startswith("✔"), part.id


def test_release_placeholders_get_zero(exercise):
    import nbformat
    release = nbformat.read(EXERCISES / "release" / f"{exercise.name}.ipynb", as_version=4)
    ns = run_cells(student_cells(release))
    for part in exercise.parts:
        verdict, _ = probe(ns, part)
        assert verdict.score == 0.0 and verdict.mistake == "not_answered", (part.id, verdict)
        assert "Not answered yet" in self_check(ns, part)


def test_function_parts_have_hidden_inputs(exercise):
    for part in exercise.parts:
        plan = plan_check(part.check_source, part.params)
        assert plan.is_function == (part.hidden_source is not None), part.id
        if plan.is_function:
            assert plan.forbid, part.id


def test_nothing_emitted_scores_zero():
    plan = plan_check("# CHECK p 1\ncheck_rotation_angle(x, R=rl.rotx(0.3))")
    verdict = plan.judge(None, None)
    assert verdict.score == 0 and "could not be evaluated" in verdict.message
    assert plan.judge("not json", None).score == 0


def emit_judge(check_source, ns, hidden=None):
    """Judge whatever ``ns`` holds for a one-off CHECK cell."""
    plan = plan_check(check_source)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(plan.emit_code(hidden, MARKER), ns)
    line = out.getvalue().strip()
    assert line.startswith(MARKER) and line.count("\n") == 0
    return plan.judge(line[len(MARKER):], hidden), json.loads(line[len(MARKER):])


def test_probe_reports_errors_and_never_raises():
    check = "# CHECK f 1\ncheck_inverse_function(f, convention='zyz')"
    verdict, data = emit_judge(check, {})                      # f undefined
    assert "NameError" in data["value"]["error"] and verdict.mistake == "not_evaluated"

    def f(R):
        raise ZeroDivisionError("boom")
    verdict, data = emit_judge(check, {"f": f})
    assert all(o == {"error": "ZeroDivisionError: boom"} for o in data["outputs"])
    assert verdict.score == 0 and verdict.mistake == "raised"


def test_probe_limits_time_and_encodes_nan():
    def slow(R):
        while True:
            pass
    check = "# CHECK f 1\ncheck_inverse_function(f, convention='rpy')"
    verdict, data = emit_judge(check, {"f": slow}, "HIDDEN = [np.eye(3), rl.rotx(0.2)]")
    assert "TimeoutError" in data["outputs"][0]["error"] and verdict.mistake == "timeout"
    verdict, data = emit_judge("# CHECK a 1\ncheck_angles(a, R=rl.rotx(0.2))",
                               {"a": np.array([np.nan, 0.0, np.inf])})
    assert data["value"] == [{"$f": "nan"}, 0.0, {"$f": "inf"}]
    assert verdict.mistake == "not_finite"


def test_emit_code_holds_no_expected_value():
    R = rl.rotx(0.5) @ rl.roty(-1.2) @ rl.rotz(2.0)
    plan = plan_check("# CHECK a 2\ncheck_angles(a, R=rl.rotx(0.5) @ rl.roty(-1.2) @ rl.rotz(2.0))")
    code = plan.emit_code(None, MARKER)
    for x in np.concatenate([rl.matrix_to_zyz(R), R.ravel()]):
        assert f"{x:.4f}" not in code


@pytest.mark.parametrize("source", [
    "check_matrix(R)",                                   # no CHECK line
    "# CHECK p\ncheck_matrix(R)",                         # no points
    "# CHECK p 1\nprint(1)",                              # not a checker
    "# CHECK p 1\ncheck_matrix(R); check_matrix(R)",      # two statements
    "# CHECK p 1\ncheck_matrix(R, steps=open('x'))",      # not problem data
    "# CHECK p 1\ncheck_matrix(R, steps=__import__('os'))",
    "# CHECK p 1\ncheck_matrix(R + 1, steps=[])",         # answer not a name
])
def test_malformed_check_cells_are_refused(source):
    with pytest.raises(ValueError):
        plan_check(source)


def verdict_of(checker, answer, **problem):
    """The self-check's printed line."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert checker(answer, **problem) is None
    return out.getvalue().strip()


R_A = rl.rotx(0.5) @ rl.roty(-1.2) @ rl.rotz(2.0)


@pytest.mark.parametrize("answer", [
    rl.matrix_to_zyz(R_A),
    rl.matrix_to_zyz(R_A) + np.array([2 * np.pi, -2 * np.pi, 4 * np.pi]),   # 2 pi apart
    list(rl.matrix_to_zyz(R_A)), tuple(rl.matrix_to_zyz(R_A)),
])
def test_every_form_of_euler_angles_is_accepted(answer):
    assert verdict_of(check_angles, answer, R=R_A, convention="zyz", branch=1).startswith("✔")


def test_any_singular_solution_and_both_axis_signs_are_accepted():
    R = rl.rotz(0.9)                                     # theta = 0: only phi + psi counts
    for phi in (0.0, 0.3, -2.0):
        assert verdict_of(check_angles, (phi, 0.0, 0.9 - phi), R=R, branch=-1).startswith("✔")
    k, t = rl.matrix_to_axis_angle(R_A)
    for pair in [(k, t), (-k, -t), (k, t + 2 * np.pi), (list(k), float(t))]:
        assert verdict_of(check_axis_angle, pair, R=R_A).startswith("✔")
    assert verdict_of(check_rotation_angle, -t, R=R_A).startswith("✔")
    assert verdict_of(check_rotation_angle, np.degrees(t), R=R_A, degrees=True).startswith("✔")


@pytest.mark.parametrize("answer", [None, "text", [1, 2], np.eye(4), {"a": 1}, lambda: 1])
def test_strange_answers_never_raise(answer):
    for checker, problem in [(check_angles, {"R": R_A}), (check_axis_angle, {"R": R_A}),
                             (check_inverse_function, {"convention": "zyz"})]:
        assert verdict_of(checker, answer, **problem).startswith("✘")


FORBID = ["rotlib.matrix_to_zyz", "scipy"]


@pytest.mark.parametrize("source, found", [
    ("def f(R):\n    return rl.matrix_to_zyz(R)", "rotlib.matrix_to_zyz"),
    ("def f(R):\n    return rotlib.euler.matrix_to_zyz(R)", "rotlib.matrix_to_zyz"),
    ("from rotlib import matrix_to_zyz as m\nm(R)", "rotlib.matrix_to_zyz"),
    ("from rotlib import *", "rotlib.matrix_to_zyz"),
    ("import scipy.spatial.transform as T", "scipy"),
    ("from scipy.spatial.transform import Rotation", "scipy"),
    ("import rotlib as r\nr.matrix_to_zyz(R)", "rotlib.matrix_to_zyz"),
    ("getattr(rl, 'matrix_to_zyz')(R)", "rotlib.matrix_to_zyz"),
    ("__import__('rotlib').matrix_to_zyz(R)", "dynamic"),
    ("import importlib\nimportlib.import_module('scipy')", "dynamic"),
    ("eval('rl.matrix_' + 'to_zyz(R)')", "dynamic"),
    ("getattr(rl, 'matrix_to_' + 'zyz')(R)", "computed name"),
    ("vars(rl)['matrix_to_zyz'](R)", "computed name"),
    ("rl.__dict__['matrix_to_zyz'](R)", "computed name"),
])
def test_forbidden_uses_are_found(source, found):
    uses = forbidden_uses(source, FORBID)
    assert uses and any(found in u for u in uses), uses


@pytest.mark.parametrize("source", [
    "def f(R):\n    # not rl.matrix_to_zyz\n    return np.arctan2(R[1, 2], R[0, 2])",
    "def f(R):\n    '''my own matrix_to_zyz'''\n    return rl.zyz_to_matrix(0, 0, 0)",
    "x = rl.matrix_to_rpy(R)",
    "def f(R):\n    return getattr(np, 'arctan2')(R[1, 2], R[0, 2])",
    "def f(R):\n    n = getattr(R, 'shape')[0]\n    return vars(R)",
])
def test_clean_code_is_not_flagged(source):
    assert forbidden_uses(source, FORBID) == []


# -- the problem data cannot be changed from the notebook ----------------------------------

def test_a_scratch_pi_does_not_fail_a_correct_answer(exercise):
    """The student's ``pi = 3.14`` after the answers: every check still passes, in the
    self-check (the data is re-read from the CHECK cell's text) and in the grader's path."""
    ns = run_cells(student_cells(exercise.notebook))
    ns["pi"] = 3.14
    for part in exercise.parts:
        assert self_check(ns, part).startswith("✔"), part.id
        assert probe(ns, part)[0].score == 1.0, part.id


def test_problem_data_is_evaluated_with_the_checkers_own_names():
    R = rl.rotx(np.pi / 3) @ rl.rotz(0.2)
    ns = {"a": rl.matrix_to_zyz(R), "rl": rl, "np": np, "pi": 3.14,
          "check_angles": check_angles}
    check = "# CHECK a 1\ncheck_angles(a,\n             R=rl.rotx(pi / 3) @ rl.rotz(0.2))"
    assert self_check(ns, check).startswith("✔")
    assert emit_judge(check, ns)[0].score == 1.0
    # a keyword that is not plain problem data keeps the value the notebook passed
    ns.update(R_mine=R, pi=np.pi)
    assert self_check(ns, "check_angles(a, R=R_mine)").startswith("✔")
    ns["R_mine"] = rl.rotx(0.1)
    assert self_check(ns, "check_angles(a, R=R_mine)").startswith("✘")


def test_name_error_in_a_notebook_shows_a_hint():
    """Out of order (CHECK before ANSWER) in a real kernel: the usual error, then a hint."""
    import nbformat
    from nbclient import NotebookClient
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(src) for src in [
        "import numpy as np\nimport rotlib as rl\nfrom rotlib.course.checks import check_angles",
        "# CHECK angles_up 3\ncheck_angles(angles_up, R=rl.rotx(0.5))",
        "angles_up = rl.matrix_to_zyz(rl.rotx(0.5))\npi = 3.14",
        "# CHECK angles_up 3\ncheck_angles(angles_up, R=rl.rotx(pi / 6 + 0.5 - pi / 6))"]])
    NotebookClient(nb, timeout=60, kernel_name="python3", allow_errors=True).execute()
    outputs = nb.cells[1].outputs
    assert [o.output_type for o in outputs] == ["error", "stream"]
    assert outputs[0].ename == "NameError"
    assert outputs[1].text.strip() == ("Hint: `angles_up` is not defined: run the cells above "
                                       "first, from the setup cell down (Run > Run All Above).")
    assert nb.cells[3].outputs[0].text.startswith("✔")      # pi = 3.14 in the notebook


def test_no_hint_handler_outside_ipython():
    from rotlib.course.checks import hints
    assert hints.install() is False
    assert "`x` is not defined" in hints.hint(NameError("name 'x' is not defined"))


# -- singular inputs, accuracy, kinds of failing cases, rounding ---------------------------

from rotlib.course.checks.angles import (ROUND_TRIP_TOL, public_rotations,  # noqa: E402
                                         singular_distance)
from rotlib.course.checks._kinds import eval_hidden  # noqa: E402

INVERSE_PARTS = [("zyz_euler", "my_zyz", "zyz"), ("rpy", "my_rpy", "rpy"),
                 ("axis_angle", "my_axis_angle", "axis_angle")]


def _distances(matrices, convention):
    return [singular_distance(R, convention)[0] for R in matrices]


@pytest.mark.parametrize("name, part_id, convention", INVERSE_PARTS)
def test_inputs_hold_exact_singular_and_near_singular_matrices(name, part_id, convention):
    exercise = load_source(EXERCISES / "source" / f"{name}.ipynb")
    hidden = eval_hidden(exercise.part(part_id).hidden_source)
    for inputs in (hidden, public_rotations(convention)):
        d = _distances(inputs, convention)
        assert sum(x <= 1e-15 for x in d) >= 3                     # exact zeros (to rounding)
        near = sorted(x for x in d if 1e-15 < x < 1e-3)
        assert near[0] < 2e-10 and near[-1] > 5e-5 and len(near) >= 3, near   # 1e-4 ... 1e-10


@pytest.mark.parametrize("name, part_id, convention", [INVERSE_PARTS[0], INVERSE_PARTS[2]])
def test_value_parts_at_the_singularity_are_exactly_singular(name, part_id, convention):
    exercise = load_source(EXERCISES / "source" / f"{name}.ipynb")
    singular = {"zyz_euler": "angles_s", "axis_angle": "at_pi"}[name]
    R = plan_check(exercise.part(singular).check_source).problem["R"]
    assert singular_distance(R, convention)[0] == 0.0


def test_a_function_off_by_1e8_is_inaccurate_and_the_case_kind_is_named():
    def nearly(R, branch=1):
        a = rl.matrix_to_zyz(R, branch=branch)
        return a + [1e-8, 0.0, 0.0] if abs(np.sin(a[1])) < 1e-3 else a
    printed = verdict_of(check_inverse_function, nearly, convention="zyz", branches=(1, -1))
    assert "not accurate enough" in printed and "more than 1e-10" in printed
    assert "failing: theta = 0; theta = pi; near-singular, about 1e-4 from theta = 0" in printed
    assert ROUND_TRIP_TOL == 1e-10


def test_only_one_branch_failing_is_named_with_its_branch():
    def bad_on_minus_one_at_pi(R, branch=1):
        a = rl.matrix_to_zyz(R, branch=branch)
        return a + [0.0, 0.0, 0.3] if branch == -1 and R[2, 2] < -0.999999 else a
    printed = verdict_of(check_inverse_function, bad_on_minus_one_at_pi, convention="zyz",
                         branches=(1, -1))
    assert "(failing: theta = pi on branch -1; near-singular, about 1e-7 from theta = pi on " \
           "branch -1; near-singular, about 1e-9 from theta = pi on branch -1)" in printed, printed
    assert not re.search(r"\d\.\d{3}", printed)            # no values of the hidden cases


R_MIX = rl.compose([("x", 30, "current"), ("z", 45, "current"), ("z", 60, "fixed")], degrees=True)


@pytest.mark.parametrize("checker, answer, problem", [
    ("check_matrix", np.round(R_MIX, 4),
     dict(steps=[("x", 30, "current"), ("z", 45, "current"), ("z", 60, "fixed")], degrees=True)),
    ("check_angles", np.round(np.degrees(rl.matrix_to_zyz(R_A)), 2), dict(R=R_A, degrees=True)),
    ("check_angles", np.round(rl.matrix_to_rpy(R_A), 3), dict(R=R_A, convention="rpy")),
    ("check_axis_angle", [np.round(rl.matrix_to_axis_angle(R_A)[0], 4),
                          round(float(rl.matrix_to_axis_angle(R_A)[1]), 4)], dict(R=R_A)),
    ("check_rotation_angle", round(float(np.degrees(rl.matrix_to_axis_angle(R_A)[1])), 2),
     dict(R=R_A, degrees=True)),
    ("check_nearest_rotation", np.round(R_A, 4), dict(M=R_A + 1e-3)),
])
def test_rounded_answers_are_named_without_the_answer(checker, answer, problem):
    from rotlib.course import checks
    printed = verdict_of(getattr(checks, checker), answer, **problem)
    assert re.match(r"✘ Your answer agrees with the right one to about [1-5] decimals? only", printed)
    assert not re.search(r"\d\.\d", printed)


# -- the checks' second pass: lesson tasks, both paths, and the hint ladder -----------------

from types import SimpleNamespace  # noqa: E402

from IPython.core.inputtransformer2 import TransformerManager  # noqa: E402

import nbformat  # noqa: E402

from rotlib.course.checks import MISTAKES, ladders  # noqa: E402

SETUP = ("import numpy as np\nimport rotlib as rl\nfrom rotlib.course.checks import "
         "check_angles, check_matrix, check_quaternion\npi = np.pi")


def both_paths(cells, check_call):
    """``(grader's verdict, self-check's line)`` for a lesson's check cell ``check_call``
    (the call alone, as lessons write it) after the cells ``cells``: the grader's path reads
    it as a one-off CHECK cell, the self-check runs it as the lesson does."""
    ns = run_cells([SETUP] + cells, tag="lesson")
    part = SimpleNamespace(check_source=f"# CHECK task 1\n{check_call}", params=None,
                           hidden_source=None)
    verdict, _ = probe(ns, part)
    return verdict, self_check(ns, check_call, tag="lesson-check")


FLIP, FLAT = "rl.rotz(0.9) @ np.diag([1.0, -1.0, -1.0])", "rl.rotz(0.9)"   # exact zeros
R_FLIP, R_FLAT = f"R_flip = {FLIP}", f"R_flat = {FLAT}"           # theta = pi, theta = 0
NAIVE = ("[np.arctan2(R[1, 2], R[0, 2]), np.arctan2(np.sqrt(1 - R[2, 2]**2), R[2, 2]), "
         "np.arctan2(R[2, 1], -R[2, 0])]")

LESSON_CASES = [   # (cells, check cell, mistake or None, words)
    # lesson 03, task 3 with an exactly singular R_flip: the naive formulas fail, named
    ([R_FLIP, "R = R_flip\nangles_3 = " + NAIVE], f'check_angles(angles_3, R={FLIP}, convention="zyz")',
     "singular_unhandled", ["singular case"]),
    ([R_FLIP, "angles_3 = [0.0, pi, -np.arctan2(-R_flip[0, 1], -R_flip[0, 0])]"],
     f'check_angles(angles_3, R={FLIP}, convention="zyz")', None, []),
    ([R_FLIP, "angles_3 = [0.0, pi, -np.arctan2(-R_flip[0, 0], -R_flip[0, 1])]"],   # typed literally
     f'check_angles(angles_3, R={FLIP}, convention="zyz")', "atan2_swapped", ["Atan2(x, y)"]),
    ([R_FLIP, "angles_3 = [0.0, 0.0, np.arctan2(R_flip[1, 0], R_flip[0, 0])]"],
     f'check_angles(angles_3, R={FLIP}, convention="zyz")', "singular_theta",
     ["theta is 0", "r33 = -1"]),
    # the same at theta = 0: phi + psi = Atan2(r11, r21)
    ([R_FLAT, "angles_0 = [0.0, 0.0, np.arctan2(R_flat[1, 0], R_flat[0, 0])]"],
     f'check_angles(angles_0, R={FLAT}, convention="zyz")', None, []),
    ([R_FLAT, "angles_0 = [0.0, 0.0, np.arctan2(R_flat[0, 0], R_flat[1, 0])]"],
     f'check_angles(angles_0, R={FLAT}, convention="zyz")', "atan2_swapped", ["Atan2(x, y)"]),
    ([R_FLAT, "angles_0 = [0.0, pi, np.arctan2(R_flat[1, 0], R_flat[0, 0])]"],
     f'check_angles(angles_0, R={FLAT}, convention="zyz")', "singular_theta",
     ["theta is pi", "r33 = +1"]),
    # lesson 07, task 4 on an axis with x != z: q[::-1] is no reorder there
    (["q = rl.matrix_to_quaternion(rl.axis_angle_to_matrix([1, 2, 0], pi / 2))\nq_T4 = q[::-1]"],
     "check_quaternion(q_T4, axis=[1, 2, 0], angle=pi / 2, scalar_last=True)", "scalar_reversed",
     ["(z, y, x, w)"]),
    (["q = rl.matrix_to_quaternion(rl.axis_angle_to_matrix([1, 2, 0], pi / 2))\nq_T4 = q[[1, 2, 3, 0]]"],
     "check_quaternion(q_T4, axis=[1, 2, 0], angle=pi / 2, scalar_last=True)", None, []),
    # lesson 01, task 4 and lesson 03, task 1: the shortcut the task names is forbidden
    (["R_d = rl.compose([('x', 30, 'current'), ('z', 60, 'fixed')], degrees=True)"],
     'check_matrix(R_d, steps=[("x", 30, "current"), ("z", 60, "fixed")], degrees=True, '
     'forbid=["rotlib.compose"])', "forbidden", ["rotlib.compose", "not to call"]),
    (["R_d = rl.rotz(60, degrees=True) @ rl.rotx(30, degrees=True)"],
     'check_matrix(R_d, steps=[("x", 30, "current"), ("z", 60, "fixed")], degrees=True, '
     'forbid=["rotlib.compose"])', None, []),
    (["R_task = rl.rotx(0.5) @ rl.roty(-1.2)\nangles_1 = rl.matrix_to_zyz(R_task)"],
     'check_angles(angles_1, R=rl.rotx(0.5) @ rl.roty(-1.2), convention="zyz", branch=1, '
     'forbid=["rotlib.matrix_to_zyz", "scipy"])', "forbidden", ["rotlib.matrix_to_zyz"]),
    (["R_task = rl.rotx(0.5) @ rl.roty(-1.2)\nR = R_task\nangles_1 = " + NAIVE],
     'check_angles(angles_1, R=rl.rotx(0.5) @ rl.roty(-1.2), convention="zyz", branch=1, '
     'forbid=["rotlib.matrix_to_zyz", "scipy"])', None, []),
    # quadrant loss from np.arctan, in RPY too
    (["R = rl.rpy_to_matrix(2.5, 0.3, -2.0)\nrpy = [np.arctan(R[1, 0] / R[0, 0]), "
      "np.arctan(-R[2, 0] / np.hypot(R[0, 0], R[1, 0])), np.arctan(R[2, 1] / R[2, 2])]"],
     'check_angles(rpy, R=rl.rpy_to_matrix(2.5, 0.3, -2.0), convention="rpy")', "quadrant_lost",
     ["off by pi", "np.arctan2(y, x)"]),
]


@pytest.mark.parametrize("cells, check_call, mistake, words", LESSON_CASES,
                         ids=[f"{c[2] or 'ok'}-{i}" for i, c in enumerate(LESSON_CASES)])
def test_lesson_tasks_name_the_mistake_on_both_paths(cells, check_call, mistake, words):
    verdict, printed = both_paths(cells, check_call)
    assert verdict.mistake == mistake, verdict
    if mistake is None:
        assert verdict.score == 1 and printed.startswith("✔"), printed
        return
    assert verdict.score == 0 and printed.startswith("✘"), printed
    assert printed.startswith("✘ " + MISTAKES[mistake][0].split("{")[0]), printed
    for word in words:
        assert word in verdict.message and word in printed, (word, printed)
    assert "fails in the singular case" not in printed or mistake == "singular_unhandled"
    if mistake == "forbidden":   # the lesson's hint says what the task asks for instead
        assert "this task asks for" in printed and "this task" not in verdict.message


LESSONS = sorted((EXERCISES.parent / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", LESSONS, ids=[p.stem for p in LESSONS])
def test_a_lesson_hides_nothing_from_a_forbid_check(path):
    # forbid= in a lesson's check scans the lesson's own cells (as IPython's history holds
    # them, magics translated): nothing there may make every check unverifiable
    from rotlib.course.checks.forbid import scan
    from rotlib.course.checks.scope import statements
    cells = [TransformerManager().transform_cell(c.source)
             for c in nbformat.read(path, 4).cells if c.cell_type == "code"]
    forbidden, hidden = scan(statements(list(enumerate(cells, start=1))), ["rotlib.compose"])
    assert hidden == []


def test_the_hint_ladder_climbs_to_the_method_and_the_grader_gets_the_first_rung():
    from test_mistakes import ALL_ATAN2_ZYZ
    ns = run_cells([SETUP, "from rotlib.course.checks import check_inverse_function",
                    "# ANSWER my_zyz\n" + ALL_ATAN2_ZYZ], tag="ladder")
    check = ('check_inverse_function(my_matrix_to_zyz, convention="zyz", branches=(1, -1), '
             'forbid=["rotlib.matrix_to_zyz"])')
    ladders._TOLD.clear()
    hints = [self_check(ns, check, tag="ladder-check").rpartition(" Hint: ")[2] for _ in range(4)]
    rungs = ladders.LADDERS["check_inverse_function", "zyz", "inaccurate"]
    assert hints == [rungs[0], rungs[1], rungs[2], rungs[2]]
    assert "which" in rungs[0].lower() and "small entries" in rungs[0]        # which entries
    assert "lesson 03, section 6" in rungs[1] and "R_{z,phi} off" in rungs[1]
    assert "second row" in rungs[1]
    for rung in rungs:                                        # a method, never code
        assert "np." not in rung and "arctan2(" not in rung and "[" not in rung
    part = SimpleNamespace(check_source="# CHECK my_zyz 5\n" + check, params=None,
                           hidden_source=None)
    verdict, _ = probe(ns, part)
    assert verdict.mistake == "inaccurate" and verdict.message.endswith(rungs[0])
