"""Checkers whose answer is a parameterization: ZYZ or RPY angles, axis-angle, one angle.

Every answer is checked through the forward map (angles -> matrix, compared with R), so every
valid solution passes: any Euler solution in the singular case, angles 2 pi apart, (k, theta)
or (-k, -theta). The mistakes are recognised the same way: the answer would be right *if* it
were read in degrees, reversed, transposed, with Atan2's arguments swapped or a sign flipped.
An inverse *function* is held to more: the round trip through the forward map must agree with
R to ``ROUND_TRIP_TOL``, near-singular inputs included.
"""
import itertools
import math

import numpy as np

import rotlib as rl

from ._core import ROUNDED_TOL, SIGN_TOL, as_array, close, correct, wrap, wrong, Raised
from ._kinds import function_checker, value_checker
from ._rounding import rounded
from . import ladders

FORWARD = {"zyz": rl.zyz_to_matrix, "rpy": rl.rpy_to_matrix}
SINGULAR_TEXT = {"zyz": "theta = 0 or pi, where r13 = r23 = 0",
                 "rpy": "pitch theta = +-pi/2, where r11 = r21 = 0",
                 "axis_angle": "theta = 0 or pi, where sin(theta) = 0"}
BRANCH_TEXT = {("zyz", 1): "theta in [0, pi]", ("zyz", -1): "theta in [-pi, 0]",
               ("rpy", 1): "theta in [-pi/2, pi/2]", ("rpy", -1): "cos(theta) <= 0"}
NAMES = {"zyz": ("phi", "theta", "psi"),
         "rpy": ("the roll phi", "the pitch theta", "the yaw psi")}
NEAR = 1e-9        # closer than this to a singular case, a branch is not enforced
NEAR_KIND = 1e-3   # closer than this, an input is "near-singular" in the feedback
ROUND_TRIP_TOL = 1e-10
"""Largest Frobenius norm of forward(f(R)) - R accepted from an inverse *function*: a careful
implementation stays near 1e-15 everywhere; arccos of the trace, arcsin of r31 or a loose
singular threshold (|s_theta| < 1e-6) miss it by orders of magnitude on inputs 1e-7 to 1e-10
from a singular case (value answers keep ``MATRIX_TOL``)."""


def singular_distance(R, convention):
    """``(d, where)``: |sin theta| (ZYZ, axis-angle) or |cos theta| (RPY) of ``R`` -- about
    the angle to the nearest singular case -- and that case, e.g. ``"theta = pi"``."""
    R = np.asarray(R, dtype=float)
    if convention == "zyz":
        return math.hypot(R[0, 2], R[1, 2]), "theta = 0" if R[2, 2] > 0 else "theta = pi"
    if convention == "rpy":
        pitch = "pitch theta = pi/2" if R[2, 0] < 0 else "pitch theta = -pi/2"
        return math.hypot(R[0, 0], R[1, 0]), pitch
    w = (R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])   # 2 sin(theta) k
    return math.hypot(*w) / 2, "theta = 0" if np.trace(R) > 1 else "theta = pi"


def is_singular(R, convention):
    """Is ``R`` a singular case of the parameterization ``convention``, to rounding?"""
    return singular_distance(R, convention)[0] < NEAR


def describe_case(R, convention):
    """``(text, category)``: the kind of test input ``R`` is, for the feedback of a function
    part -- "theta = pi", "near-singular, about 1e-8 from theta = 0", "a general rotation",
    never its values -- and ``"singular"``, ``"near"`` or ``None``."""
    distance, where = singular_distance(R, convention)
    if distance <= rl.SINGULAR_TOL:
        return where, "singular"
    if distance < NEAR_KIND:
        return f"near-singular, about 1e{round(math.log10(distance))} from {where}", "near"
    return "a general rotation", None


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


def _flipped(a, subset):
    """``a`` with the angles at ``subset`` negated."""
    b = a.copy()
    b[list(subset)] *= -1
    return b


def _theta_to_other_branch(a, convention, degrees):
    """``a`` with theta alone moved to the other branch: -theta (ZYZ), pi - theta (RPY)."""
    b = a.copy()
    b[1] = -a[1] if convention == "zyz" else (180.0 if degrees else math.pi) - a[1]
    return b


def _sign_text(subset, convention):
    """"theta has the wrong sign", "phi and psi have the wrong sign"."""
    names = [NAMES[convention][i] for i in subset]
    return f"{' and '.join(names)} {'has' if len(names) == 1 else 'have'} the wrong sign"


