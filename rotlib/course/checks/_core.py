"""Verdicts, decoding of collected values, the mistake catalogue and the checker registry."""
import json
import math
from dataclasses import dataclass

import numpy as np

MATRIX_TOL = 1e-6
"""Largest entry-wise difference accepted between two matrices: loose enough for a student's
float arithmetic (and 4-digit constants typed by hand fail, on purpose), tight enough that
every classic mistake (a wrong sign, a swapped factor, 1 degree off) is far outside it."""

ROUNDED_TOL = 2e-3
"""Up to this entry-wise difference (and beyond ``MATRIX_TOL``) an answer is called rounded:
numbers copied from a 4-digit printout, or angles rounded to 0.01 degree, land within it; a
classic mistake (a sign, a swapped factor, 1 degree off) is far outside it."""

SIGN_TOL = 1e-9
"""Slack on the sign of sin(theta) / cos(theta) when a branch is asked."""


@dataclass(frozen=True)
class Verdict:
    """The outcome of one check: ``score`` in [0, 1], one feedback line, a mistake code."""
    score: float
    message: str
    mistake: str | None = None


class Raised:
    """An exception raised by the student's code, as reported by the collector."""

    def __init__(self, text):
        self.text = text

    def __repr__(self):
        return f"Raised({self.text!r})"


class Unsupported:
    """A value the collector could not turn into numbers (its type name)."""

    def __init__(self, name):
        self.name = name


