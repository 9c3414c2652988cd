"""The transforms set (rigid motions): every named mistake, committed in the set's own answer
cell, is named the same way by the grader's path (the probe emitted in the kernel, judged in
the grader's process) and by the self-check (the CHECK cell run in the kernel); forbidden
inverses are refused on both paths; every correct form is accepted; the real ``grade`` command
gives the points the mistakes deserve."""
import csv
import re
import subprocess
import sys

import nbformat
import numpy as np
import pytest

import rotlib as rl
from rotlib.course.author.format import cell_role, load_source
from rotlib.course.grade.gradebook import Gradebook
from rotlib.course.report.escape import escape
from rotlib.course.checks import (MISTAKES, check_inverse_homogeneous_function, check_point,
                                  check_transform, plan_check)

from test_checks import EXERCISES, probe, run_cells, self_check, student_cells

SET = load_source(EXERCISES / "source" / "transforms.ipynb")

ROT = "Rot, Trans = rl.homogeneous_rotation, rl.homogeneous_translation\n"
PARTS = "R, d = H_current[:3, :3], H_current[:3, 3]\n"
BY_HAND = "H_inv = np.eye(4)\nH_inv[:3, :3], H_inv[:3, 3] = R.T, %s\n"
FUNCTION = ("def my_inverse_homogeneous(H):\n    R, d = H[:3, :3], H[:3, 3]\n"
            "    M = np.eye(4)\n    M[:3, :3], M[:3, 3] = %s, %s\n    return M")
CURRENT = 'Rot("z", a3, degrees=True) @ Trans("x", b) @ Rot("y", a4, degrees=True)'

# (part, wrong answer code, mistake code, words the message must contain)
CASES = [
    ("to_base", "p_0 = R_10.T @ np.array(p1) + d_10", "transpose", ["R^T where R was asked"]),
    ("to_base", "p_0 = R_10 @ np.array(p1)", "translation_missing", ["does not translate it"]),
    ("to_base", "p_0 = rl.rotz(a1) @ rl.rotx(a2) @ np.array(p1) + d_10",
     "degrees_for_radians", ["degrees where radians"]),
    ("to_base", "p_0 = rl.rotx(a2, degrees=True) @ rl.rotz(a1, degrees=True) @ np.array(p1) + d_10",
     "pre_post_swapped", ["wrong side"]),
    ("to_base", "p_0 = np.round(R_10 @ np.array(p1) + d_10, 3)", "rounded", ["about 3 decimals"]),
    ("to_camera", "q_1 = R_10.T @ np.array(q0) - d_10", "minus_d", ["-R^T d"]),
    ("to_camera", "q_1 = R_10 @ (np.array(q0) - d_10)", "transpose", ["R where R^T was asked"]),
    ("to_camera", "q_1 = R_10.T @ np.array(q0)", "translation_missing", ["does not translate"]),
    ("velocity", "v_0 = R_10 @ np.array(v1) + d_10", "translation_on_vector",
     ["translates a free vector", "(v, 0)"]),
    ("velocity", "v_0 = R_10.T @ np.array(v1)", "transpose", ["R^T where R was asked"]),
    ("h_current", ROT + 'H_current = Rot("y", a4, degrees=True) @ Trans("x", b) @ Rot("z", a3, degrees=True)',
     "pre_post_swapped", ["pre-multiplied every step about or along a current axis"]),
    ("h_current", ROT + f"H_current = ({CURRENT}).T", "bottom_row",
     ["not [0, 0, 0, 1]", "transposed"]),
    ("h_current", ROT + f"H = {CURRENT}\nH_current = np.vstack([H[:3], [1.0, 1.0, 1.0, 1.0]])",
     "bottom_row", ["not [0, 0, 0, 1]", "whatever R and d are"]),
    ("h_current", ROT + 'H_current = Rot("z", a3) @ Trans("x", b) @ Rot("y", a4)',
     "degrees_for_radians", ["degrees where radians"]),
    ("h_fixed", ROT + f"H_fixed = {CURRENT}", "pre_post_swapped",
     ["post-multiplied every step about or along a fixed axis"]),
    ("h_fixed", ROT + 'H_fixed = Rot("y", a4, degrees=True) @ Rot("z", a3, degrees=True) @ Trans("x", b)',
     "pre_post_swapped", ["post-multiplied step 2 about or along a fixed axis"]),
    ("h_inv", PARTS + BY_HAND % "-d", "minus_d", ["-R^T d"]),
    ("h_inv", "H_inv = H_current.copy()", "not_inverted", ["not its inverse"]),
    ("h_inv", PARTS + "H_inv = np.block([[R.T, (-R.T @ d)[:, None]], [np.ones((1, 4))]])",
     "bottom_row", ["not [0, 0, 0, 1]"]),
    ("h_inv", PARTS + "H_inv = np.eye(4)\nH_inv[:3, :3], H_inv[:3, 3] = R, -R.T @ d",
     "transpose", ["your inverse is R where R^T belongs"]),
    ("my_inverse", FUNCTION % ("R.T", "-d"), "minus_d", ["-R^T d", "failing: a general transform"]),
    ("my_inverse", "def my_inverse_homogeneous(H):\n    return H", "not_inverted",
     ["not its inverse"]),
    ("my_inverse", FUNCTION % ("R", "-R @ d"), "transpose", ["is R, not R^T"]),
    ("my_inverse", (FUNCTION % ("R.T", "-R.T @ d")).replace("return M", "M[3] = 1.0\n    return M"),
     "bottom_row", ["not [0, 0, 0, 1]"]),
]


