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

def my_zyz_up(R):   # accurate (psi read from Rz(-phi) R, lesson 03), branch 1 only
    s = np.hypot(R[0, 2], R[1, 2])
    phi = 0.0 if s <= 1e-15 else np.arctan2(R[1, 2], R[0, 2])
    c, d = np.cos(phi), np.sin(phi)
    r13, r21, r22 = c * R[0, 2] + d * R[1, 2], c * R[1, 0] - d * R[0, 0], c * R[1, 1] - d * R[0, 1]
    theta = (0.0 if R[2, 2] > 0 else pi) if s <= 1e-15 else np.arctan2(r13, R[2, 2])
    return np.array([phi, theta, np.arctan2(r21, r22)])'''

NAIVE_RPY = """def my_matrix_to_rpy(R):
    return np.array([np.arctan2(R[1, 0], R[0, 0]), np.arcsin(-R[2, 0]), np.arctan2(R[2, 1], R[2, 2])])"""

NAIVE_AXIS_ANGLE = """def my_matrix_to_axis_angle(R):
    theta = np.arccos((np.trace(R) - 1) / 2)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w / (2 * np.sin(theta)), theta"""

LOOSE_ZYZ = '''def my_matrix_to_zyz(R, branch=1):
    """The text's formulas with a loose singular threshold."""
    s = np.hypot(R[0, 2], R[1, 2])
    if s < 1e-6:
        theta = 0.0 if R[2, 2] > 0 else branch * pi
        return np.array([0.0, theta, np.arctan2(R[1, 0], R[1, 1])])
    return np.array([np.arctan2(branch * R[1, 2], branch * R[0, 2]), np.arctan2(branch * s, R[2, 2]),
                     np.arctan2(branch * R[2, 1], -branch * R[2, 0])])'''

RAISING_RPY = """def my_matrix_to_rpy(R):
    c = np.hypot(R[0, 0], R[1, 0])
    if c == 0:
        raise ZeroDivisionError("cos(theta) = 0")
    return np.array([np.arctan2(R[1, 0], R[0, 0]), np.arctan2(-R[2, 0], c), np.arctan2(R[2, 1], R[2, 2])])"""

# The text's general formulas typed in the student's cell (the library's inverses are
# forbidden in these parts).
ZYZ = """def zyz(r, b=1):
    theta = np.arctan2(b * np.sqrt(1 - r[2, 2]**2), r[2, 2])
    return np.array([np.arctan2(b * r[1, 2], b * r[0, 2]), theta, np.arctan2(b * r[2, 1], -b * r[2, 0])])
"""
RPY = ("r = R_b\nrpy = np.array([np.arctan2(r[1, 0], r[0, 0]), "
       "np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0])), np.arctan2(r[2, 1], r[2, 2])])\n")
SKEW = "K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])\n"
RAW_K = "k = np.array([1.0, 2.0, 2.0])\n" + SKEW
UNIT_K = "k = np.array([1.0, 2.0, 2.0]) / 3\n" + SKEW
W_C = "w = np.array([R_c[2, 1] - R_c[1, 2], R_c[0, 2] - R_c[2, 0], R_c[1, 0] - R_c[0, 1]])\n"
DEG = "d = np.radians\n"
FIXED = "rl.rotx(a3, degrees=True) @ rl.roty(a2, degrees=True) @ rl.rotz(a1, degrees=True)"
COMPOSE_LOOP = ("def my_compose(steps):\n    R = np.eye(3)\n    for a, t, f in steps:\n"
                "        S = {'x': rl.rotx, 'y': rl.roty, 'z': rl.rotz}[a](%s)\n"
                "        R = %s\n    return R")

ALL_ATAN2_ZYZ = '''def my_matrix_to_zyz(R, branch=1):
    """What the old hint said: every angle from arctan2, theta from hypot, singular at 0."""
    h = np.hypot(R[0, 2], R[1, 2])
    if h == 0:
        theta = 0.0 if R[2, 2] > 0 else branch * pi
        return np.array([0.0, theta, np.arctan2(R[1, 0], R[0, 0] if R[2, 2] > 0 else R[1, 1])])
    return np.array([np.arctan2(branch * R[1, 2], branch * R[0, 2]), np.arctan2(branch * h, R[2, 2]),
                     np.arctan2(branch * R[2, 1], -branch * R[2, 0])])'''

NAIVE_QUATERNION = """def my_matrix_to_quaternion(R):
    w = np.sqrt(1 + np.trace(R)) / 2
    return np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)])"""
K_RAW = "np.array([2.0, -1.0, 2.0])"
ARCTAN_ZYZ = ("r = R_a\nangles_up = (np.arctan(r[1, 2] / r[0, 2]), "
              "np.arctan(np.sqrt(1 - r[2, 2]**2) / r[2, 2]), np.arctan(r[2, 1] / -r[2, 0]))")

# (set, part, wrong answer code, mistake code, words the message must contain)
MISTAKES = [
    # quaternions: the scalar moved by reversing, the inverse, the raw axis, degrees in cos/sin,
    # numpy's * for the Hamilton product, rounding, a half turn
    ("quaternions", "to_scalar_first", "q_first = q_scipy[::-1]", "scalar_reversed",
     ["reversed (q[::-1])", "(w, z, y, x)"]),
    ("quaternions", "to_scalar_last", "q_ros = q_c[::-1]", "scalar_reversed",
     ["reversed (q[::-1])", "(z, y, x, w)"]),
    ("quaternions", "from_axis_angle", f"q_k = np.array([np.cos(1.05), *(-np.sin(1.05) * {K_RAW} / 3)])",
     "conjugate", ["conjugate", "R^T where R was asked"]),
    ("quaternions", "from_axis_angle", f"q_k = np.array([np.cos(1.05), *(np.sin(1.05) * {K_RAW})])",
     "quaternion_axis_raw", ["without normalizing"]),
    ("quaternions", "to_scalar_first",
     "q_first = np.append(np.cos(65), np.sin(65) * np.array([1.0, 2.0, -2.0]) / 3)",
     "trig_of_degrees", ["in degrees", "work in radians"]),
    ("quaternions", "compose_fixed", "q_fixed = q_x * q_z", "elementwise_product",
     ["element-wise product", "Hamilton product"]),
    ("quaternions", "from_axis_angle",
     f"q_k = np.round(np.array([np.cos(1.05), *(np.sin(1.05) * {K_RAW} / 3)]), 3)",
     "rounded", ["about 3 decimals"]),
    ("quaternions", "compose_current", "q_current = np.round(hamilton(q_z, q_x), 2)",
     "rounded", ["about 2 decimals"]),
    ("quaternions", "my_quaternion", NAIVE_QUATERNION, "half_turn_unhandled",
     ["fails at a half turn", "largest of"]),
    # the singular case of ZYZ: the text's Atan2 typed literally, the other end, both at 0 and pi
    ("zyz_euler", "angles_s", "angles_s = (0.0, pi, -np.arctan2(-R_s[0, 0], -R_s[0, 1]))",
     "atan2_swapped", ["Atan2(x, y)", "arctan2(y, x)"]),
    ("zyz_euler", "angles_s", "angles_s = (0.0, 0.0, np.arctan2(R_s[1, 0], R_s[0, 0]))",
     "singular_theta", ["theta is 0", "r33 = -1", "other singular case"]),
    ("zyz_euler", "angles_up", ARCTAN_ZYZ, "quadrant_lost", ["off by pi", "np.arctan2(y, x)"]),
    ("zyz_euler", "angles_up", ZYZ + "angles_up = np.round(zyz(R_a), 2)", "rounded",
     ["about 2 decimals"]),
    ("zyz_euler", "my_zyz", ALL_ATAN2_ZYZ, "inaccurate",
     ["not accurate enough", "about 1e-10 from theta = 0", "small entries"]),
    ("capstone", "relative",
     "kt_rel = rl.matrix_to_axis_angle(rl.zyz_to_matrix(1.0, 0.4, -0.5) @ rl.rpy_to_matrix(0.2, 0.5, -0.3).T)",
     "wrong_frame", ["R^0_B (R^0_A)^T", "not the orientation of B relative to A"]),
    ("capstone", "relative",
     "k, t = rl.matrix_to_axis_angle(rl.rpy_to_matrix(0.2, 0.5, -0.3).T @ rl.zyz_to_matrix(1.0, 0.4, -0.5))\n"
     "kt_rel = (np.round(k, 2), round(float(t), 2))", "rounded", ["about 2 decimals"]),
    ("composition", "compose_fixed", f"R_fixed = np.round({FIXED}, 2)", "rounded",
     ["about 2 decimals"]),
    ("composition", "compose_fixed",
     "R_fixed = rl.rotz(a1, degrees=True) @ rl.roty(a2, degrees=True) @ rl.rotx(a3, degrees=True)",
     "pre_post_swapped", ["post-multiplied every rotation about a fixed axis",
                          "needs pre-multiplication"]),
    ("composition", "compose_current",
     "R_current = rl.rotx(a3, degrees=True) @ rl.roty(a2, degrees=True) @ rl.rotz(a1, degrees=True)",
     "pre_post_swapped", ["pre-multiplied every rotation about a current axis",
                          "needs post-multiplication"]),
    ("composition", "compose_mixed",
     DEG + "R_mixed = rl.rotx(d(30)) @ rl.rotz(d(45)) @ rl.rotz(d(60)) @ rl.roty(d(-20)) @ rl.rotx(d(90))",
     "pre_post_swapped", ["post-multiplied the rotations of steps 3 and 5 about a fixed axis"]),
    ("composition", "compose_mixed",     # one fixed step (the 3rd) post-multiplied
     DEG + "R_mixed = rl.rotx(d(90)) @ rl.rotx(d(30)) @ rl.rotz(d(45)) @ rl.rotz(d(60)) @ rl.roty(d(-20))",
     "pre_post_swapped", ["post-multiplied the rotation of step 3 about a fixed axis"]),
    ("composition", "compose_mixed",     # one current step (the 4th) pre-multiplied
     DEG + "R_mixed = rl.rotx(d(90)) @ rl.roty(d(-20)) @ rl.rotz(d(60)) @ rl.rotx(d(30)) @ rl.rotz(d(45))",
     "pre_post_swapped", ["pre-multiplied the rotation of step 4 about a current axis"]),
    ("composition", "my_compose", COMPOSE_LOOP % ("t", "R @ S if f == 'fixed' else S @ R"),
     "pre_post_swapped", ["multiplied every rotation about a"]),
    ("composition", "my_compose",
     COMPOSE_LOOP % ("t, degrees=True", "S @ R if f == 'fixed' else R @ S"),
     "radians_as_degrees", ["reads the angles as degrees, but they are radians"]),
    ("composition", "undo", "R_undo = R_fixed", "not_inverted",
     ["the rotation itself, not its inverse"]),
    ("composition", "compose_fixed", "R_fixed = rl.rotx(a3) @ rl.roty(a2) @ rl.rotz(a1)",
     "degrees_for_radians", ["degrees where radians"]),
    ("composition", "compose_fixed", f"R_fixed = np.round({FIXED}, 4)", "rounded",
     ["about 4 decimals", "not numbers copied from a printout"]),
    ("composition", "similarity", "R_in_1 = R_fixed @ rl.rotz(a5, degrees=True) @ R_fixed.T",
     "similarity_wrong", ["the inverse is on the wrong side", "not R expressed in frame 1"]),
    ("composition", "similarity", "R_in_1 = R_fixed @ rl.rotz(a5, degrees=True) @ R_fixed",
     "similarity_wrong", ["the text's misprint"]),
    ("composition", "similarity", "R_in_1 = rl.rotz(a5, degrees=True) @ R_fixed",
     "similarity_wrong", ["the frame reached after both rotations"]),
    ("composition", "similarity", "R_in_1 = rl.rotz(a5, degrees=True)",
     "similarity_wrong", ["R itself, written in frame 0"]),
    ("composition", "similarity", "R_in_1 = R_fixed.T @ rl.rotz(a5) @ R_fixed",
     "degrees_for_radians", ["degrees where radians"]),
    ("zyz_euler", "forward",
     "R_forward = rl.rotz(0.4, degrees=True) @ rl.roty(1.1, degrees=True) @ rl.rotz(-2.3, degrees=True)",
     "radians_as_degrees", ["reads the angles as degrees, but they are radians"]),
    ("zyz_euler", "angles_up", ZYZ_UP_SWAPPED, "atan2_swapped", ["Atan2(x, y)", "arctan2(y, x)"]),
    ("zyz_euler", "angles_up", ZYZ + "angles_up = zyz(R_a, -1)", "other_branch",
     ["other branch", "[0, pi]"]),
    ("zyz_euler", "angles_down", ZYZ + "angles_down = zyz(R_a)", "other_branch",
     ["other branch", "[-pi, 0]"]),
    ("zyz_euler", "angles_down", ZYZ + "angles_down = zyz(R_a) * [1, -1, 1]", "branch_theta_only",
     ["theta alone", "phi and psi change too"]),
    ("zyz_euler", "angles_up", ZYZ + "angles_up = np.degrees(zyz(R_a))",
     "degrees_for_radians", ["degrees where radians"]),
    ("zyz_euler", "angles_up_deg", "angles_up_deg = angles_up",
     "radians_for_degrees", ["radians where degrees"]),
    ("zyz_euler", "angles_up_deg", "angles_up_deg = np.round(np.degrees(angles_up), 2)",
     "rounded", ["about 2 decimals"]),
    ("zyz_euler", "angles_up", ZYZ + "angles_up = zyz(R_a.T)", "transpose", ["R^T"]),
    ("zyz_euler", "angles_up", ZYZ + "angles_up = zyz(R_a)[::-1]", "phi_psi_swapped",
     ["swapped phi and psi"]),
    ("zyz_euler", "angles_s", "angles_s = (0.0, pi, np.arccos(R_s[2, 0] / np.sin(0.0)))",
     "singular_unhandled", ["singular case", "theta = 0 or pi"]),
    ("zyz_euler", "angles_s", ZYZ + "angles_s = zyz(R_s)",      # the text's general formulas
     "singular_unhandled", ["singular case"]),
    ("zyz_euler", "angles_s", "angles_s = (0.0, pi, np.arctan2(-R_s[0, 1], -R_s[0, 0]))",
     "sign_error", ["at theta = pi only phi - psi is determined", "wrong sign"]),
    ("zyz_euler", "my_zyz", NAIVE_ZYZ, "singular_unhandled",
     ["singular case", "r13 = r23 = 0", "failing: theta = 0; theta = pi"]),
    ("zyz_euler", "my_zyz", LOOSE_ZYZ, "inaccurate",
     ["not accurate enough", "failing: near-singular, about 1e-8 from theta = 0"]),
    ("zyz_euler", "my_zyz", ZYZ_NO_BRANCH, "other_branch",
     ["other branch", "failing: a general rotation on branch -1"]),
    ("rpy", "forward", "R_rpy = rl.rotz(0.3) @ rl.roty(-0.8) @ rl.rotx(1.9)", "roll_yaw_swapped",
     ["swapped roll and yaw"]),
    ("rpy", "forward", "R_rpy = rl.rotx(0.3) @ rl.roty(-0.8) @ rl.rotz(1.9)", "pre_post_swapped",
     ["post-multiplied"]),
    ("rpy", "angles", RPY + "rpy_b = rpy[::-1]", "roll_yaw_swapped", ["swapped roll and yaw"]),
    ("rpy", "angles", RPY + "rpy_b = rpy * [1, -1, 1]", "sign_error",
     ["the pitch theta has the wrong sign"]),
    ("rpy", "angles_deg", "rpy_b_deg = rpy_b", "radians_for_degrees", ["radians where degrees"]),
    ("rpy", "angles",
     "r = R_b\nrpy_b = (np.arctan2(r[0, 0], r[1, 0]), np.arctan2(np.hypot(r[0, 0], r[1, 0]), -r[2, 0]), np.arctan2(r[2, 2], r[2, 1]))",
     "atan2_swapped", ["Atan2"]),
    ("rpy", "gimbal", "rpy_g = (np.arctan2(0.0, 0.0) / 0.0, -pi / 2, 0.0)", "singular_unhandled",
     ["singular case", "+-pi/2"]),
    ("rpy", "gimbal", RPY.replace("R_b", "R_g") + "rpy_g = rpy",   # the text's general formulas
     "singular_unhandled", ["singular case"]),
    ("rpy", "gimbal", "rpy_g = (0.0, pi / 2, np.arctan2(-R_g[0, 1], R_g[1, 1]))", "sign_error",
     ["the pitch theta has the wrong sign"]),
    ("rpy", "my_rpy", NAIVE_RPY, "singular_unhandled", ["singular case", "r11 = r21 = 0"]),
    ("rpy", "my_rpy", RAISING_RPY, "singular_unhandled",
     ["singular case", "failing: pitch theta = pi/2"]),
    ("axis_angle", "forward",
     RAW_K + "R_k = np.cos(1.3) * np.eye(3) + np.sin(1.3) * K + (1 - np.cos(1.3)) * np.outer(k, k)",
     "axis_not_normalized", ["without normalizing"]),
    ("axis_angle", "forward",          # Rodrigues' form with the raw axis
     RAW_K + "R_k = np.eye(3) + np.sin(1.3) * K + (1 - np.cos(1.3)) * K @ K",
     "axis_not_normalized", ["without normalizing"]),
    ("axis_angle", "forward", UNIT_K + "R_k = np.eye(3) + np.sin(-1.3) * K + (1 - np.cos(-1.3)) * K @ K",
     "transpose", ["inverse"]),
    ("axis_angle", "forward",
     UNIT_K + "t = np.radians(1.3)\nR_k = np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K",
     "radians_as_degrees", ["reads the angles as degrees"]),
    ("axis_angle", "forward", "R_k = rl.rotx(1.3)", "wrong", ["I + sin(theta) K", "unit axis"]),
    ("axis_angle", "angle", "theta_c = np.degrees(np.arccos((np.trace(R_c) - 1) / 2))",
     "degrees_for_radians", ["degrees where radians"]),
    ("axis_angle", "angle", "theta_c = round(float(np.arccos((np.trace(R_c) - 1) / 2)), 3)",
     "rounded", ["decimals only"]),     # one number, a trailing 0: "about 2 decimals"
    ("axis_angle", "axis_angle", W_C + "kt_c = (-w / (2 * np.sin(theta_c)), theta_c)", "transpose",
     ["(k, -theta)"]),
    ("axis_angle", "axis_angle", W_C + "kt_c = (w / 2, theta_c)", "axis_not_unit",
     ["not a unit vector"]),
    ("axis_angle", "axis_angle",
     W_C + "kt_c = (np.round(w / (2 * np.sin(theta_c)), 4), round(float(theta_c), 4))",
     "rounded", ["about 4 decimals"]),
    ("axis_angle", "at_pi",
     "t = np.arccos((np.trace(R_pi) - 1) / 2)\n"
     "kt_pi = (np.array([R_pi[2, 1] - R_pi[1, 2], R_pi[0, 2] - R_pi[2, 0], R_pi[1, 0] - R_pi[0, 1]]) / (2 * np.sin(t)), t)",
     "singular_unhandled", ["singular case"]),
    ("axis_angle", "my_axis_angle", NAIVE_AXIS_ANGLE, "singular_unhandled",
     ["singular case", "failing: theta = 0; theta = pi"]),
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
    ("capstone", "nearest", "R_near = np.round(rl.nearest_rotation(M_noisy), 4)", "rounded",
     ["about 4 decimals"]),
    ("capstone", "nearest", "R_near = rl.rotx(0.4) @ rl.roty(1.0)", "not_nearest",
     ["not the one closest"]),
    ("capstone", "relative",
     "kt_rel = rl.matrix_to_axis_angle(rl.zyz_to_matrix(1.0, 0.4, -0.5).T @ rl.rpy_to_matrix(0.2, 0.5, -0.3))",
     "transpose", ["inverse"]),
    ("capstone", "zyz_tool",
     "zyz_tool = rl.matrix_to_zyz(rl.rotx(40, degrees=True) @ rl.rotz(25, degrees=True) @ rl.rotz(-70, degrees=True))",
     "wrong", ["not the right answer"]),
]

# (set, part, wrong answer code, words the message must NOT contain): diagnoses that were wrong
NOT_SAID = [
    ("composition", "undo", "R_undo = R_fixed", ["is the inverse rotation", "R^T was asked"]),
    ("zyz_euler", "angles_s", "angles_s = (0.0, pi, np.arctan2(-R_s[0, 1], -R_s[0, 0]))",
     ["swapped"]),
    ("rpy", "gimbal", "rpy_g = (0.0, pi / 2, np.arctan2(-R_g[0, 1], R_g[1, 1]))",
     ["fails in the singular case"]),
    ("axis_angle", "forward", RAW_K + "R_k = np.eye(3) + np.sin(1.3) * K + (1 - np.cos(1.3)) * K @ K",
     ["typo"]),
    ("axis_angle", "forward", "R_k = rl.rotx(1.3)", ["factor by factor"]),
    ("composition", "compose_fixed", f"R_fixed = np.round({FIXED}, 4)", ["not a rotation", "typo"]),
    ("zyz_euler", "angles_up_deg", "angles_up_deg = np.round(np.degrees(angles_up), 2)", ["trace"]),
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
    if not plan_check(part.check_source, part.params).is_function:   # same values: same sentence
        assert printed == verdict.message
    else:                                                 # public inputs: same mistake
        assert any(w in printed for w in words), printed
    expected = run_cells(student_cells(exercise.notebook))
    answer = plan_check(part.check_source, part.params).answer_expr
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
     "def my_is_rotation(M):\n    return bool(__import__('rotlib').is_rotation(M))",
     "rotlib.so3.is_rotation"),
    ("composition", "my_compose", "def my_compose(steps):\n    return rl.compose(steps)",
     "rotlib.compose"),
]


@pytest.mark.parametrize("name, part_id, code, found", FORBIDDEN,
                         ids=[f"{f[0]}-{f[3]}" for f in FORBIDDEN])
def test_forbidden_function_is_reported(name, part_id, code, found):
    exercise = SETS.get(name) or load_source(EXERCISES / "source" / f"{name}.ipynb")
    part = exercise.part(part_id)
    plan = plan_check(part.check_source, part.params)
    ns = run_cells(student_cells(exercise.notebook, {part_id: code}), tag=f"forbid-{part_id}")
    verdict, _ = probe(ns, part)                                          # grader's path
    assert verdict.score == 0 and verdict.mistake == "forbidden" and found in verdict.message
    assert "not to call" in verdict.message
    printed = self_check(ns, part)                                        # self-check path
    assert "not to call" in printed and found in printed, printed


@pytest.mark.parametrize("name, part_id, code, absent", NOT_SAID,
                         ids=[f"{m[0]}-{m[1]}-{i}" for i, m in enumerate(NOT_SAID)])
def test_wrong_diagnoses_are_gone(name, part_id, code, absent):
    part = SETS[name].part(part_id)
    ns = run_cells(student_cells(SETS[name].notebook, {part_id: code}), tag=f"not-said-{part_id}")
    verdict, _ = probe(ns, part)
    printed = self_check(ns, part)
    assert verdict.score < 1 and printed.startswith("✘")
    for words in absent:
        assert words not in verdict.message and words not in printed, (words, verdict.message)