# code: (what is wrong, hint). The sentences never contain a number of the expected answer.
MISTAKES = {
    "answer_cell_failed": ("Your answer cell (# ANSWER {detail}) raised an error when you last "
                           "ran it, so this check would judge an older value.",
                           "fix the error in that cell and run it again, then this one."),
    "not_answered": ("Not answered yet.",
                     "replace the placeholder by your answer, run that cell, then this one."),
    "not_evaluated": ("Your answer could not be evaluated ({detail}).",
                      "run your answer cell first and read its error message."),
    "wrong_shape": ("Your answer does not have the expected form ({detail}).",
                    "read the question again for the shape of the answer."),
    "not_finite": ("Your answer contains NaN or infinity.",
                   "look for a division by zero or an arccos/arcsin outside [-1, 1]."),
    "not_a_rotation": ("Your matrix is not a rotation matrix ({detail}).",
                       "each factor must be a basic rotation; check for a typo in an entry."),
    "pre_post_swapped": ("You {detail}.",
                         "a rotation about a FIXED axis pre-multiplies (R = R_new R), one about "
                         "the CURRENT axis post-multiplies (R = R R_new)."),
    "transpose": ("Your answer is the inverse rotation (the transpose): {detail}.",
                  "R^T undoes R; check which of the two the question asks for."),
    "not_inverted": ("Your answer is the rotation itself, not its inverse.",
                     "the rotation that undoes R is its inverse, the transpose R^T."),
    "rounded": ("Your answer agrees with the right one to about {detail} only: it looks "
                "rounded.", "use the exact values (the variables, np.pi, full-precision "
                            "results), not numbers copied from a printout."),
    "inaccurate": ("Your function is not accurate enough: the round trip (the forward map of "
                   "your answer against R) is off by {detail}, more than 1e-10.",
                   "near a singular case arccos or arcsin of an entry close to +-1, and a loose "
                   "singular threshold, lose digits: take each angle from Atan2 of a sine and a "
                   "cosine, and treat as singular only what is zero to rounding."),
    "sign_error": ("Your angles have a sign error: {detail}.",
                   "compare the sign of each entry you use with the matrix of the convention "
                   "(the text's Atan2(x, y) is numpy's arctan2(y, x))."),
    "branch_theta_only": ("You changed theta alone to reach the other branch: there phi and "
                          "psi change too.",
                          "on the other branch redo the Atan2 of phi and of psi with the "
                          "signs that branch gives (each moves by pi)."),
    "degrees_for_radians": ("Your answer is in degrees where radians were asked ({detail}).",
                            "use np.radians / np.deg2rad, or pass degrees=True where allowed."),
    "radians_as_degrees": ("Your matrix reads the angles as degrees, but they are radians.",
                           "pass degrees=True only with angles in degrees."),
    "radians_for_degrees": ("Your answer is in radians where degrees were asked.",
                            "convert with np.degrees."),
    "atan2_swapped": ("Your angles look like Atan2 with its arguments swapped: the text's "
                      "Atan2(x, y) is numpy's arctan2(y, x).",
                      "an angle a computed this way comes out as pi/2 - a."),
    "other_branch": ("Your angles are a valid solution, but on the other branch ({detail}).",
                     "pick the sign of the square root that puts theta in the asked range."),
    "singular_unhandled": ("Your answer fails in the singular case ({detail}).",
                           "there the general formulas divide 0 by 0 or lose their accuracy: "
                           "treat that case separately, as the text does."),
    "roll_yaw_swapped": ("You swapped roll and yaw: the text names (phi, theta, psi) = "
                         "(roll about z0, pitch about y0, yaw about x0).",
                         "R = Rz(phi) Ry(theta) Rx(psi); return them in that order."),
    "phi_psi_swapped": ("You swapped phi and psi.",
                        "R = Rz(phi) Ry(theta) Rz(psi): phi is the first rotation about z."),
    "axis_not_unit": ("Your axis k is not a unit vector.", "divide k by its norm."),
    "axis_not_normalized": ("Your matrix uses the axis without normalizing it first.",
                            "the formula for R_k,theta assumes |k| = 1: use k / |k|."),
    "similarity_wrong": ("Your matrix is {detail}, not R expressed in frame 1.",
                         "in frame-1 coordinates a rotation R about a fixed axis is "
                         "(R_1^0)^T R R_1^0, the inverse first (lesson 01, section 2)."),
    "not_nearest": ("Your matrix is a rotation, but not the one closest to M.",
                    "the closest rotation comes from the SVD M = U S V^T: U V^T "
                    "(with a sign fix if det < 0)."),
    "det_not_checked": ("Your function accepts reflections (det = -1) as rotations.",
                        "an orthonormal matrix is a rotation only if det R = +1."),
    "orthonormality_not_checked": ("Your function accepts matrices that are not orthonormal.",
                                   "check R^T R = I (within a tolerance), not only det R."),
    "too_strict": ("Your function rejects true rotations that carry rounding errors.",
                   "compare with a tolerance (np.allclose), never with ==."),
    "nan_unhandled": ("Your function does not answer False for a matrix containing NaN.",
                      "np.allclose is False for NaN; make sure nothing raises."),
    "forbidden": ("Your code uses {detail}, which this exercise asks you not to call.",
                  "write the computation yourself with numpy."),
    "raised": ("Your function raised an error on some inputs ({detail}).",
               "test it on a few matrices of your own, singular ones included."),
    "timeout": ("Your function took too long on some inputs.",
                "look for a loop that never ends."),
    "too_slow": ("Your function is too slow (the part allows {detail} s for all its test "
                 "cases); the cases it had no time for count as failed.",
                 "remove what does not depend on the input from the function (printing, "
                 "sleeping, recomputing constants) and avoid Python loops over entries."),
    "unverifiable": ("Your answer could not be verified: your code uses {detail}, which "
                     "hides what it runs or changes what the check runs; your teacher has "
                     "been told and will look at it.",
                     "call the functions you need directly, without exec, eval, run_cell, "
                     "modules written to disk, changes to code objects or assignments to "
                     "the attributes of modules."),
    # quaternions (lesson 07)
    "scalar_last": ("Your quaternion has the scalar last (x, y, z, w), as scipy and ROS store "
                    "it; here the scalar comes first.", "write q = (w, x, y, z)."),
    "scalar_first": ("Your quaternion has the scalar first (w, x, y, z); scipy and ROS expect "
                     "it last.", "reorder it to (x, y, z, w)."),
    "half_angle": ("Your quaternion uses the whole angle: q = (cos theta, k sin theta) is the "
                   "rotation by 2 theta.", "a quaternion holds the half angle: "
                                           "q = (cos(theta/2), k sin(theta/2))."),
    "product_order": ("Your quaternion is the product in the other order ({detail}).",
                      "R(p q) = R(p) R(q): as with matrices, a fixed-axis step multiplies on "
                      "the left, a current-axis step on the right."),
    "not_unit_quaternion": ("Your quaternion points the right way but is not a unit "
                            "quaternion (|q| = {detail}).", "divide q by its norm."),
    "linear_interpolation": ("Your answer interpolates the matrix entries linearly: the "
                             "result is not a rotation.", "interpolate the rotation, e.g. "
                             "R0 exp(t log(R0^T R1)) (slerp)."),
    "euler_interpolation": ("Your answer interpolates Euler angles: a rotation, but not the "
                            "one on the shortest path.", "slerp moves about one fixed axis "
                            "at constant speed: R0 exp(t log(R0^T R1))."),
    "long_arc": ("Your answer goes the long way round (more than a half turn).",
                 "if q0 . q1 < 0, use -q1: q and -q are the same rotation."),
    "t_reversed": ("Your answer is at 1 - t: it starts from R1.",
                   "at t = 0 slerp gives R0, at t = 1 R1."),
    # the checks' second pass: quaternions, singular cases, frames
    "scalar_reversed": ("Your quaternion is reversed (q[::-1]): {detail}.",
                        "moving the scalar to the other end keeps x, y, z in their order: "
                        "q[[3, 0, 1, 2]] or q[[1, 2, 3, 0]]."),
    "conjugate": ("Your quaternion is the conjugate (w, -x, -y, -z): the inverse rotation, R^T "
                  "where R was asked.", "for R_k,theta the vector part is +k sin(theta/2); "
                                        "check the sign of the angle and of each step."),
    "quaternion_axis_raw": ("Your quaternion uses the axis without normalizing it first.",
                            "q = (cos(theta/2), k sin(theta/2)) needs |k| = 1: use k / |k|."),
    "trig_of_degrees": ("Your answer takes the cosine and sine of an angle in degrees: numpy's "
                        "trigonometric functions work in radians.",
                        "convert the angle with np.radians (np.deg2rad) before halving it."),
    "elementwise_product": ("Your quaternion is the element-wise product of the quaternions "
                            "(numpy's *), not their Hamilton product.",
                            "pq = (pw qw - pv . qv, pw qv + qw pv + pv x qv): "
                            "rl.quaternion_multiply(p, q) computes it."),
    "half_turn_unhandled": ("Your function fails at {detail}.",
                            "there 4 w^2 = 1 + tr R is 0 and dividing by 4 w fails: start "
                            "from the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2 (one is at least "
                            "1) and divide by that one."),
    "singular_theta": ("Your theta is {detail}.",
                       "r33 = cos(theta): +1 is theta = 0, where only phi + psi is "
                       "determined, -1 is theta = pi, where only phi - psi is."),
    "quadrant_lost": ("Some of your angles are off by pi: np.arctan(y / x) loses the quadrant "
                      "(its angles lie in (-pi/2, pi/2) only).",
                      "use np.arctan2(y, x), which reads the signs of y and x separately."),
    "wrong_frame": ("Your answer is {detail}, not the orientation of B relative to A.",
                    "R^A_B = (R^0_A)^T R^0_B: undo A's orientation first, then apply B's."),
    "wrong": ("This is not the right answer yet.", "{detail}"),
}


