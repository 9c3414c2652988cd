"""Each classic mistake, committed in a real set's answer cell, is named by the feedback:
the same verdict through the grader's path (emit + judge) and in the self-check."""
import re
from pathlib import Path

import numpy as np
import pytest

from rotlib.course.checks import plan_check
from rotlib.course.author.format import load_source

from test_checks import EXERCISES, probe, run_cells, self_check, student_cells

ZYZ_UP_SWAPPED = """r = R_a
theta = np.arctan2(r[2, 2], np.sqrt(1 - r[2, 2]**2))   # the text's Atan2(x, y) order
angles_up = (np.arctan2(r[0, 2], r[1, 2]), theta, np.arctan2(-r[2, 0], r[2, 1]))"""

NAIVE_ZYZ = '''def my_matrix_to_zyz(R, branch=1):
    """The general formulas only."""
    theta = np.arctan2(branch * np.sqrt(1 - R[2, 2]**2), R[2, 2])
    return np.array([np.arctan2(branch * R[1, 2], branch * R[0, 2]), theta,
                     np.arctan2(branch * R[2, 1], -branch * R[2, 0])])'''

ZYZ_NO_BRANCH = '''def my_matrix_to_zyz(R, branch=1):
    """Ignores the branch."""
    return my_zyz_up(R)

def my_zyz_up(R):
    if np.hypot(R[0, 2], R[1, 2]) <= 1e-15:
        return np.array([0.0, 0.0 if R[2, 2] > 0 else pi, np.arctan2(R[1, 0], R[1, 1])])
    return np.array([np.arctan2(R[1, 2], R[0, 2]), np.arccos(R[2, 2]), np.arctan2(R[2, 1], -R[2, 0])])'''

NAIVE_RPY = '''def my_matrix_to_rpy(R):
    return np.array([np.arctan2(R[1, 0], R[0, 0]), np.arcsin(-R[2, 0]), np.arctan2(R[2, 1], R[2, 2])])'''

NAIVE_AXIS_ANGLE = '''def my_matrix_to_axis_angle(R):
    theta = np.arccos((np.trace(R) - 1) / 2)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w / (2 * np.sin(theta)), theta'''

RAISING_RPY = '''def my_matrix_to_rpy(R):
    c = np.hypot(R[0, 0], R[1, 0])
    if c == 0:
        raise ZeroDivisionError("cos(theta) = 0")
    return np.array([np.arctan2(R[1, 0], R[0, 0]), np.arctan2(-R[2, 0], c), np.arctan2(R[2, 1], R[2, 2])])'''

