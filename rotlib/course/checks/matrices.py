"""Checkers whose answer is a matrix or a property of one: composition, SO(3) membership."""
import itertools

import numpy as np

import rotlib as rl

from ._core import (MATRIX_TOL, Raised, as_array, close, correct,
                    raised_name, rotation_defect, wrong)
from ._kinds import function_checker, value_checker
from ._rounding import rounded

FLIP = {"fixed": "current", "current": "fixed"}


def _compose(steps, degrees=False, frames=None):
    """``rl.compose`` with every step's frame replaced by ``frames(frame)`` if given."""
    return rl.compose([(a, t, frames(f) if frames else f) for a, t, f in steps], degrees=degrees)


def _skew(k):
    """The cross-product matrix K of ``k`` (K v = k x v)."""
    return np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])


def _raw_axis_angle(k, theta, degrees=False):
    """The text's R_k,theta formulas applied to ``k`` as given, without normalizing it: the
    expanded form and Rodrigues' form (they agree only for a unit k)."""
    k, theta = np.asarray(k, dtype=float), np.radians(theta) if degrees else theta
    K, c, s = _skew(k), np.cos(theta), np.sin(theta)
    return [c * np.eye(3) + s * K + (1 - c) * np.outer(k, k),
            np.eye(3) + s * K + (1 - c) * K @ K]


def _flip_frames(steps, subset):
    """The steps with the frame of those at ``subset`` flipped (fixed <-> current)."""
    return [(a, t, FLIP[f] if i in subset else f) for i, (a, t, f) in enumerate(steps)]


def _frame_sentence(steps, subset, name_steps):
    """What multiplying the steps at ``subset`` the wrong way means, as a sentence."""
    every = len(subset) == len(steps) - 1
    if every:
        which = "every rotation"
    elif not name_steps:
        which = "a rotation" if len(subset) == 1 else "some rotations"
    else:
        plural = "s" if len(subset) > 1 else ""
        which = f"the rotation{plural} of step{plural} " + " and ".join(str(i + 1) for i in subset)
    frames = {steps[i][2] for i in subset}
    if frames == {"fixed"}:
        return f"post-multiplied {which} about a fixed axis, which needs pre-multiplication"
    if frames == {"current"}:
        return f"pre-multiplied {which} about a current axis, which needs post-multiplication"
    return f"swapped pre- and post-multiplication ({which})"


def _frame_mistake(R, steps, degrees, inverse, name_steps=True):
    """The pre/post-multiplication mistake that ``R`` matches, as a sentence, or None: the
    fewest steps multiplied on the wrong side (the first step's side does not matter)."""
    for size in range(1, len(steps)):
        for subset in itertools.combinations(range(1, len(steps)), size):
            wrong_R = _compose(_flip_frames(steps, subset), degrees)
            if close(R, wrong_R.T if inverse else wrong_R):
                return _frame_sentence(steps, subset, name_steps)
    return None


def _similarity_mistake(R, S, F):
    """What ``R`` is instead of F^T S F (S a rotation, F the frame), or None."""
    others = [(F @ S @ F.T, "R_1^0 R (R_1^0)^T: the inverse is on the wrong side"),
              (F @ S @ F, "R_1^0 R R_1^0, the text's misprint (lesson 01)"),
              (S, "R itself, written in frame 0"),
              (S @ F, "R R_1^0, the frame reached after both rotations"),
              (F @ S, "R_1^0 R, the frame reached if R were about the current axis")]
    return next((text for M, text in others if close(R, M)), None)


def _swapped_first_last(steps):
    """The steps with the angles of the first and the last step exchanged."""
    swapped = [list(s) for s in steps]
    swapped[0][1], swapped[-1][1] = steps[-1][1], steps[0][1]
    return [tuple(s) for s in swapped]


HINTS = {"steps": "write the product factor by factor, in the order the rules give.",
         "k": "R_k,theta = I + sin(theta) K + (1 - cos(theta)) K^2, K the cross-product "
              "matrix of the unit axis k.",
         "in_frame": "write R and R_1^0 as products of basic rotations first."}


@value_checker
def diagnose_matrix(value, steps=None, k=None, theta=None, inverse=False, degrees=False,
                    convention=None, in_frame=None):
    """A rotation matrix given by composition ``steps`` (as ``rl.compose``) or by an axis
    ``k`` and angle ``theta``; ``inverse=True`` asks for its inverse; ``in_frame`` (steps of
    R_1^0) asks for the rotation of ``steps`` expressed in frame 1, (R_1^0)^T R R_1^0.
    ``convention="rpy"`` or ``"zyz"`` names the angles when first and last are swapped."""
    return _diagnose_matrix(value, steps, k, theta, inverse, degrees, convention, in_frame)


