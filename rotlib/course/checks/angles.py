"""Checkers whose answer is a parameterization: ZYZ or RPY angles, axis-angle, one angle.

Every answer is checked through the forward map (angles -> matrix, compared with R), so every
valid solution passes: any Euler solution in the singular case, angles 2 pi apart, (k, theta)
or (-k, -theta). The mistakes are recognised the same way: the answer would be right *if* it
were read in degrees, reversed, transposed, or with Atan2's arguments swapped.
"""
import itertools
import math

import numpy as np

import rotlib as rl

from ._core import SIGN_TOL, as_array, close, correct, wrap, wrong, Raised
from ._kinds import function_checker, value_checker

FORWARD = {"zyz": rl.zyz_to_matrix, "rpy": rl.rpy_to_matrix}
SINGULAR_TEXT = {"zyz": "theta = 0 or pi, where r13 = r23 = 0",
                 "rpy": "pitch theta = +-pi/2, where r11 = r21 = 0",
                 "axis_angle": "theta = 0 or pi, where sin(theta) = 0"}
BRANCH_TEXT = {("zyz", 1): "theta in [0, pi]", ("zyz", -1): "theta in [-pi, 0]",
               ("rpy", 1): "theta in [-pi/2, pi/2]", ("rpy", -1): "cos(theta) <= 0"}
NEAR = 1e-9   # how close to gimbal lock an input counts as singular, for the feedback


def is_singular(R, convention):
    """Is ``R`` (nearly) a singular case of the parameterization ``convention``?"""
    R = np.asarray(R, dtype=float)
    if convention == "axis_angle":
        theta = rl.matrix_to_axis_angle(R)[1]
        return theta < 1e-6 or theta > math.pi - 1e-6
    margin = rl.zyz_singular_margin(R) if convention == "zyz" else rl.rpy_singular_margin(R)
    return bool(margin < NEAR)


def _on_branch(angles, convention, branch, degrees):
    """Is the theta of ``angles`` on the asked branch (sign of sin / cos theta)?"""
    theta = math.radians(angles[1]) if degrees else angles[1]
    s = math.sin(theta) if convention == "zyz" else math.cos(theta)
    return branch * s >= -SIGN_TOL


def _atan2_swapped(a, R, forward, degrees):
    """Would ``a`` be right if some of its angles were not pi/2 - (true angle)?"""
    quarter = 90.0 if degrees else math.pi / 2
    for n in (1, 2, 3):
        for subset in itertools.combinations(range(3), n):
            b = a.copy()
            b[list(subset)] = quarter - b[list(subset)]
            if close(forward(b, degrees), R):
                return True
    return False


@value_checker
def diagnose_angles(value, R, convention="zyz", branch=None, degrees=False):
    """Euler angles (phi, theta, psi) of ``R``: ``convention`` "zyz" (Rz Ry Rz) or "rpy"
    (Rz(phi) Ry(theta) Rx(psi)); ``branch`` 1 or -1 if one is asked; radians unless
    ``degrees``."""
    a, bad = as_array(value, (3,), "three angles (phi, theta, psi)")
    if bad:
        return bad
    R = np.asarray(R, dtype=float)
    singular = is_singular(R, convention)
    if not np.all(np.isfinite(a)):
        return wrong("singular_unhandled", SINGULAR_TEXT[convention]) if singular \
            else wrong("not_finite")
    fwd = lambda x, deg=degrees: FORWARD[convention](*x, degrees=deg)  # noqa: E731
    if close(fwd(a), R):
        if branch and not singular and not _on_branch(a, convention, branch, degrees):
            return wrong("other_branch", f"{BRANCH_TEXT[convention, branch]} was asked")
        return correct()
    if close(fwd(a, not degrees), R):
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's trigonometric functions work in radians")
    if close(fwd(a[::-1]), R):
        return wrong("roll_yaw_swapped" if convention == "rpy" else "phi_psi_swapped")
    if close(fwd(a), R.T):
        return wrong("transpose", "these are the angles of R^T, not of R")
    if _atan2_swapped(a, R, fwd, degrees):
        return wrong("atan2_swapped")
    if singular:
        return wrong("singular_unhandled", SINGULAR_TEXT[convention])
    return wrong("wrong", "compare each of your formulas with the entries of R.")