FLIPS = [(1,), (0,), (2,), (0, 2), (0, 1), (1, 2), (0, 1, 2)]
SHIFTS = [(0,), (1,), (2,), (0, 1), (1, 2), (0, 2), (0, 1, 2)]


def _quadrant_lost(a, R, fwd, degrees):
    """Would ``a`` be right with pi added to some of its angles, each of them in arctan's
    range [-pi/2, pi/2]? np.arctan(y / x) returns the angle of arctan2(y, x) minus pi (or
    plus pi) whenever x < 0."""
    half = 180.0 if degrees else math.pi
    for subset in SHIFTS:
        b = a.copy()
        b[list(subset)] += half
        if np.all(np.abs(a[list(subset)]) <= half / 2 + SIGN_TOL) and close(fwd(b), R):
            return True
    return False


def _regular_mistake(a, R, fwd, convention, branch, degrees):
    """The named mistake of angles ``a`` of a non-singular ``R``, or None."""
    if close(fwd(a[::-1]), R):
        return wrong("roll_yaw_swapped" if convention == "rpy" else "phi_psi_swapped")
    if close(fwd(a), R.T):
        return wrong("transpose", "these are the angles of R^T, not of R")
    if _atan2_swapped(a, R, fwd, degrees):
        return wrong("atan2_swapped")
    if _quadrant_lost(a, R, fwd, degrees):   # before the branch: both can add pi to phi, psi
        return wrong("quadrant_lost")
    if branch and close(fwd(_theta_to_other_branch(a, convention, degrees)), R):
        return wrong("branch_theta_only")
    subset = next((s for s in FLIPS if close(fwd(_flipped(a, s)), R)), None)
    return wrong("sign_error", _sign_text(subset, convention)) if subset else None


def _other_singular_end(a, R, convention, degrees):
    """The text for ZYZ angles ``a`` whose theta is the other singular case than the
    singular ``R``'s (theta = 0 for r33 = -1, or theta = pi for r33 = +1), else None."""
    cos_theta = math.cos(math.radians(a[1]) if degrees else a[1])
    if convention != "zyz" or abs(abs(cos_theta) - 1) > 1e-6 or cos_theta * R[2, 2] > 0:
        return None
    return (f"{'0' if cos_theta > 0 else 'pi'}, but r33 = {R[2, 2]:+.0f} here: R is the "
            "other singular case")


def _combination_swapped(a, R, convention, both, degrees):
    """Do ``a``'s angles give the determined combination ``both`` (phi + psi or phi - psi)
    of the singular ``R`` as pi/2 minus the right one, up to signs: the text's Atan2(x, y)
    typed as arctan2(x, y) (with or without the minus sign that the combination takes)?"""
    ar = np.radians(a) if degrees else a
    combination = ar[0] + ar[2] if both == "phi + psi" else ar[0] - ar[2]
    quarter = math.pi / 2
    for right in (quarter - combination, quarter + combination, -quarter - combination,
                  combination - quarter):
        if close(FORWARD[convention](right, ar[1], 0.0), R):   # phi = right, psi = 0
            return True
    return False


def _singular_mistake(a, R, fwd, convention, degrees=False):
    """The named mistake of angles ``a`` of a singular ``R`` (only theta and one combination
    of phi and psi are determined there), or None."""
    _, where = singular_distance(R, convention)
    both = "phi - psi" if where in ("theta = pi", "pitch theta = pi/2") else "phi + psi"
    other_end = _other_singular_end(a, R, convention, degrees)
    if other_end:
        return wrong("singular_theta", other_end)
    for subset in [(0, 2)] + [s for s in FLIPS if s != (0, 2)]:
        if close(fwd(_flipped(a, subset)), R):
            text = (f"at {where} only {both} is determined, and yours has the wrong sign"
                    if subset == (0, 2) else _sign_text(subset, convention))
            return wrong("sign_error", text)
    if _combination_swapped(a, R, convention, both, degrees):
        return wrong("atan2_swapped")
    return None