# (set, part, wrong answer code, mistake code, words the message must contain)
MISTAKES = [
    ("composition", "compose_fixed",
     "R_fixed = rl.rotz(120, degrees=True) @ rl.roty(45, degrees=True) @ rl.rotx(-30, degrees=True)",
     "pre_post_swapped", ["post-multiplied", "fixed axis needs pre-multiplication"]),
    ("composition", "compose_current",
     "R_current = rl.rotx(-30, degrees=True) @ rl.roty(45, degrees=True) @ rl.rotz(120, degrees=True)",
     "pre_post_swapped", ["pre-multiplied", "current axis needs post-multiplication"]),
    ("composition", "compose_mixed",
     "d = np.radians\nR_mixed = rl.rotx(d(30)) @ rl.rotz(d(45)) @ rl.rotz(d(60)) @ rl.roty(d(-20)) @ rl.rotx(d(90))",
     "pre_post_swapped", ["post-multiplied"]),
    ("composition", "my_compose",
     "def my_compose(steps):\n    R = np.eye(3)\n    for a, t, f in steps:\n"
     "        S = {'x': rl.rotx, 'y': rl.roty, 'z': rl.rotz}[a](t)\n"
     "        R = R @ S if f == 'fixed' else S @ R\n    return R",
     "pre_post_swapped", ["multiplied where a rotation about a"]),
    ("composition", "undo", "R_undo = R_fixed", "transpose", ["inverse", "R^T was asked"]),
    ("composition", "compose_fixed", "R_fixed = rl.rotx(-30) @ rl.roty(45) @ rl.rotz(120)",
     "degrees_for_radians", ["degrees where radians"]),
    ("composition", "angle_between",
     "angle_between = np.arccos((np.trace(R_current.T @ R_fixed) - 1) / 2)",
     "radians_for_degrees", ["radians where degrees"]),
    ("zyz_euler", "angles_up", ZYZ_UP_SWAPPED, "atan2_swapped", ["Atan2(x, y)", "arctan2(y, x)"]),
    ("zyz_euler", "angles_up", "angles_up = rl.matrix_to_zyz(R_a, branch=-1)", "other_branch",
     ["other branch", "[0, pi]"]),
    ("zyz_euler", "angles_down", "angles_down = rl.matrix_to_zyz(R_a)", "other_branch",
     ["other branch", "[-pi, 0]"]),
    ("zyz_euler", "angles_up", "angles_up = rl.matrix_to_zyz(R_a, degrees=True)",
     "degrees_for_radians", ["degrees where radians"]),
    ("zyz_euler", "angles_up_deg", "angles_up_deg = rl.matrix_to_zyz(R_a)",
     "radians_for_degrees", ["radians where degrees"]),
    ("zyz_euler", "angles_up", "angles_up = rl.matrix_to_zyz(R_a.T)", "transpose", ["R^T"]),
    ("zyz_euler", "angles_up", "angles_up = rl.matrix_to_zyz(R_a)[::-1]", "phi_psi_swapped",
     ["swapped phi and psi"]),
    ("zyz_euler", "angles_s", "angles_s = (0.0, pi, np.arccos(R_s[2, 0] / np.sin(0.0)))",
     "singular_unhandled", ["singular case", "theta = 0 or pi"]),
    ("zyz_euler", "my_zyz", NAIVE_ZYZ, "singular_unhandled", ["singular case", "r13 = r23 = 0"]),
    ("zyz_euler", "my_zyz", ZYZ_NO_BRANCH, "other_branch", ["other branch"]),
    ("rpy", "forward", "R_rpy = rl.rotz(0.3) @ rl.roty(-0.8) @ rl.rotx(1.9)", "roll_yaw_swapped",
     ["swapped roll and yaw"]),
    ("rpy", "forward", "R_rpy = rl.rotx(0.3) @ rl.roty(-0.8) @ rl.rotz(1.9)", "pre_post_swapped",
     ["post-multiplied"]),
    ("rpy", "angles", "rpy_b = rl.matrix_to_rpy(R_b)[::-1]", "roll_yaw_swapped",
     ["swapped roll and yaw"]),
    ("rpy", "angles_deg", "rpy_b_deg = rl.matrix_to_rpy(R_b)", "radians_for_degrees",
     ["radians where degrees"]),
    ("rpy", "angles",
     "r = R_b\nrpy_b = (np.arctan2(r[0, 0], r[1, 0]), np.arctan2(np.hypot(r[0, 0], r[1, 0]), -r[2, 0]), np.arctan2(r[2, 2], r[2, 1]))",
     "atan2_swapped", ["Atan2"]),
    ("rpy", "gimbal", "rpy_g = (np.arctan2(0.0, 0.0) / 0.0, -pi / 2, 0.0)", "singular_unhandled",
     ["singular case", "+-pi/2"]),
    ("rpy", "my_rpy", NAIVE_RPY, "singular_unhandled", ["singular case", "r11 = r21 = 0"]),
    ("rpy", "my_rpy", RAISING_RPY, "singular_unhandled", ["singular case"]),
    ("axis_angle", "forward",
     "k = np.array([1.0, 2.0, 2.0])\nK = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])\n"
     "R_k = np.cos(1.3) * np.eye(3) + np.sin(1.3) * K + (1 - np.cos(1.3)) * np.outer(k, k)",
     "axis_not_normalized", ["without normalizing"]),
    ("axis_angle", "forward", "R_k = rl.axis_angle_to_matrix([1, 2, 2], -1.3)", "transpose",
     ["inverse"]),
    ("axis_angle", "angle", "theta_c = np.degrees(np.arccos((np.trace(R_c) - 1) / 2))",
     "degrees_for_radians", ["degrees where radians"]),
    ("axis_angle", "axis_angle", "k, t = rl.matrix_to_axis_angle(R_c)\nkt_c = (-k, t)", "transpose",
     ["(k, -theta)"]),
    ("axis_angle", "axis_angle", "k, t = rl.matrix_to_axis_angle(R_c)\nkt_c = (3 * k, t)",
     "axis_not_unit", ["not a unit vector"]),
    ("axis_angle", "at_pi",
     "t = np.arccos((np.trace(R_pi) - 1) / 2)\n"
     "kt_pi = (np.array([R_pi[2, 1] - R_pi[1, 2], R_pi[0, 2] - R_pi[2, 0], R_pi[1, 0] - R_pi[0, 1]]) / (2 * np.sin(t)), t)",
     "singular_unhandled", ["singular case"]),
    ("axis_angle", "my_axis_angle", NAIVE_AXIS_ANGLE, "singular_unhandled", ["singular case"]),
    ("capstone", "my_is_rotation",
     "def my_is_rotation(M):\n    return bool(np.allclose(M.T @ M, np.eye(3)))",
     "det_not_checked", ["reflections"]),
    ("capstone", "my_is_rotation",
     "def my_is_rotation(M):\n    return bool(np.array_equal(M.T @ M, np.eye(3)) and np.linalg.det(M) > 0)",
     "too_strict", ["rounding"]),
    ("capstone", "my_is_rotation",
     "def my_is_rotation(M):\n    return bool(abs(np.linalg.det(M) - 1) < 1e-9)",
     "orthonormality_not_checked", ["not orthonormal"]),
    ("capstone", "nearest", "R_near = M_noisy", "not_a_rotation", ["not a rotation"]),
    ("capstone", "nearest", "R_near = rl.rotx(0.4) @ rl.roty(1.0)", "not_nearest",
     ["not the one closest"]),
    ("capstone", "relative",
     "kt_rel = rl.matrix_to_axis_angle(rl.zyz_to_matrix(1.0, 0.4, -0.5).T @ rl.rpy_to_matrix(0.2, 0.5, -0.3))",
     "transpose", ["inverse"]),
    ("capstone", "zyz_tool",
     "zyz_tool = rl.matrix_to_zyz(rl.rotx(40, degrees=True) @ rl.rotz(25, degrees=True) @ rl.rotz(-70, degrees=True))",
     "wrong", ["not the right answer"]),
]


