"""Where Euler and roll-pitch-yaw angles are singular (gimbal lock), per sample.

ZYZ: the third column of R_ZYZ is (c_φ s_θ, s_φ s_θ, c_θ), so hypot(r13, r23) = |s_θ|;
at s_θ = 0 the first and last rotations share an axis and only φ ± ψ is determined.
RPY: the first column of R_{z,φ} R_{y,θ} R_{x,ψ} is (c_φ c_θ, s_φ c_θ, -s_θ), so
hypot(r11, r21) = |c_θ|; at c_θ = 0 only φ ∓ ψ is determined.
"""
from typing import Any, Optional

import numpy as np

from ._backend import InputTypeError
from .so3 import DEFAULT_TOL, NotARotationError, apply_to_rotations
from ._typing import ArrayLike, Bool, Namespace, Real

#: "Singular" means zero to rounding: at or below this margin the text's convention phi = 0
#: applies; above it the general formulas do (and stay accurate).
SINGULAR_TOL = 1e-15

def first_angle(a: Real, b: Real, branch: float, m: Namespace) -> tuple[Real, Real, Real, Real]:
    """The first angle φ of a ZYZ or RPY triple, from the entry pair that carries it.

    ZYZ: (r13, r23) = s_θ (c_φ, s_φ); RPY: (r11, r21) = c_θ (c_φ, s_φ). With h = |(a, b)|
    the sign of s_θ (resp. c_θ) is the branch. Where h <= SINGULAR_TOL the text's
    convention φ = 0 applies.

    Returns
    -------
    p, c, s, phi
        c_φ, s_φ (1, 0 at the singularity) and φ itself, after p: the value of s_θ
        (resp. c_θ) times the branch that the caller's θ is to reproduce. That is h in
        general; at the singularity, where φ = 0 leaves only a tilt about y, it is the part
        of (a, b) along x that such a tilt can reproduce (a times the branch, or 0 if its
        sign is the other branch's): the closest matrix with φ = 0 (keeping h instead
        misplaced the rest of the tilt, doubling the error for φ near π).
    """
    h = m.sqrt(a * a + b * b)
    singular = h <= SINGULAR_TOL
    h1 = m.where(singular, 1.0, h)
    c = m.where(singular, 1.0, branch * a / h1)
    s = m.where(singular, 0.0, branch * b / h1)
    along = branch * a
    p = m.where(singular, m.where(along > 0.0, along, 0.0), h)
    return p, c, s, m.atan2(s, c)


_MARGIN_ENTRIES = {"zyz": (2, 5), "rpy": (0, 3)}   # (r13, r23) and (r11, r21), row-major


def singular_margin(R: ArrayLike, convention: str = "zyz", tol: float = DEFAULT_TOL) -> Any:
    """Distance to gimbal lock: |sin θ| for ZYZ, |cos θ| for RPY (batched).

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices (validated).
    convention : {"zyz", "rpy"}
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    float or ndarray, shape S
    """
    try:
        i, j = _MARGIN_ENTRIES[convention]
    except KeyError:
        raise ValueError(f"convention must be 'zyz' or 'rpy', got {convention!r}") from None
    values, shape = apply_to_rotations(R, lambda r, m: (m.sqrt(r[i] * r[i] + r[j] * r[j]),), tol)
    return values[0] if shape is None else values[..., 0]


def zyz_singular_margin(R: ArrayLike, tol: float = DEFAULT_TOL) -> Any:
    """|sin θ| of the ZYZ angles of ``R``: hypot(r13, r23). See :func:`singular_margin`."""
    return singular_margin(R, "zyz", tol)


def rpy_singular_margin(R: ArrayLike, tol: float = DEFAULT_TOL) -> Any:
    """|cos θ| of the RPY angles of ``R``: hypot(r11, r21). See :func:`singular_margin`."""
    return singular_margin(R, "rpy", tol)


def near_gimbal_lock(R: ArrayLike, convention: str = "zyz", margin: Optional[float] = None,
                     tol: Optional[float] = None) -> Bool:
    """Per sample: is ``R`` within ``margin`` of an Euler (ZYZ) or RPY singularity?

    A looser indicator than the library's own singular test (:data:`SINGULAR_TOL`), for lessons
    and feedback: near it, small changes of R move φ and ψ a lot.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices (validated).
    convention : {"zyz", "rpy"}
    margin : float, default 1e-6
        The distance from the singular set, in |sin θ| (ZYZ) or |cos θ| (RPY).
    tol : float, default 1e-9
        Orthonormality tolerance of the input check, as everywhere in rotlib. Given alone
        it is refused: it used to be the margin.

    Returns
    -------
    bool or ndarray of bool, shape S

    Examples
    --------
    >>> import rotlib as rl
    >>> bool(rl.near_gimbal_lock(rl.zyz_to_matrix(0.3, 1e-9, 0.2)))
    True
    >>> bool(rl.near_gimbal_lock(rl.rpy_to_matrix(0.3, 0.2, 0.1), "rpy", margin=0.5))
    False
    """
    if tol is not None and margin is None:
        raise InputTypeError("near_gimbal_lock: tol is the orthonormality tolerance of R, as "
                        "everywhere in rotlib; the distance from gimbal lock is margin. "
                        f"Pass margin=... (and tol={tol!r} only if R needs it)")
    margin = _DEFAULT_MARGIN if margin is None else check_margin(margin)
    tol = DEFAULT_TOL if tol is None else tol
    try:
        return singular_margin(R, convention, tol) <= margin
    except NotARotationError as exc:                   # the hint names tol: margin too
        message = str(exc).replace("pass tol=", f"pass margin={margin!r}, tol=")
        raise NotARotationError(message) from None


#: the default of :func:`near_gimbal_lock`'s margin
_DEFAULT_MARGIN = 1e-6


def check_margin(margin: object) -> float:
    """``margin`` as a float: a real number in [0, 1] (|sin θ| and |cos θ| are)."""
    if type(margin) is bool or not isinstance(margin, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"margin must be a real number, got {margin!r}")
    if not 0.0 <= margin <= 1.0:
        raise ValueError(f"margin must be in [0, 1] (a distance in |sin θ| or |cos θ|), "
                         f"got {margin!r}")
    return float(margin)
