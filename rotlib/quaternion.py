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

import numpy as np

from ._backend import SCALAR, VECTOR, at_index, chunks, finite_scalars, is_scalar, real_array
from ._rodrigues import half_angle_tan, rotation_rows, sin_vers, vector_rows
from .so3 import DEFAULT_TOL, NotARotationError, apply_to_rotations


def _vectors(v, n, what):
    """A float64 array of shape S+(n,) from `v`; ValueError naming the problem."""
    a = real_array(v, what)[0]
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{what} must have shape ({n},) or (..., {n}), got {a.shape}")
    if not np.isfinite(a).all():
        bad = int((~np.isfinite(a)).sum())
        raise ValueError(f"{what} contains non-finite values ({bad} of {a.size} entries)")
    return a


def _single(v, n):
    """The n floats of a plain list/tuple/1-d array of length n (the fast path), else None."""
    if type(v) in (list, tuple) and len(v) == n and all(type(c) in (float, int) for c in v):
        return [float(c) for c in v] if finite_scalars(v, "entries") else None
    if type(v) is np.ndarray and v.shape == (n,) and v.dtype == np.float64:
        vals = v.tolist()
        return vals if math.isfinite(sum(map(abs, vals))) else None
    return None


# ---------------------------------------------------------------------------------------
# quaternion -> matrix


def _q_entries(w, x, y, z, s):
    """R(q) for q = (w, x, y, z) with s = 2 / |q|^2 (so q need not be unit)."""
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return (1.0 - (yy + zz), xy - wz, xz + wy,
            xy + wz, 1.0 - (xx + zz), yz - wx,
            xz - wy, yz + wx, 1.0 - (xx + yy))


def quaternion_to_matrix(q):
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
        w, x, y, z = one
        n2 = w * w + x * x + y * y + z * z
        if 1e-300 < n2 < 1e300:                            # else rescale (below), or zero
            return np.array(_q_entries(w, x, y, z, 2.0 / n2)).reshape(3, 3)
    q = _vectors(q, 4, "quaternion")
    S = q.shape[:-1]
    flat = q.reshape(-1, 4)
    out = np.empty((flat.shape[0], 9))
    for part in chunks(flat.shape[0]):
        rows = vector_rows(flat[part])                   # c: (4, n), contiguous rows
        if rows is None:                                 # an empty batch
            continue
        ws, c, n2 = rows
        if not (n2.min() > 1e-300 and n2.max() < 1e300):   # zero, or squares out of range
            c = _rescaled(c, S, part.start)
            n2 = np.einsum("ij,ij->j", c, c)
        b = np.divide(2.0, n2, out=n2)                   # R = c I + a [v]x + b v v^T with
        a = np.multiply(c[0], b, out=ws[17])             # a = 2w/|q|², b = 2/|q|²,
        cc = np.multiply(a, c[0], out=ws[18])            # c = 2w²/|q|² - 1
        cc -= 1.0
        rotation_rows(c[1], c[2], c[3], a, b, cc, out[part], ws)
    return out.reshape(S + (3, 3))


def _rescaled(c, S, start):
    """Quaternions (4, n) divided by their largest component; ValueError for a zero one."""
    scale = np.abs(c).max(axis=0)
    if not scale.min() > 0:
        where = at_index(S, start + int(np.argmin(scale)))
        raise ValueError(f"quaternion must be non-zero{where}: the zero quaternion is no "
                         "rotation")
    return c / scale


# ---------------------------------------------------------------------------------------
# matrix -> quaternion


def shepperd_row(r, m):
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

    def pick(qw, qx, qy, qz):                          # the chosen row's entry
        return m.where(use_w, qw, m.where(use_x, qx, m.where(use_y, qy, qz)))

    return pick(dw, a, b, c), pick(a, dx, d, e), pick(b, d, dy, f), pick(c, e, f, dz)


def _shepperd(r, m):
    """Unit q = (w, x, y, z) of the rotation with entries r, w >= 0."""
    w, x, y, z = shepperd_row(r, m)
    # the sign that makes w >= 0, and at w = 0 the first non-zero of x, y, z positive
    lead = m.where(w != 0, w, m.where(x != 0, x, m.where(y != 0, y, z)))
    inv = m.where(lead < 0, -1.0, 1.0) / m.sqrt(w * w + x * x + y * y + z * z)
    return w * inv, x * inv, y * inv, z * inv


def matrix_to_quaternion(R, tol=DEFAULT_TOL):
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
    values, shape = apply_to_rotations(R, _shepperd, tol)
    return np.array(values) + 0.0 if shape is None else values + 0.0


# ---------------------------------------------------------------------------------------
# Hamilton product