def _sets():
    return {name: load_source(EXERCISES / "source" / f"{name}.ipynb")
            for name in {m[0] for m in MISTAKES}}


SETS = _sets()


def numbers_of(value):
    """The significant numbers of an expected answer, as they would be printed."""
    flat = []
    for item in (value if isinstance(value, tuple) else (value,)):
        flat += list(np.ravel(np.asarray(item, dtype=float)))
    return {f"{x:.3f}" for x in flat if 0.05 < abs(x) and abs(abs(x) - 1) > 1e-3}


@pytest.mark.parametrize("name, part_id, code, mistake, words", MISTAKES,
                         ids=[f"{m[0]}-{m[1]}-{m[3]}" for m in MISTAKES])
def test_mistake_is_named(name, part_id, code, mistake, words):
    exercise = SETS[name]
    part = exercise.part(part_id)
    ns = run_cells(student_cells(exercise.notebook, {part_id: code}), tag=f"{name}-{part_id}")
    verdict, _ = probe(ns, part)
    assert verdict.mistake == mistake, verdict
    assert verdict.score < 1
    for word in words:
        assert word in verdict.message, (word, verdict.message)
    printed = self_check(ns, part)
    assert printed.startswith("✘")
    if not plan_check(part.check_source).is_function:   # same values: same sentence
        assert printed == verdict.message
    else:                                                 # public inputs: same mistake
        assert any(w in printed for w in words), printed
    expected = run_cells(student_cells(exercise.notebook))
    answer = plan_check(part.check_source).answer_expr
    if not callable(expected[answer]):
        shown = set(re.findall(r"-?\d+\.\d{3}", verdict.message + printed))
        assert not shown & numbers_of(expected[answer]), shown


FORBIDDEN = [
    ("zyz_euler", "my_zyz", "def my_matrix_to_zyz(R, branch=1):\n    return rl.matrix_to_zyz(R, branch=branch)",
     "rotlib.matrix_to_zyz"),
    ("zyz_euler", "my_zyz",
     "from scipy.spatial.transform import Rotation\n\ndef my_matrix_to_zyz(R, branch=1):\n"
     "    return Rotation.from_matrix(R).as_euler('ZYZ')", "scipy"),
    ("zyz_euler", "my_zyz", "from rotlib import matrix_to_zyz as m2z\n\n"
     "def my_matrix_to_zyz(R, branch=1):\n    return m2z(R, branch=branch)", "rotlib.matrix_to_zyz"),
    ("rpy", "my_rpy", "def helper(R):\n    return rl.matrix_to_rpy(R)\n\n"
     "def my_matrix_to_rpy(R):\n    return helper(R)", "rotlib.matrix_to_rpy"),
    ("axis_angle", "my_axis_angle",
     "def my_matrix_to_axis_angle(R):\n    return getattr(rl, 'matrix_to_axis_angle')(R)",
     "rotlib.matrix_to_axis_angle"),
    ("capstone", "my_is_rotation",
     "def my_is_rotation(M):\n    return bool(__import__('rotlib').is_rotation(M))", "dynamic"),
    ("composition", "my_compose", "def my_compose(steps):\n    return rl.compose(steps)",
     "rotlib.compose"),
]


@pytest.mark.parametrize("name, part_id, code, found", FORBIDDEN,
                         ids=[f"{f[0]}-{f[3]}" for f in FORBIDDEN])
def test_forbidden_function_is_reported(name, part_id, code, found):
    exercise = SETS.get(name) or load_source(EXERCISES / "source" / f"{name}.ipynb")
    part = exercise.part(part_id)
    plan = plan_check(part.check_source)
    verdict = plan.judge("{}", part.hidden_source, student_source=code)   # grader's path
    assert verdict.score == 0 and verdict.mistake == "forbidden" and found in verdict.message
    assert "not to call" in verdict.message
    ns = run_cells(student_cells(exercise.notebook, {part_id: code}), tag=f"forbid-{part_id}")
    printed = self_check(ns, part)                                        # self-check path
    assert "not to call" in printed and found in printed, printed
