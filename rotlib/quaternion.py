"""Unit quaternions, rotation vectors and interpolation (beyond the text: lesson 07).

Conventions, written down once:

- A quaternion is **scalar first**, q = (w, x, y, z) = (cos θ/2, k sin θ/2) for R_{k,θ}.
  scipy (``Rotation.as_quat``) and ROS (``geometry_msgs/Quaternion``) put the scalar last,
  (x, y, z, w): convert with ``q[..., [1, 2, 3, 0]]`` and back with ``q[..., [3, 0, 1, 2]]``.
- q and -q are the same rotation (the double cover); :func:`matrix_to_quaternion` returns the
  one with w >= 0 (at w = 0, a half turn, the first non-zero of x, y, z is positive).
- :func:`quaternion_multiply` is the Hamilton product, so R(p q) = R(p) R(q): p q rotates
  by q first, then by p about the fixed frame, exactly as matrices compose.
- A rotation vector is w = θ k with θ in [0, π] (:func:`matrix_to_rotvec`); any vector is
  accepted by :func:`rotvec_to_matrix` (its norm is the angle), and R = exp([w]_x).
"""
import math
import sys
from functools import partial
from typing import Any, Optional, Sequence, cast

import numpy as np

from . import _compiled as compiled
from ._backend import SCALAR, VECTOR, at_index, chunks, finite_scalars, is_scalar, real_array
from ._rodrigues import batch, quaternion_entries, rotvec_entries
from .so3 import DEFAULT_TOL, NotARotationError, apply_to_rotations
from ._typing import Array, ArrayLike, Namespace, Real

_UPSCALE = 2.0 ** 600             # exact rescaling of vectors whose squares are subnormal
#: the compiled loops of _shepperd and _rotvec, with the check (rotlib/_kernel.c), where built
_QUATERNION_LOOP, _ROTVEC_LOOP = (
    (None, None) if compiled.shepperd_rows is None
    else (partial(compiled.shepperd_rows, 0), partial(compiled.shepperd_rows, 1)))


def _vectors(v: ArrayLike, n: int, what: str, finite: bool = True) -> Array:
    """A float64 array of shape S+(n,) from `v`; ValueError naming the problem. With
    ``finite=False`` the entries are not checked finite here: the caller's compiled loop
    checks them in its one pass and, if it finds one, calls this again to raise."""
    a = real_array(v, what)[0]
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{what} must have shape ({n},) or (..., {n}), got {a.shape}")
    if finite and not np.isfinite(a).all():
        bad = int((~np.isfinite(a)).sum())
        raise ValueError(f"{what} contains non-finite values ({bad} of {a.size} entries)")
    return a


def _single(v: Any, n: int) -> Optional[list[Any]]:
    """The n floats of a plain list/tuple/1-d array of length n (the fast path), else None."""
    if type(v) in (list, tuple) and len(v) == n and all(type(c) in (float, int) for c in v):
        return [float(c) for c in v] if finite_scalars(v, "entries") else None
    if type(v) is np.ndarray and v.shape == (n,) and v.dtype == np.float64:
        vals = v.tolist()
        return vals if math.isfinite(sum(map(abs, vals))) else None
    return None


# ---------------------------------------------------------------------------------------
# quaternion -> matrix


def quaternion_to_matrix(q: ArrayLike) -> Array:
    """The rotation matrix of the quaternion ``q = (w, x, y, z)`` (scalar first).

    Parameters
    ----------
    q : array_like, shape S+(4,)
        Any non-zero quaternion; it is normalised.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Raises
    ------
    ValueError
        For a zero, non-finite or wrongly shaped quaternion.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> c, s = np.cos(0.2), np.sin(0.2)
    >>> np.allclose(rl.quaternion_to_matrix([c, 0, 0, s]), rl.rotz(0.4))
    True
    >>> np.allclose(rl.quaternion_to_matrix([-c, 0, 0, -s]), rl.rotz(0.4))   # -q: same R
    True
    """
    one = _single(q, 4)
    if one is not None:
        if not any(one):
            raise ValueError(_ZERO_QUATERNION.format(where=""))
        return np.array(quaternion_entries(SCALAR, *one)).reshape(3, 3)
    q = _vectors(q, 4, "quaternion", finite=compiled.quaternion_rows is None)
    S = q.shape[:-1]
    out = np.empty(S + (3, 3))
    bad = batch("quaternion", out.reshape(-1, 9), q.reshape(-1, 4))
    if bad >= 0:                  # the compiled loop stops at a zero or non-finite one
        _vectors(q, 4, "quaternion")                   # raises for any non-finite entry
        raise ValueError(_ZERO_QUATERNION.format(where=at_index(S, bad)))
    return out


