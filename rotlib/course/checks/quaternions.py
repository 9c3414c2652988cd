"""Checkers of lesson 07 and the quaternions set: unit quaternions, products, slerp.

Every correct form is accepted: q and -q are the same rotation. The classic mistakes named:
the scalar on the wrong end (scipy and ROS store (x, y, z, w)), the whole angle where the
half angle belongs, the product in the other order, a quaternion that is not unit, and for
slerp: linear interpolation of the entries, interpolation of Euler angles, the long arc.
"""
import math

import numpy as np

import rotlib as rl

from ._core import MATRIX_TOL, as_array, close, correct, rotation_defect, wrong
from ._kinds import function_checker, value_checker
from .matrices import FLIP, _compose

TO_LAST, TO_FIRST = [1, 2, 3, 0], [3, 0, 1, 2]


def _same_rotation(q, p):
    """q = p or q = -p, entry-wise within MATRIX_TOL."""
    return close(q, p) or close(q, -p)


def _whole_angle(axis, angle):
    """(cos θ, k sin θ): the mistake of forgetting the half angle."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle)], k * math.sin(angle)])


def _quaternion_mistake(q, expected, scalar_last):
    """The mistake code (and detail) that q shows against `expected`, or None."""
    norm = float(np.linalg.norm(q))
    if norm > 0 and abs(norm - 1) > MATRIX_TOL and _same_rotation(q / norm, expected):
        return "not_unit_quaternion", f"{norm:.4g}"
    reordered = expected[TO_FIRST] if scalar_last else expected[TO_LAST]
    if _same_rotation(q, reordered):
        return ("scalar_first" if scalar_last else "scalar_last"), ""
    return None


@value_checker
def diagnose_quaternion(value, steps=None, axis=None, angle=None, degrees=False,
                        scalar_last=False):
    """A unit quaternion, scalar first (``scalar_last=True``: (x, y, z, w) as in scipy and
    ROS), of the rotation given by composition ``steps`` (as ``rl.compose``) or by ``axis``
    and ``angle``. q and -q are both right."""
    q, bad = as_array(value, (4,), "4 numbers (a quaternion)")
    if bad:
        return bad
    if not np.all(np.isfinite(q)):
        return wrong("not_finite")
    if steps is not None:
        R = _compose(steps, degrees)
    else:
        angle = math.radians(angle) if degrees else angle
        R = rl.axis_angle_to_matrix(axis, angle)
    expected = rl.matrix_to_quaternion(R)
    if scalar_last:
        expected = expected[TO_LAST]
    if _same_rotation(q, expected):
        return correct()
    found = _quaternion_mistake(q, expected, scalar_last)
    if found:
        return wrong(*found)
    first = q[TO_FIRST] if scalar_last else q
    if steps is None and _same_rotation(first, _whole_angle(axis, angle)):
        return wrong("half_angle")
    if steps is not None and len(steps) > 1:
        # every frame flipped: the same basic factors, multiplied in the reverse order
        reversed_R = _compose(steps, degrees, FLIP.get)
        swapped = rl.matrix_to_quaternion(reversed_R)
        if _same_rotation(first, swapped):
            return wrong("product_order", "q p where p q was asked")
    if steps is not None and close(rl.quaternion_to_matrix(first) if np.linalg.norm(first)
                                   else np.zeros((3, 3)), R.T):
        return wrong("transpose", "you gave the inverse rotation (the conjugate quaternion)")
    return wrong("wrong", "q = (cos(theta/2), k sin(theta/2)) for R_k,theta.")


def _euler_lerp(R0, R1, t):
    a0, a1 = rl.matrix_to_zyz(R0), rl.matrix_to_zyz(R1)
    return rl.zyz_to_matrix(*((1 - t) * a0 + t * a1))


def _long_arc(R0, R1, t):
    w = rl.matrix_to_rotvec(R0.T @ R1)
    theta = float(np.linalg.norm(w))
    if theta == 0:
        return R0
    return R0 @ rl.rotvec_to_matrix(-t * (2 * math.pi - theta) * w / theta)


@value_checker
def diagnose_slerp(value, R0, R1, t):
    """The rotation at fraction ``t`` of the shortest path from ``R0`` to ``R1`` (slerp)."""
    R, bad = as_array(value, (3, 3), "a 3x3 matrix")
    if bad:
        return bad
    if not np.all(np.isfinite(R)):
        return wrong("not_finite")
    R0, R1 = np.asarray(R0, dtype=float), np.asarray(R1, dtype=float)
    if close(R, rl.slerp(R0, R1, t)):
        return correct()
    if close(R, (1 - t) * R0 + t * R1):
        return wrong("linear_interpolation")
    if rotation_defect(R) is not None:
        return wrong("not_a_rotation", rotation_defect(R))
    if close(R, rl.slerp(R0, R1, 1 - t)):
        return wrong("t_reversed")
    if close(R, _long_arc(R0, R1, t)):       # first: about one axis, Euler angles can be it
        return wrong("long_arc")
    if close(R, _euler_lerp(R0, R1, t)):
        return wrong("euler_interpolation")
    return wrong("wrong", "R(t) = R0 exp(t log(R0^T R1)).")


def public_quaternion_inputs():
    """The self-check's inputs: random rotations and the cases where the branch matters."""
    rng = np.random.default_rng(17)
    random = [rl.quaternion_to_matrix(q) for q in rng.normal(size=(5, 4))]
    half_turns = [np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]),
                  rl.axis_angle_to_matrix([1, 2, 2], math.pi),
                  rl.axis_angle_to_matrix([2, -1, 2], math.pi - 1e-9)]
    return random + [np.eye(3)] + half_turns


def describe_quaternion_case(R):
    """``(text, category)`` of a test input: a half turn (w = 0: 1 + tr R = 4 w² vanishes and
    the formulas that divide by w fail), one near it, or a general rotation."""
    w2 = (1.0 + float(np.trace(R))) / 4
    if w2 <= 1e-15:
        return "a half turn, where w = 0", "singular"
    if w2 < 1e-4:
        return f"near a half turn, w about 1e{round(math.log10(math.sqrt(w2)))}", "near"
    return "a general rotation", None


@function_checker(public_inputs=lambda **p: public_quaternion_inputs(),
                  describe_case=lambda R, kw, **p: describe_quaternion_case(R),
                  singular_text=lambda **p: "a half turn, where w = 0 and 1 + tr R vanishes")
def diagnose_quaternion_function(output, R, kw):
    """A function ``f(R)`` returning the unit quaternion (w, x, y, z) of R; q or -q."""
    q, bad = as_array(output, (4,), "4 numbers (a quaternion)")
    if bad:
        return bad
    if not np.all(np.isfinite(q)):
        return wrong("singular_unhandled", "a half turn, where w = 0 and 1 + tr R vanishes")
    expected = rl.matrix_to_quaternion(R)
    if _same_rotation(q, expected):
        return correct()
    found = _quaternion_mistake(q, expected, False)
    return wrong(*found) if found else wrong("wrong", "4 w^2 = 1 + tr R, 4 w x = r32 - r23, ...")