def raised_name(text):
    """What the feedback says of an exception the student's function raised on a test input:
    the name of a built-in exception (``ZeroDivisionError``), never its message, which could
    carry the hidden input out; any other exception is "an exception of your own"."""
    import builtins
    name = str(text).split(":", 1)[0].strip()
    known = name in LIBRARY_EXCEPTIONS or (isinstance(getattr(builtins, name, None), type)
                                           and issubclass(getattr(builtins, name), BaseException))
    return name if known else "an exception of your own"


LIBRARY_EXCEPTIONS = {"LinAlgError", "AxisError", "NotARotationError", "InputTypeError",
                      "UsageError"}
"""Exceptions of numpy, rotlib and IPython named in the feedback as they are."""


def correct(detail=""):
    """Full marks, with an optional remark (never the expected value)."""
    return Verdict(1.0, f"✔ Correct.{' ' + detail if detail else ''}", None)


def wrong(code, detail="", score=0.0):
    """A verdict naming the mistake ``code`` of ``MISTAKES``."""
    what, hint = MISTAKES[code]
    what, hint = what.format(detail=detail), hint.format(detail=detail)
    return Verdict(score, f"✘ {what} Hint: {hint}", code)


def decode(data):
    """Inverse of the collector's encoding: JSON data to floats, lists, ``Raised``..."""
    if isinstance(data, list):
        return [decode(v) for v in data]
    if isinstance(data, dict):
        if "error" in data:
            return Raised(str(data["error"]))
        if "$f" in data:
            return float(data["$f"])
        if "$c" in data:
            re, im = (decode(v) for v in data["$c"])
            return complex(re, im)
        return Unsupported(str(data.get("$type", "unknown")))
    return data


def parse_emitted(emitted_json):
    """The decoded payload of one emitted line (``None`` when absent or unreadable)."""
    if emitted_json is None:
        return None
    try:
        data = json.loads(emitted_json)
    except ValueError:
        return None
    return data if isinstance(data, dict) else None


def as_array(value, shape, what):
    """``(array, None)`` if ``value`` is numbers of ``shape``, else ``(None, verdict)``."""
    if value is None:
        return None, wrong("not_answered")
    if isinstance(value, Raised):
        return None, wrong("not_evaluated", value.text)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None, wrong("wrong_shape", f"expected {what}")
    if arr.shape != shape:
        return None, wrong("wrong_shape", f"expected {what}, got shape {arr.shape}")
    return arr, None


def close(a, b, tol=MATRIX_TOL):
    """Entry-wise closeness of two arrays (False if either holds NaN)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol))


def rotation_defect(R):
    """The first failing property of a candidate rotation, or ``None`` if it is one."""
    gram = np.max(np.abs(R.T @ R - np.eye(3)))
    if gram > MATRIX_TOL:
        return f"R^T R differs from I by {gram:.2g}"
    if np.linalg.det(R) < 0:
        return "det R = -1: a reflection"
    return None


def wrap(angle):
    """An angle in (-pi, pi]: compare angles 2 pi apart as equal."""
    return math.pi - (math.pi - angle) % (2 * math.pi)


CHECKERS = {}
"""name -> Checker: every function usable in a CHECK cell."""


def register(checker):
    """Add ``checker`` to the registry and return it."""
    CHECKERS[checker.name] = checker
    return checker


def as_json(data):
    """The collector's dict as the JSON text the kernel would print."""
    return json.dumps(data, allow_nan=False)