_ZERO_QUATERNION = "quaternion must be non-zero{where}: the zero quaternion is no rotation"


# ---------------------------------------------------------------------------------------
# matrix -> quaternion


def shepperd_row(r: Sequence[Real], m: Namespace) -> tuple[Real, Real, Real, Real]:
    """(w, x, y, z) of the rotation with entries r (row-major), up to a non-zero scale.

    The rows of the symmetric matrix 4 q q^T are sums and differences of the r_ij; the row
    with the largest diagonal entry (Shepperd's method) is q times a scale of either sign,
    well conditioned everywhere, θ = π included. The axis-angle inverse uses it too.
    """
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = r
    a, b, c = r32 - r23, r13 - r31, r21 - r12          # 4 w (x, y, z)
    d, e, f = r12 + r21, r13 + r31, r23 + r32          # 4 (xy, xz, yz)
    dw, dx = 1.0 + r11 + r22 + r33, 1.0 + r11 - r22 - r33   # 4 w², 4 x²
    dy, dz = 1.0 - r11 + r22 - r33, 1.0 - r11 - r22 + r33   # 4 y², 4 z²
    use_w, use_x, use_y = dw >= m.max(dx, dy, dz), dx >= m.max(dy, dz), dy >= dz

    def pick(qw: Real, qx: Real, qy: Real, qz: Real) -> Real:                          # the chosen row's entry
        return m.where(use_w, qw, m.where(use_x, qx, m.where(use_y, qy, qz)))

    return pick(dw, a, b, c), pick(a, dx, d, e), pick(b, d, dy, f), pick(c, e, f, dz)


def _shepperd(r: Sequence[Real], m: Namespace) -> tuple[Real, Real, Real, Real]:
    """Unit q = (w, x, y, z) of the rotation with entries r, w >= 0."""
    w, x, y, z = shepperd_row(r, m)
    # the sign that makes w >= 0, and at w = 0 the first non-zero of x, y, z positive
    lead = m.where(w != 0, w, m.where(x != 0, x, m.where(y != 0, y, z)))
    inv = m.where(lead < 0, -1.0, 1.0) / m.sqrt(w * w + x * x + y * y + z * z)
    return w * inv, x * inv, y * inv, z * inv


def matrix_to_quaternion(R: ArrayLike, tol: float = DEFAULT_TOL) -> Array:
    """The unit quaternion (w, x, y, z) of a rotation matrix, scalar first, w >= 0.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices; checked (see :func:`rotlib.is_rotation`).
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    ndarray, shape S+(4,)

    Raises
    ------
    NotARotationError
        If R is not a rotation matrix (the message says why).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.matrix_to_quaternion(rl.rotz(np.pi / 2)), 12)
    array([0.70710678, 0.        , 0.        , 0.70710678])
    >>> rl.matrix_to_quaternion(np.diag([1.0, -1.0, -1.0]))   # a half turn about x: w = 0
    array([0., 1., 0., 0.])
    """
    values, shape = apply_to_rotations(R, _shepperd, tol, _QUATERNION_LOOP, 4)
    return _plus_zero(values, shape)


# ---------------------------------------------------------------------------------------
# Hamilton product


def _hamilton(p: Any, q: Any) -> tuple[Real, Real, Real, Real]:
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def quaternion_multiply(p: ArrayLike, q: ArrayLike) -> Array:
    """The Hamilton product p q, so that R(p q) = R(p) R(q).

    Parameters
    ----------
    p, q : array_like, shape S+(4,) and T+(4,)
        Quaternions, scalar first; the leading shapes broadcast.

    Returns
    -------
    ndarray, shape broadcast(S, T)+(4,)

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> p = rl.matrix_to_quaternion(rl.rotx(0.3))
    >>> q = rl.matrix_to_quaternion(rl.rotz(0.5))
    >>> np.allclose(rl.quaternion_to_matrix(rl.quaternion_multiply(p, q)),
    ...             rl.rotx(0.3) @ rl.rotz(0.5))
    True
    """
    one_p, one_q = _single(p, 4), _single(q, 4)
    if one_p is not None and one_q is not None:
        return _checked_product(np.array(_hamilton(one_p, one_q)))
    p, q = _vectors(p, 4, "quaternion p"), _vectors(q, 4, "quaternion q")
    try:
        shape = np.broadcast_shapes(p.shape[:-1], q.shape[:-1])
    except ValueError:
        raise ValueError(f"quaternion shapes do not broadcast together: {p.shape}, "
                         f"{q.shape}") from None
    p = np.broadcast_to(p, shape + (4,)).reshape(-1, 4)
    q = np.broadcast_to(q, shape + (4,)).reshape(-1, 4)
    out = np.empty((p.shape[0], 4))
    with np.errstate(over="ignore", under="ignore"):     # checked below
        for part in chunks(p.shape[0]):
            for i, e in enumerate(_hamilton(p[part].T, q[part].T)):
                out[part, i] = e
    return _checked_product(out).reshape(shape + (4,))


