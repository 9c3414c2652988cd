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
from ._rounding import rounded
from .matrices import FLIP, _compose

TO_LAST, TO_FIRST = [1, 2, 3, 0], [3, 0, 1, 2]


def _same_rotation(q, p):
    """q = p or q = -p, entry-wise within MATRIX_TOL."""
    return close(q, p) or close(q, -p)


def _whole_angle(axis, angle):
    """(cos θ, k sin θ): the mistake of forgetting the half angle."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle)], k * math.sin(angle)])


REVERSED = {False: "that turns (x, y, z, w) into (w, z, y, x), not (w, x, y, z)",
            True: "that turns (w, x, y, z) into (z, y, x, w), not (x, y, z, w)"}


def _conjugate(q, scalar_last=False):
    """The conjugate of ``q`` (its vector part negated), in the layout of ``q``."""
    sign = np.array([-1.0, -1, -1, 1]) if scalar_last else np.array([1.0, -1, -1, -1])
    return sign * q


def _quaternion_mistake(q, expected, scalar_last):
    """The mistake code (and detail) that q shows against `expected`, or None: not unit, the
    scalar on the wrong end, the order reversed (q[::-1] moves the scalar but also swaps x
    and z), the conjugate (R^T)."""
    norm = float(np.linalg.norm(q))
    if norm > 0 and abs(norm - 1) > MATRIX_TOL and _same_rotation(q / norm, expected):
        return "not_unit_quaternion", f"{norm:.4g}"
    reordered = expected[TO_FIRST] if scalar_last else expected[TO_LAST]
    if _same_rotation(q, reordered):
        return ("scalar_first" if scalar_last else "scalar_last"), ""
    if _same_rotation(q, reordered[::-1]):
        return "scalar_reversed", REVERSED[scalar_last]
    if _same_rotation(q, _conjugate(expected, scalar_last)):
        return "conjugate", ""
    return None


def _basic_quaternions(steps, degrees):
    """The quaternion of each step's basic rotation, in order."""
    basic = {"x": rl.rotx, "y": rl.roty, "z": rl.rotz}
    return [rl.matrix_to_quaternion(basic[a](t, degrees=degrees)) for a, t, _ in steps]


def _steps_mistake(first, steps, degrees):
    """The mistake of the scalar-first ``first`` for a composition of ``steps``, or None:
    the element-wise product, the product in the other order, angles read in radians."""
    product = np.prod(_basic_quaternions(steps, degrees), axis=0)
    if np.linalg.norm(product) and (_same_rotation(first, product) or
                                    _same_rotation(first, product / np.linalg.norm(product))):
        return wrong("elementwise_product")
    # every frame flipped: the same basic factors, multiplied in the reverse order
    swapped = rl.matrix_to_quaternion(_compose(steps, degrees, FLIP.get))
    if _same_rotation(first, swapped):
        return wrong("product_order", "q p where p q was asked")
    if degrees and _same_rotation(first, rl.matrix_to_quaternion(_compose(steps, False))):
        return wrong("trig_of_degrees")
    return None


def _axis_mistake(first, axis, angle, degrees):
    """The mistake of the scalar-first ``first`` for the rotation by ``angle`` (radians) about
    ``axis``, or None: the whole angle, the axis not normalized, degrees as radians."""
    if _same_rotation(first, _whole_angle(axis, angle)):
        return wrong("half_angle")
    raw = np.concatenate([[math.cos(angle / 2)], np.asarray(axis, float) * math.sin(angle / 2)])
    if abs(np.linalg.norm(axis) - 1) > MATRIX_TOL and _same_rotation(first, raw):
        return wrong("quaternion_axis_raw")
    if degrees:
        as_radians = math.degrees(angle)     # the number the student was given
        if _same_rotation(first, rl.matrix_to_quaternion(
                rl.axis_angle_to_matrix(axis, as_radians))):
            return wrong("trig_of_degrees")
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
    near = rounded(q, lambda tol: close(q, expected, tol) or close(q, -expected, tol))
    if near:
        return near
    found = _quaternion_mistake(q, expected, scalar_last)
    if found:
        return wrong(*found)
    first = q[TO_FIRST] if scalar_last else q
    mistake = _axis_mistake(first, axis, angle, degrees) if steps is None else \
        _steps_mistake(first, steps, degrees) if len(steps) > 1 else None
    if mistake:
        return mistake
    return wrong("wrong", "q = (cos(theta/2), k sin(theta/2)) for R_k,theta." if steps is None
                 else "compose with the Hamilton product, R(p q) = R(p) R(q): a fixed-axis "
                      "step multiplies on the left, a current-axis step on the right.")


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


HALF_TURN_TEXT = "a half turn, where w = 0 and 1 + tr R vanishes"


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
                  singular_text=lambda **p: HALF_TURN_TEXT, singular_code="half_turn_unhandled")
def diagnose_quaternion_function(output, R, kw):
    """A function ``f(R)`` returning the unit quaternion (w, x, y, z) of R; q or -q."""
    q, bad = as_array(output, (4,), "4 numbers (a quaternion)")
    if bad:
        return bad
    if not np.all(np.isfinite(q)):
        return wrong("half_turn_unhandled", HALF_TURN_TEXT)
    expected = rl.matrix_to_quaternion(R)
    if _same_rotation(q, expected):
        return correct()
    found = _quaternion_mistake(q, expected, False)
    return wrong(*found) if found else wrong("wrong", "4 w^2 = 1 + tr R, 4 w x = r32 - r23, ...")
