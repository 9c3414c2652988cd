"""Checkers whose answer is a matrix or a property of one: composition, SO(3) membership."""
import numpy as np

import rotlib as rl

from ._core import as_array, close, correct, rotation_defect, wrong, Raised, MATRIX_TOL
from ._kinds import function_checker, value_checker

FLIP = {"fixed": "current", "current": "fixed"}


def _compose(steps, degrees=False, frames=None):
    """``rl.compose`` with every step's frame replaced by ``frames(frame)`` if given."""
    return rl.compose([(a, t, frames(f) if frames else f) for a, t, f in steps], degrees=degrees)


def _raw_axis_angle(k, theta, degrees=False):
    """The text's R_k,theta formula applied to ``k`` as given, without normalizing it."""
    k, theta = np.asarray(k, dtype=float), np.radians(theta) if degrees else theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.cos(theta) * np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * np.outer(k, k)


def _frame_mistake(R, steps, degrees, inverse):
    """The pre/post-multiplication mistake that ``R`` matches, as a sentence, or None."""
    frames = {f for _, _, f in steps}
    candidates = [("post-multiplied where a rotation about a fixed axis needs "
                   "pre-multiplication", lambda f: "current"),
                  ("pre-multiplied where a rotation about a current axis needs "
                   "post-multiplication", lambda f: "fixed"),
                  ("swapped pre- and post-multiplication", FLIP.get)]
    for sentence, frames_of in candidates:
        wrong_R = _compose(steps, degrees, frames_of)
        if {frames_of(f) for f in frames} != frames and close(R, wrong_R.T if inverse else wrong_R):
            return sentence
    return None


def _swapped_first_last(steps):
    """The steps with the angles of the first and the last step exchanged."""
    swapped = [list(s) for s in steps]
    swapped[0][1], swapped[-1][1] = steps[-1][1], steps[0][1]
    return [tuple(s) for s in swapped]


@value_checker
def diagnose_matrix(value, steps=None, k=None, theta=None, inverse=False, degrees=False,
                    convention=None):
    """A rotation matrix given by composition ``steps`` (as ``rl.compose``) or by an axis
    ``k`` and angle ``theta``; ``inverse=True`` asks for its inverse. ``convention="rpy"`` or
    ``"zyz"`` names the angles when first and last are swapped."""
    R, bad = as_array(value, (3, 3), "a 3x3 matrix")
    if bad:
        return bad
    if not np.all(np.isfinite(R)):
        return wrong("not_finite")
    build = (lambda deg: _compose(steps, deg)) if steps is not None else \
        (lambda deg: rl.axis_angle_to_matrix(k, theta, degrees=deg))
    target = build(degrees).T if inverse else build(degrees)
    if close(R, target):
        return correct()
    if close(R, target.T):
        return wrong("transpose", "you gave R where its inverse R^T was asked" if inverse
                     else "you gave R^T where R was asked")
    if degrees and close(R, build(False).T if inverse else build(False)):
        return wrong("degrees_for_radians", "the rotation functions take radians unless "
                                            "given degrees=True")
    if steps is not None:
        sentence = _frame_mistake(R, steps, degrees, inverse)
        if sentence:
            return wrong("pre_post_swapped", sentence)
        if len(steps) == 3 and convention and close(R, _compose(_swapped_first_last(steps), degrees)):
            return wrong("roll_yaw_swapped" if convention == "rpy" else "phi_psi_swapped")
    elif close(R, _raw_axis_angle(k, theta, degrees)):
        return wrong("axis_not_normalized")
    defect = rotation_defect(R)
    if defect:
        return wrong("not_a_rotation", defect)
    return wrong("wrong", "write the product factor by factor, in the order the rules give.")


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
    if close(R, rl.nearest_rotation(np.asarray(M, dtype=float))):
        return correct()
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


@function_checker(public_inputs=lambda **p: public_steps(), is_singular=lambda x, **p: False,
                  singular_text=lambda **p: "")
def diagnose_compose_function(output, steps, kw):
    """A function ``f(steps)`` returning the matrix of a sequence of (axis, angle, frame)
    steps, angles in radians, started from the identity."""
    return diagnose_matrix.diagnose(output, steps=steps)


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


@function_checker(public_inputs=lambda **p: public_candidates(), is_singular=lambda x, **p: False,
                  singular_text=lambda **p: "", handles_errors=True)
def diagnose_is_rotation_function(output, M, kw):
    """A function ``f(M)`` answering True exactly when the 3x3 ``M`` is a rotation matrix
    (orthonormal within a tolerance, det +1); False for anything else, NaN included."""
    if output is None:
        return wrong("not_answered")
    category = _is_rotation_category(M)
    if isinstance(output, Raised):
        return wrong(MISSED[category]) if category == "nan" else wrong("raised", output.text)
    if not isinstance(output, bool):
        return wrong("wrong_shape", "expected True or False")
    return correct() if output == (category == "rotation") else wrong(MISSED[category])