@pytest.mark.parametrize("part_id, code, mistake, words", CASES,
                         ids=[f"{c[0]}-{c[2]}-{i}" for i, c in enumerate(CASES)])
def test_mistake_is_named_on_both_paths(part_id, code, mistake, words):
    part = SET.part(part_id)
    ns = run_cells(student_cells(SET.notebook, {part_id: code}), tag=f"transforms-{part_id}")
    verdict, _ = probe(ns, part)                                      # the grader's path
    assert verdict.mistake == mistake and verdict.score < 1, verdict
    for word in words:
        assert word in verdict.message, (word, verdict.message)
    printed = self_check(ns, part)                                    # the self-check
    assert printed.startswith("✘"), printed
    if not plan_check(part.check_source, part.params).is_function:   # same values: same line
        assert printed == verdict.message
    else:                                                             # public inputs: same mistake
        assert MISTAKES[mistake][0].split("{")[0] in printed, printed


FORBIDDEN = [
    ("h_inv", "H_inv = np.linalg.inv(H_current)", "numpy.linalg.inv"),
    ("my_inverse", "def my_inverse_homogeneous(H):\n    return rl.inverse_homogeneous(H)",
     "rotlib.inverse_homogeneous"),
    ("my_inverse", "from numpy.linalg import inv\n\ndef my_inverse_homogeneous(H):\n"
                   "    return inv(H)", "numpy.linalg.inv"),
    ("to_base", "p_0 = rl.transform_points(rl.homogeneous(R_10, d_10), p1)",
     "rotlib.transform_points"),
]


@pytest.mark.parametrize("part_id, code, found", FORBIDDEN, ids=[f[2] + f[0] for f in FORBIDDEN])
def test_forbidden_inverse_is_refused_on_both_paths(part_id, code, found):
    part = SET.part(part_id)
    ns = run_cells(student_cells(SET.notebook, {part_id: code}), tag=f"forbid-{part_id}")
    verdict, _ = probe(ns, part)
    assert verdict.score == 0 and verdict.mistake == "forbidden" and found in verdict.message
    printed = self_check(ns, part)
    assert "not to call" in printed and found in printed, printed


def test_other_correct_forms_are_accepted():
    other = {"to_base": "p_0 = (rl.homogeneous(R_10, d_10) @ np.append(p1, 1.0))[:3]",
             "to_camera": "q_1 = R_10.T @ q0 - R_10.T @ d_10",
             "velocity": "v_0 = list(R_10 @ v1)",
             "h_current": "H_current = rl.homogeneous(rl.rotz(a3, degrees=True), [0, 0, 0]) "
                          "@ rl.homogeneous(np.eye(3), [b, 0, 0]) @ "
                          "rl.homogeneous(rl.roty(a4, degrees=True), [0, 0, 0])",
             "h_inv": PARTS + "H_inv = rl.homogeneous(R.T, -R.T @ d)",
             "my_inverse": "def my_inverse_homogeneous(H):\n    R, d = rl.homogeneous_parts(H)\n"
                           "    return rl.homogeneous(R.T, -R.T @ d)"}
    ns = run_cells(student_cells(SET.notebook, other), tag="transforms-other")
    for part in SET.parts:
        verdict, _ = probe(ns, part)
        assert verdict.score == 1.0, (part.id, verdict)
        assert self_check(ns, part).startswith("✔"), part.id


def test_no_expected_numbers_in_the_feedback():
    ns = run_cells(student_cells(SET.notebook), tag="transforms-expected")
    R, d = ns["R_10"], ns["d_10"]
    wrong = {"to_base": R.T @ np.array(ns["p1"]) + d, "to_camera": R.T @ np.array(ns["q0"]) - d,
             "velocity": R @ np.array(ns["v1"]) + d, "h_current": ns["H_current"].T}
    for part_id, value in wrong.items():
        part = SET.part(part_id)
        answer = plan_check(part.check_source, part.params).answer_expr
        ns_wrong = dict(ns, **{answer: value})
        printed = self_check(ns_wrong, part)
        expected = {f"{x:.3f}" for x in np.ravel(ns[answer]) if abs(x) > 0.05}
        assert not set(re.findall(r"-?\d+\.\d{3}", printed)) & expected, printed