@value_checker
def diagnose_angles(value, R, convention="zyz", branch=None, degrees=False):
    """Euler angles (phi, theta, psi) of ``R``: ``convention`` "zyz" (Rz Ry Rz) or "rpy"
    (Rz(phi) Ry(theta) Rx(psi)); ``branch`` 1 or -1 if one is asked; radians unless
    ``degrees``."""
    a, bad = as_array(value, (3,), "three angles (phi, theta, psi)")
    if bad:
        return bad
    R = np.asarray(R, dtype=float)
    distance = singular_distance(R, convention)[0]
    if not np.all(np.isfinite(a)):
        return wrong("singular_unhandled", SINGULAR_TEXT[convention]) if distance < NEAR_KIND \
            else wrong("not_finite")
    fwd = lambda x, deg=degrees: FORWARD[convention](*x, degrees=deg)  # noqa: E731
    if close(fwd(a), R):
        if branch and distance >= NEAR and not _on_branch(a, convention, branch, degrees):
            return wrong("other_branch", f"{BRANCH_TEXT[convention, branch]} was asked")
        return correct()
    looks_rounded = rounded(a, lambda tol: close(fwd(a), R, tol),
                            3 * (math.pi / 180 if degrees else 1))
    if looks_rounded:
        return looks_rounded
    if close(fwd(a, not degrees), R):
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's trigonometric functions work in radians")
    mistake = _singular_mistake(a, R, fwd, convention, degrees) if distance < NEAR else \
        _regular_mistake(a, R, fwd, convention, branch, degrees)
    if mistake:
        return mistake
    if distance < NEAR_KIND:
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


def _frame_mistake(M, frames):
    """What the rotation ``M`` is instead of R^A_B = A^T B, ``frames`` = (A, B) the
    orientations of frames A and B in frame 0, or None."""
    A, B = (np.asarray(F, dtype=float) for F in frames)
    others = [(B @ A.T, "the rotation R^0_B (R^0_A)^T: the turn from A to B written in frame 0"),
              (A @ B.T, "the rotation R^0_A (R^0_B)^T: the turn from B to A written in frame 0"),
              (B, "the orientation of B in frame 0 (R^0_B alone)")]
    return next((text for other, text in others if close(M, other)), None)


@value_checker
def diagnose_axis_angle(value, R, degrees=False, frames=None):
    """An axis-angle pair (k, theta) of ``R``, k a unit vector; radians unless ``degrees``.
    ``frames`` (A, B): ``R`` is A^T B, the orientation of frame B relative to frame A, and
    the answers of the wrong products are named."""
    k, theta, bad = _pair(value)
    if bad:
        return bad
    R = np.asarray(R, dtype=float)
    near = singular_distance(R, "axis_angle")[0] < NEAR_KIND
    norm = float(np.linalg.norm(k))
    if not (np.all(np.isfinite(k)) and np.isfinite(theta)) or norm < 1e-12:
        return wrong("singular_unhandled", SINGULAR_TEXT["axis_angle"]) if near \
            else wrong("not_finite" if norm >= 1e-12 else "axis_not_unit")
    fwd = lambda deg=degrees: rl.axis_angle_to_matrix(k, theta, degrees=deg)  # noqa: E731
    if close(fwd(), R):
        if abs(norm - 1) <= 1e-6:
            return correct()
        return wrong("singular_unhandled", SINGULAR_TEXT["axis_angle"]) if near \
            else wrong("axis_not_unit")
    looks_rounded = rounded(np.append(k, theta), lambda tol: close(fwd(), R, tol)
                            and abs(norm - 1) <= max(tol, ROUNDED_TOL), 4)
    if looks_rounded:
        return looks_rounded
    if close(fwd(not degrees), R):
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's arccos returns radians")
    if close(fwd(), R.T):
        return wrong("transpose", "(k, -theta) and (-k, theta) describe R^T")
    frame = _frame_mistake(fwd(), frames) if frames is not None else None
    if frame:
        return wrong("wrong_frame", frame)
    if near:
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
    off = lambda deg: abs(abs(wrap(math.radians(t) if deg else float(t))) - theta)  # noqa: E731
    if off(degrees) <= 1e-6:
        return correct()
    looks_rounded = rounded(t, lambda tol: off(degrees) <= tol, math.pi / 180 if degrees else 1)
    if looks_rounded:
        return looks_rounded
    if off(not degrees) <= 1e-6:
        return wrong("radians_for_degrees") if degrees else \
            wrong("degrees_for_radians", "numpy's arccos returns radians")
    return wrong("wrong", "the trace of R_k,theta is 1 + 2 cos(theta).")