def _checked_product(out: Array) -> Array:
    """The products ``out`` (S+(4,)); ValueError if one left the float64 range (|pq| is
    |p| |q|: beyond ~1e308 it is infinite, below ~1e-308 it rounds to the zero quaternion,
    which is no rotation; so is a zero p or q)."""
    if not np.isfinite(out).all():
        raise ValueError("quaternion product overflows float64 (|p q| = |p| |q| exceeds "
                         "~1.8e308): normalise p and q first")
    if out.size and not np.abs(out).max(axis=-1).min() > 0:
        raise ValueError("quaternion product is zero: p or q is the zero quaternion, or "
                         "|p q| = |p| |q| underflows (below ~1e-308; normalise p and q first)")
    return out


# ---------------------------------------------------------------------------------------
# rotation vectors (exponential coordinates)


def skew(w: ArrayLike) -> Array:
    """[w]_x, the matrix with [w]_x v = w × v.

    Parameters
    ----------
    w : array_like, shape S+(3,)

    Returns
    -------
    ndarray, shape S+(3, 3)

    Examples
    --------
    >>> import rotlib as rl
    >>> rl.skew([1.0, 2.0, 3.0])
    array([[ 0., -3.,  2.],
           [ 3.,  0., -1.],
           [-2.,  1.,  0.]])
    """
    one = _single(w, 3)
    if one is not None:
        x, y, z = one
        return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    w = _vectors(w, 3, "vector")
    out = np.zeros(w.shape[:-1] + (3, 3))
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -z, y, -x
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = z, -y, x
    return out


def rotvec_to_matrix(w: ArrayLike) -> Array:
    """exp([w]_x): the rotation by θ = |w| about w / |w| (the identity for w = 0).

    Parameters
    ----------
    w : array_like, shape S+(3,)
        Rotation vector(s), any size (the norm is the angle in radians).

    Returns
    -------
    ndarray, shape S+(3, 3)

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.allclose(rl.rotvec_to_matrix([0, 0.4, 0]), rl.roty(0.4))
    True
    >>> rl.rotvec_to_matrix([0.0, 0.0, 0.0])
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    one = _single(w, 3)
    if one is not None:
        return np.array(rotvec_entries(SCALAR, *one)).reshape(3, 3)
    w = _vectors(w, 3, "rotation vector", finite=compiled.rotvec_rows is None)
    out = np.empty(w.shape[:-1] + (3, 3))
    if batch("rotvec", out.reshape(-1, 9), w.reshape(-1, 3)) >= 0:   # non-finite: raises
        _vectors(w, 3, "rotation vector")
    return out


def _rotvec(r: Sequence[Real], m: Namespace) -> tuple[Real, Real, Real]:
    """θ k from the unit quaternion of r (w >= 0): θ = 2 atan2(|v|, w), accurate at 0 and π."""
    w, x, y, z = _shepperd(r, m)
    n2 = x * x + y * y + z * z
    f = 1.0
    if m.extent(n2)[0] < sys.float_info.min:          # θ < ~1e-150: the squares lost digits,
        f = m.where(n2 < sys.float_info.min, _UPSCALE, 1.0)   # so rescale exactly first
        n2 = (x * f) * (x * f) + (y * f) * (y * f) + (z * f) * (z * f)
    n = m.sqrt(n2) / f
    factor = m.where(n > 0, 2.0 * m.atan2(n, w) / m.where(n > 0, n, 1.0), 2.0)
    return factor * x, factor * y, factor * z


def matrix_to_rotvec(R: ArrayLike, tol: float = DEFAULT_TOL) -> Array:
    """The rotation vector w = θ k of a rotation matrix, θ in [0, π].

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices; checked (see :func:`rotlib.is_rotation`).
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    ndarray, shape S+(3,)
        Zero for the identity; at θ = π, w and -w are both valid and one is returned.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.matrix_to_rotvec(rl.rotx(-0.5)), 12)
    array([-0.5,  0. ,  0. ])
    """
    values, shape = apply_to_rotations(R, _rotvec, tol, _ROTVEC_LOOP, 3)
    return _plus_zero(values, shape)


def _plus_zero(values: Any, shape: Optional[tuple[int, ...]]) -> Array:
    """The kernel's outputs as an array, -0.0 made 0.0 (in place: no second array)."""
    if shape is None:
        return cast(Array, np.array(values) + 0.0)
    values += 0.0
    return cast(Array, values)