def test_checkers_called_directly():
    steps = [("z", 30, "fixed")]
    R = rl.rotz(30, degrees=True)
    assert _printed(check_point, R @ [1.0, 0, 0] + [0, 0, 1.0], steps=steps, d=[0, 0, 1.0],
                    p=[1.0, 0, 0], degrees=True).startswith("✔")
    H = rl.compose_homogeneous([("trans", "z", 2.0, "fixed")])
    assert _printed(check_transform, H, steps=[("trans", "z", 2.0, "fixed")]).startswith("✔")
    assert "not_answered" not in _printed(check_transform, None, steps=[("rot", "x", 1.0, "fixed")])
    assert "All 9 test cases pass" in _printed(check_inverse_homogeneous_function,
                                               rl.inverse_homogeneous)


def _printed(checker, answer, **problem):
    import contextlib
    import io
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        checker(answer, **problem)
    return out.getvalue().strip()


def _release_with(answers):
    nb = nbformat.read(EXERCISES / "release" / "transforms.ipynb", as_version=4)
    for cell in nb.cells:
        role = cell_role(cell)
        if role and role.role == "ANSWER" and role.part in answers:
            cell.source = f"# ANSWER {role.part}\n{answers[role.part]}"
    return nb


def test_grade_command_names_the_mistakes(tmp_path):
    """The real grader, as a teacher runs it: the solutions earn full marks, each mistaken
    notebook loses the part's points and its feedback names the mistake."""
    solved = {cell_role(c).part: c.source.split("\n", 1)[1] for c in SET.notebook.cells
              if cell_role(c) and cell_role(c).role == "ANSWER"}
    subs = tmp_path / "subs"
    subs.mkdir()
    nbformat.write(_release_with(solved), subs / "solution.ipynb")
    chosen = {}                                    # one mistake per part per notebook
    for part_id, code, mistake, _ in CASES:
        if part_id == "h_inv":                     # the inverse of the right H, whatever H_current
            code = ROT + f"H_c = {CURRENT}\n" + code.replace("H_current", "H_c")
        k = sum(1 for p, _ in chosen if p == part_id)
        chosen[(part_id, k)] = (code, mistake)
    for k in range(4):
        answers = dict(solved, **{p: code for (p, j), (code, _) in chosen.items() if j == k})
        nbformat.write(_release_with(answers), subs / f"mistakes{k}.ipynb")
    nbformat.write(_release_with(dict(solved, my_inverse="import numpy.linalg as la\n\n"
                                      "def my_inverse_homogeneous(H):\n    return la.inv(H)",
                                      h_inv="H_inv = np.linalg.inv(H_current)")),
                   subs / "inverted.ipynb")       # numpy's inverse, forbidden in both parts
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "transforms",
                           str(subs), "--out", str(tmp_path / "out"), "--jobs", "1"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    rows = {r["student"]: r for r in csv.DictReader(open(tmp_path / "out" / "grades.csv"))}
    assert rows["solution"]["status"] == "ok"
    assert float(rows["solution"]["total"]) == float(rows["solution"]["max"]) - 2   # WRITTEN: 0 until graded
    results = Gradebook(tmp_path / "out" / "gradebook.sqlite").results("transforms")
    assert results["inverted"]["parts"]["my_inverse"]["points"] == 0   # numpy's inv is absent
    assert results["inverted"]["parts"]["h_inv"]["points"] == 0
    for k in range(4):
        result = {"result": results[f"mistakes{k}"]}
        feedback = next((tmp_path / "out").rglob(f"*mistakes{k}*.md")).read_text()
        for (part_id, j), (_, mistake) in chosen.items():
            if j == k:
                assert float(rows[f"mistakes{k}"][part_id]) < SET.part(part_id).points, part_id
                assert result["result"]["parts"][part_id]["mistake"] == mistake, part_id
                assert escape(MISTAKES[mistake][0].split("{")[0]) in feedback, mistake


@pytest.mark.parametrize("decimals", [2, 3, 4])
def test_a_rounded_point_is_named_with_its_decimals(decimals, capsys):
    # a learner trial saw "to about  only" (no number) at 3-4 decimals and nothing at 2
    R = rl.rotz(152, degrees=True) @ rl.rotx(51, degrees=True)
    steps = [("z", 152, "current"), ("x", 51, "current")]
    check_point(np.round(R @ [-3, 2, 5] + [1, -1, 3], decimals), steps=steps, d=[1, -1, 3],
                p=[-3, 2, 5], degrees=True)
    assert f"about {decimals} decimals only" in capsys.readouterr().out