RY90 = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])       # pitch pi/2, exact zeros
RX180 = np.diag([1.0, -1.0, -1.0])                           # R_x(pi), exact zeros
HALF_TURN = np.array([[-1.0, -4, 8], [-4, -7, -4], [8, -4, -1]]) / 9   # k = (2, -1, 2)/3


def public_rotations(convention):
    """The self-check's inputs for an inverse function: random rotations, exact singular
    cases (exact zeros), and rotations 1e-4 to 1e-10 from a singular case, computed as
    products so that their entries carry rounding noise, as a notebook's do (the text's
    formulas lose digits there; exact-looking inputs would hide that)."""
    rng = np.random.default_rng(7)
    random = [rl.zyz_to_matrix(*rng.uniform(-3, 3, 3)) for _ in range(5)]
    pi = math.pi
    def zyz(phi, theta, psi):    # products, as a notebook computes them: rounding noise
        return rl.rotz(phi) @ rl.roty(0.7) @ rl.roty(theta - 0.7) @ rl.rotz(psi)

    def rpy(phi, theta, psi):
        return rl.rotz(phi) @ rl.roty(0.6) @ rl.roty(theta - 0.6) @ rl.rotx(psi)

    def kt(k, theta):
        return rl.axis_angle_to_matrix(k, 0.4) @ rl.axis_angle_to_matrix(k, theta - 0.4)
    singular = {"zyz": [np.eye(3), rl.rotz(0.8), rl.rotz(-2.0) @ RX180,
                        zyz(0.4, 1e-4, 0.3), zyz(-1.2, pi - 1e-7, 2.1), zyz(2.5, 1e-10, -0.7),
                        zyz(-0.3, 1e-8, 2.2), zyz(0.9, pi - 1e-9, -1.1)],
                "rpy": [RY90, RY90 @ rl.rotx(0.6), RY90.T @ rl.rotx(-1.1),
                        rpy(0.3, pi / 2 - 1e-4, 0.2), rpy(-1.0, -pi / 2 + 1e-7, 2.0),
                        rpy(0.8, pi / 2 - 1e-10, -0.4)],
                "axis_angle": [np.eye(3), RX180, HALF_TURN, kt([1, 2, 2], pi - 1e-4),
                               kt([0, 1, -1], 1e-7), kt([3, -1, 2], pi - 1e-9),
                               kt([1, 1, 1], 1e-10)]}
    return random + singular[convention]


def _branches(convention="zyz", branches=None, **problem):
    """Keyword sets to call the student's function with: one per asked branch."""
    return [{"branch": b} for b in branches] if branches else [{}]


def _round_trip_error(output, R, convention, degrees):
    """Frobenius norm of forward(output) - R, for an output the diagnosis accepted."""
    if convention == "axis_angle":
        k, theta = output
        back = rl.axis_angle_to_matrix(np.asarray(k, dtype=float), float(theta), degrees=degrees)
    else:
        back = FORWARD[convention](*np.asarray(output, dtype=float), degrees=degrees)
    return float(np.linalg.norm(back - R))


@function_checker(public_inputs=lambda convention="zyz", **p: public_rotations(convention),
                  describe_case=lambda R, kw, convention="zyz", **p: describe_case(R, convention),
                  singular_text=lambda convention="zyz", **p: SINGULAR_TEXT[convention],
                  call_kwargs=_branches)
def diagnose_inverse_function(output, R, kw, convention="zyz", branches=None, branch=1,
                              degrees=False):
    """A function ``f(R)`` (``f(R, branch=b)`` for each of ``branches``) returning the angles
    of ``convention`` "zyz" or "rpy" (on the asked branch), or (k, theta) for "axis_angle",
    accurate to ``ROUND_TRIP_TOL`` in a round trip."""
    R = np.asarray(R, dtype=float)
    if convention == "axis_angle":
        verdict = diagnose_axis_angle.diagnose(output, R=R, degrees=degrees)
    else:
        verdict = diagnose_angles.diagnose(output, R=R, convention=convention,
                                           branch=kw.get("branch", branch), degrees=degrees)
    if verdict.score == 1.0 or verdict.mistake == "rounded":   # right, but how accurate?
        error = _round_trip_error(output, R, convention, degrees)
        if error > ROUND_TRIP_TOL:
            return ladders.first_rung(wrong("inaccurate", f"{error:.0e}"),
                                      "check_inverse_function", convention)
    return verdict