# ---------------------------------------------------------------------------------------
# interpolation


def slerp(R0: ArrayLike, R1: ArrayLike, t: ArrayLike) -> Array:
    """Spherical linear interpolation from R0 (t = 0) to R1 (t = 1), along the shorter arc.

    R(t) = R0 exp(t log(R0^T R1)): constant angular speed about one fixed axis, the rotation
    analogue of a straight line (what scipy's ``Slerp`` computes).

    Parameters
    ----------
    R0, R1 : array_like, shapes S0+(3, 3) and S1+(3, 3)
        Rotation matrices; checked. Their leading shapes broadcast to the batch shape S:
        the pairs (R0, R1).
    t : float or array_like, shape T
        Fractions in [0, 1]. Every fraction applies to every pair: the result has t's axes
        first, then the pairs' (like ``numpy.multiply.outer``). For one fraction per pair,
        take the diagonal of the result or call once per fraction.

    Returns
    -------
    ndarray, shape T+S+(3, 3)

    Raises
    ------
    NotARotationError
        If R0 or R1 is not a rotation matrix.
    ValueError
        If a t is outside [0, 1] or not finite, or S0 and S1 do not broadcast.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.allclose(rl.slerp(np.eye(3), rl.rotz(1.0), 0.25), rl.rotz(0.25))
    True
    >>> rl.slerp(np.eye(3), rl.rotz(1.0), [0, 0.5, 1]).shape
    (3, 3, 3)
    >>> rl.slerp(np.stack([np.eye(3)] * 2), rl.rotz(1.0), np.linspace(0, 1, 5)).shape
    (5, 2, 3, 3)
    """
    if is_scalar(t):                                       # one fraction: no array work
        if not 0.0 <= t <= 1.0:
            raise ValueError(f"t must be in [0, 1], got {t}")
    else:
        t = real_array(t, "t")[0]
        bad = ~((t >= 0) & (t <= 1))
        if bad.any():
            raise ValueError(f"t must be in [0, 1], got {t[bad].flat[0]} "
                             f"({int(bad.sum())} of {t.size} outside)")
    R0, R1 = _endpoint(R0, "R0"), _endpoint(R1, "R1")
    try:
        S = np.broadcast_shapes(R0.shape[:-2], R1.shape[:-2])
    except ValueError:
        raise ValueError(f"shapes do not broadcast together: R0 {R0.shape}, "
                         f"R1 {R1.shape}") from None
    if S == () and is_scalar(t):                           # one arc, one fraction: floats
        a, b = R0.ravel().tolist(), R1.ravel().tolist()
        w = _rotvec(_product(_transposed(a), b), SCALAR)
        step: Any = rotvec_entries(SCALAR, *(t * v for v in w))
        return np.array(_product(a, step)).reshape(3, 3)
    a, b = _entries(R0), _entries(R1)
    with np.errstate(over="ignore", under="ignore"):
        delta = matrix_to_rotvec(_stacked(_product(_transposed(a), b), S))   # S+(3,)
        t = np.asarray(t)
        step = rotvec_to_matrix(t.reshape(t.shape + (1,) * (len(S) + 1)) * delta)
        out = _stacked(_product(a, _entries(step)), t.shape + S)
    return out


def _entries(R: Any) -> list[Any]:
    """The nine entries R[..., i, j] (views), row-major."""
    return [R[..., i, j] for i in range(3) for j in range(3)]


def _transposed(r: Sequence[Real]) -> list[Real]:
    """The entries of R^T from those of R."""
    return [r[j * 3 + i] for i in range(3) for j in range(3)]


def _product(a: Sequence[Real], b: Sequence[Real]) -> list[Real]:
    """The entries of A B from those of A and B (row-major), the same sums in the same order
    for floats and arrays (a matrix product in BLAS may fuse or reorder them)."""
    return [a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
            for i in range(3) for j in range(3)]


def _stacked(entries: Sequence[Real], shape: tuple[int, ...]) -> Array:
    """Matrices S+(3, 3) from their nine entries (arrays broadcasting to S, or scalars)."""
    out = np.empty(shape + (3, 3))
    for k, e in enumerate(entries):
        out[..., k // 3, k % 3] = e
    return out


def _endpoint(R: ArrayLike, name: str) -> Array:
    """R checked as rotation matrices, as a float64 array; the error names the argument."""
    R = real_array(R, name)[0]
    try:
        apply_to_rotations(R, _nothing, DEFAULT_TOL)
    except NotARotationError as exc:
        raise type(exc)(f"{name}: {exc}") from None
    return R


def _nothing(r: Sequence[Real], m: Namespace) -> tuple[()]:
    return ()