def _hamilton(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def quaternion_multiply(p, q):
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


def _checked_product(out):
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


def skew(w):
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


def _half_sinc(m, x, y, z):
    """(cos θ/2, sin(θ/2)/θ) of w = (x, y, z), θ = |w|; sin(θ/2)/θ keeps its digits for
    every θ > 0 (no cancellation) and is 1/2 at θ = 0."""
    theta = m.sqrt(x * x + y * y + z * z)
    if not m.extent(theta)[1] < 1e150:                    # squares overflowed: the long way
        theta = m.hypot(m.hypot(x, y), z)
    half = 0.5 * theta
    return m.cos(half), m.where(theta > 0, m.sin(half) / m.where(theta > 0, theta, 1.0), 0.5)


def rotvec_to_matrix(w):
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
        x, y, z = one
        c, r = _half_sinc(SCALAR, x, y, z)
        return np.array(_q_entries(c, r * x, r * y, r * z, 2.0)).reshape(3, 3)
    w = _vectors(w, 3, "rotation vector")
    S = w.shape[:-1]
    flat = w.reshape(-1, 3)
    out = np.empty((flat.shape[0], 9))
    with np.errstate(over="ignore"):                      # huge vectors: recomputed by hypot
        for part in chunks(flat.shape[0]):
            rows = vector_rows(flat[part])                # n2 = θ²
            if rows is None:                              # an empty batch
                continue
            ws, K, n2 = rows
            theta = np.sqrt(n2, out=ws[16])
            if not theta.max() < 1e150:                   # squares overflowed: the long way
                theta = np.hypot(np.hypot(K[0], K[1]), K[2])
                n2 = theta * theta
            s, v, c = sin_vers(theta, ws[9:12], half_angle_tan(theta, ws[9]))
            if theta.min() > 0:                           # R = c I + (s/θ) [w]x + (v/θ²) w w^T
                s /= theta
                v /= n2
            else:                                         # the limits at θ = 0: 1 and 1/2
                zero = theta == 0
                np.divide(s, theta, out=s, where=~zero)
                np.divide(v, n2, out=v, where=~zero)
                s[zero], v[zero] = 1.0, 0.5
            rotation_rows(K[0], K[1], K[2], s, v, c, out[part], ws)
    return out.reshape(S + (3, 3))


def _rotvec(r, m):
    """θ k from the unit quaternion of r (w >= 0): θ = 2 atan2(|v|, w), accurate at 0 and π."""
    w, x, y, z = _shepperd(r, m)
    n = m.hypot(m.hypot(x, y), z)
    factor = m.where(n > 0, 2.0 * m.atan2(n, w) / m.where(n > 0, n, 1.0), 2.0)
    return factor * x, factor * y, factor * z


def matrix_to_rotvec(R, tol=DEFAULT_TOL):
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
    values, shape = apply_to_rotations(R, _rotvec, tol)
    return np.array(values) + 0.0 if shape is None else values + 0.0


# ---------------------------------------------------------------------------------------
# interpolation


def slerp(R0, R1, t):
    """Spherical linear interpolation from R0 (t = 0) to R1 (t = 1), along the shorter arc.

    R(t) = R0 exp(t log(R0^T R1)): constant angular speed about one fixed axis, the rotation
    analogue of a straight line (what scipy's ``Slerp`` computes).

    Parameters
    ----------
    R0, R1 : array_like, shape S+(3, 3)
        Rotation matrices; checked.
    t : float or array_like, shape T
        Fractions in [0, 1]; broadcast against S.

    Returns
    -------
    ndarray, shape broadcast(S, T)+(3, 3)

    Raises
    ------
    NotARotationError
        If R0 or R1 is not a rotation matrix.
    ValueError
        If a t is outside [0, 1] or not finite.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.allclose(rl.slerp(np.eye(3), rl.rotz(1.0), 0.25), rl.rotz(0.25))
    True
    >>> rl.slerp(np.eye(3), rl.rotz(1.0), [0, 0.5, 1]).shape
    (3, 3, 3)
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
        t = t[..., None]
    R0, R1 = _endpoint(R0, "R0"), _endpoint(R1, "R1")
    if R0.shape == R1.shape == (3, 3):                     # one arc: no second check
        delta = np.array(_rotvec((R0.T @ R1).ravel().tolist(), SCALAR))
        return R0 @ rotvec_to_matrix(t * delta)
    try:
        np.broadcast_shapes(R0.shape[:-2], R1.shape[:-2], np.shape(t)[:-1])
    except ValueError:
        raise ValueError(f"shapes do not broadcast together: R0 {R0.shape}, R1 {R1.shape}, "
                         f"t {np.shape(t)[:-1]}") from None
    delta = matrix_to_rotvec(np.swapaxes(R0, -1, -2) @ R1)
    return R0 @ rotvec_to_matrix(t * delta)


def _endpoint(R, name):
    """R checked as rotation matrices, as a float64 array; the error names the argument."""
    R = real_array(R, name)[0]
    try:
        apply_to_rotations(R, _nothing, DEFAULT_TOL)
    except NotARotationError as exc:
        raise type(exc)(f"{name}: {exc}") from None
    return R


def _nothing(r, m):
    return ()