def _diagnose_matrix(value, steps=None, k=None, theta=None, inverse=False, degrees=False,
                     convention=None, in_frame=None, name_steps=True):
    """The body of ``diagnose_matrix``; ``name_steps``: name the steps of a frame mistake
    (a value part), or only their kind (a function's hidden cases)."""
    R, bad = as_array(value, (3, 3), "a 3x3 matrix")
    if bad:
        return bad
    if not np.all(np.isfinite(R)):
        return wrong("not_finite")

    def build(deg, frame_deg):
        if steps is None:
            return rl.axis_angle_to_matrix(k, theta, degrees=deg)
        S = _compose(steps, deg)
        if in_frame is not None:
            F = _compose(in_frame, frame_deg)
            S = F.T @ S @ F
        return S.T if inverse else S

    target = build(degrees, degrees)
    if close(R, target):
        return correct()
    looks_rounded = rounded(R, lambda tol: close(R, target, tol))
    if looks_rounded:
        return looks_rounded
    if close(R, target.T):
        return wrong("not_inverted") if inverse else \
            wrong("transpose", "you gave R^T where R was asked")
    if close(R, build(not degrees, not degrees)) or close(R, build(not degrees, degrees)):
        return wrong("degrees_for_radians", "the rotation functions take radians unless "
                                            "given degrees=True") if degrees \
            else wrong("radians_as_degrees")
    if in_frame is not None:
        sentence = _similarity_mistake(R, _compose(steps, degrees), _compose(in_frame, degrees))
        if sentence:
            return wrong("similarity_wrong", sentence)
    elif steps is not None:
        sentence = _frame_mistake(R, steps, degrees, inverse, name_steps)
        if sentence:
            return wrong("pre_post_swapped", sentence)
        if (len(steps) == 3 and convention
                and close(R, _compose(_swapped_first_last(steps), degrees))):
            return wrong("roll_yaw_swapped" if convention == "rpy" else "phi_psi_swapped")
    elif any(close(R, M) for M in _raw_axis_angle(k, theta, degrees)):
        return wrong("axis_not_normalized")
    defect = rotation_defect(R)
    if defect:
        return wrong("not_a_rotation", defect)
    kind = "k" if steps is None else "in_frame" if in_frame is not None else "steps"
    return wrong("wrong", HINTS[kind])


@value_checker
def diagnose_determinant(value, M):
    """The determinant of the matrix ``M`` (a number)."""
    d, bad = as_array(value, (), "a number")
    if bad:
        return bad
    if abs(d - np.linalg.det(np.asarray(M, dtype=float))) <= MATRIX_TOL:
        return correct()
    return wrong("wrong", "np.linalg.det(M) computes it; a rotation has +1, a reflection -1.")


@value_checker
def diagnose_nearest_rotation(value, M):
    """The rotation matrix closest to ``M`` in the Frobenius norm."""
    R, bad = as_array(value, (3, 3), "a 3x3 matrix")
    if bad:
        return bad
    if not np.all(np.isfinite(R)):
        return wrong("not_finite")
    nearest = rl.nearest_rotation(np.asarray(M, dtype=float))
    if close(R, nearest):
        return correct()
    looks_rounded = rounded(R, lambda tol: close(R, nearest, tol))
    if looks_rounded:
        return looks_rounded
    defect = rotation_defect(R)
    if defect:
        return wrong("not_a_rotation", defect)
    return wrong("not_nearest")


def _random_steps(rng, n):
    """``n`` composition steps with random axes, angles (radians) and frames."""
    return [(str(rng.choice(list("xyz"))), float(rng.uniform(-3, 3)),
             str(rng.choice(["fixed", "current"]))) for _ in range(n)]


def public_steps():
    """The self-check's inputs for a compose function: mixed fixed/current sequences."""
    rng = np.random.default_rng(1)
    return [_random_steps(rng, n) for n in (1, 2, 3, 3, 4, 5)] + [
        [("z", 0.5, "fixed"), ("x", -1.0, "fixed")], [("y", 0.7, "current"), ("z", 2.0, "current")]]


@function_checker(public_inputs=lambda **p: public_steps())
def diagnose_compose_function(output, steps, kw):
    """A function ``f(steps)`` returning the matrix of a sequence of (axis, angle, frame)
    steps, angles in radians, started from the identity."""
    return _diagnose_matrix(output, steps=steps, name_steps=False)


def _is_rotation_category(M):
    """What ``M`` is, for the is_rotation diagnosis: rotation, reflection, skewed or nan."""
    M = np.asarray(M, dtype=float)
    if not np.all(np.isfinite(M)):
        return "nan"
    if np.max(np.abs(M.T @ M - np.eye(3))) > 1e-6:
        return "skewed"
    return "rotation" if np.linalg.det(M) > 0 else "reflection"


def public_candidates():
    """The self-check's matrices for an is_rotation function: true and false ones."""
    R = rl.rotz(0.4) @ rl.roty(1.3) @ rl.rotx(-0.8)
    return [R, rl.rotx(2.0) @ rl.rotz(0.1), np.eye(3), -R, R @ np.diag([1.0, 1.0, -1.0]),
            1.01 * R, R + 1e-3 * np.eye(3), np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]]),
            np.full((3, 3), np.nan), np.diag([2.0, 0.5, 1.0])]


MISSED = {"rotation": "too_strict", "reflection": "det_not_checked",
          "skewed": "orthonormality_not_checked", "nan": "nan_unhandled"}


@function_checker(public_inputs=lambda **p: public_candidates(), handles_errors=True)
def diagnose_is_rotation_function(output, M, kw):
    """A function ``f(M)`` answering True exactly when the 3x3 ``M`` is a rotation matrix
    (orthonormal within a tolerance, det +1); False for anything else, NaN included."""
    if output is None:
        return wrong("not_answered")
    category = _is_rotation_category(M)
    if isinstance(output, Raised):
        return wrong(MISSED[category]) if category == "nan" else wrong("raised", raised_name(output.text))
    if not isinstance(output, bool):
        return wrong("wrong_shape", "expected True or False")
    return correct() if output == (category == "rotation") else wrong(MISSED[category])