def _pair(value):
    """``(k, theta, None)`` from an answer (k, theta), or ``(None, None, verdict)``."""
    if value is None or isinstance(value, Raised):
        return None, None, as_array(value, (), "")[1]
    if not isinstance(value, list) or len(value) != 2:
        return None, None, wrong("wrong_shape", "expected a pair (k, theta)")
    k, bad = as_array(value[0], (3,), "an axis k of three numbers")
    theta, bad2 = as_array(value[1], (), "one angle theta")
    return k, theta, bad or bad2


@value_checker
def diagnose_axis_angle(value, R, degrees=False):
    """An axis-angle pair (k, theta) of ``R``, k a unit vector; radians unless ``degrees``."""
    k, theta, bad = _pair(value)
    if bad:
        return bad
    R = np.asarray(R, dtype=float)
    singular = is_singular(R, "axis_angle")
    norm = float(np.linalg.norm(k))
    if not (np.all(np.isfinite(k)) and np.isfinite(theta)) or norm < 1e-12:
        return wrong("singular_unhandled", SINGULAR_TEXT["axis_angle"]) if singular \
            else wrong("not_finite" if norm >= 1e-12 else "axis_not_unit")
    fwd = lambda deg=degrees, kk=k: rl.axis_angle_to_matrix(kk, theta, degrees=deg)  # noqa: E731
    if close(fwd(), R):
        if abs(norm - 1) <= 1e-6:
            return correct()
        return wrong("singular_unhandled", SINGULAR_TEXT["axis_angle"]) if singular \
            else wrong("axis_not_unit")
    if close(fwd(not degrees), R):
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's arccos returns radians")
    if close(fwd(), R.T):
        return wrong("transpose", "(k, -theta) and (-k, theta) describe R^T")
    if singular:
        return wrong("singular_unhandled", SINGULAR_TEXT["axis_angle"])
    return wrong("wrong", "theta comes from the trace of R, k from its antisymmetric part.")


@value_checker
def diagnose_rotation_angle(value, R, degrees=False):
    """The angle theta of the axis-angle representation of ``R`` (one number)."""
    t, bad = as_array(value, (), "one angle")
    if bad:
        return bad
    if not np.isfinite(t):
        return wrong("not_finite")
    theta = rl.matrix_to_axis_angle(np.asarray(R, dtype=float))[1]
    matches = lambda deg: abs(abs(wrap(math.radians(t) if deg else float(t))) - theta) <= 1e-6  # noqa: E731
    if matches(degrees):
        return correct()
    if matches(not degrees):
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's arccos returns radians")
    return wrong("wrong", "the trace of R_k,theta is 1 + 2 cos(theta).")


def public_rotations(convention):
    """The self-check's inputs for an inverse function: random rotations + singular cases."""
    rng = np.random.default_rng(7)
    random = [rl.zyz_to_matrix(*rng.uniform(-3, 3, 3)) for _ in range(5)]
    ry90 = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])   # pitch pi/2, exact zeros
    singular = {"zyz": [np.eye(3), rl.rotz(0.8), rl.rotz(-2.0) @ np.diag([1.0, -1, -1]),
                        rl.zyz_to_matrix(0.4, 1e-7, 0.3)],
                "rpy": [ry90, ry90 @ rl.rotx(0.6), ry90.T @ rl.rotx(-1.1),
                        rl.rpy_to_matrix(0.3, math.pi / 2 - 1e-7, 0.2)],
                "axis_angle": [np.eye(3), np.diag([1.0, -1, -1]),
                               rl.axis_angle_to_matrix([1, 2, 2], math.pi - 1e-9),
                               rl.axis_angle_to_matrix([0, 1, -1], 1e-9)]}
    return random + singular[convention]


def _branches(convention="zyz", branches=None, **problem):
    """Keyword sets to call the student's function with: one per asked branch."""
    return [{"branch": b} for b in branches] if branches else [{}]


@function_checker(public_inputs=lambda convention="zyz", **p: public_rotations(convention),
                  is_singular=lambda R, convention="zyz", **p: is_singular(R, convention),
                  singular_text=lambda convention="zyz", **p: SINGULAR_TEXT[convention],
                  call_kwargs=_branches)
def diagnose_inverse_function(output, R, kw, convention="zyz", branches=None, branch=1,
                              degrees=False):
    """A function ``f(R)`` (``f(R, branch=b)`` for each of ``branches``) returning the angles
    of ``convention`` "zyz" or "rpy" (on the asked branch), or (k, theta) for "axis_angle"."""
    if convention == "axis_angle":
        return diagnose_axis_angle.diagnose(output, R=R, degrees=degrees)
    return diagnose_angles.diagnose(output, R=R, convention=convention,
                                    branch=kw.get("branch", branch), degrees=degrees)
