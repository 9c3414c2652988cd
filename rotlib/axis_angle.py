"""Axis-angle: R_{k,θ}, the rotation by θ about the unit axis k.

Forward (the text's matrix, i.e. Rodrigues' formula R = I + s_θ K + v_θ K², K = [k]_x) with
v_θ = 1 - c_θ computed as 2 sin²(θ/2), which keeps its digits for small θ: one formula for a
single call and a batch, :func:`rotlib._rodrigues.axis_angle_entries`.

Inverse, accurate everywhere: the text's θ = acos((tr R - 1)/2) loses half its digits near
θ = 0 and π, and k = (r32 - r23, r13 - r31, r21 - r12) / (2 s_θ) divides 0 by 0 at θ = π.
Instead we take the unit quaternion (w, x, y, z) = (c_{θ/2}, s_{θ/2} k) from the row of the
symmetric 4x4 matrix 4 q q^T (built from sums and differences of r_ij) with the largest
diagonal (Shepperd's method), then θ = 2 atan2(|(x, y, z)|, |w|).
"""
import math
import sys
from typing import Any

import numpy as np

from ._backend import (SCALAR, SCALAR_TYPES, angles, at_index, check_degrees, finite_scalars,
                       is_scalar, real_array)
from ._rodrigues import axis_angle_entries, batch
from .so3 import DEFAULT_TOL, apply_to_rotations
from .quaternion import shepperd_row
from ._typing import Array, ArrayLike, Namespace, Real

_DEFAULT_AXIS = (0.0, 0.0, 1.0)   # θ = 0: the axis is undefined; this is the convention
_UPSCALE = 2.0 ** 600             # exact rescaling of vectors whose squares are subnormal


def _axis_components(k: Any) -> Any:
    """Check an axis (or a stack of them); not yet normalised.

    A tuple of three Python floats for a single axis, a float64 array S+(3,) for a stack.
    Raises InputTypeError (see :func:`rotlib._backend.real_array`) for non-real axes and
    ValueError for non-finite or wrongly shaped axes (zero axes: see :func:`axis_angle_to_matrix`).
    """
    if type(k) in (list, tuple) and len(k) == 3 and all(type(c) in SCALAR_TYPES for c in k):
        finite = finite_scalars(k, "axis")                   # one axis: no array needed
        x, y, z = (float(c) for c in k) if finite else k
    else:
        k = real_array(k, "axis")[0]
        if k.ndim == 0 or k.shape[-1] != 3:
            raise ValueError(f"axis must have shape (3,) or (..., 3), got {k.shape}")
        if k.shape == (3,):
            x, y, z = k.tolist()
            finite = finite_scalars((x, y, z), "axis")
        elif not np.isfinite(k).all():
            bad = ~np.isfinite(k).all(axis=-1)
            raise ValueError(f"axis contains non-finite values"
                             f"{at_index(bad.shape, int(np.argmax(bad)))} "
                             f"({int(bad.sum())} of {bad.size} axes)")
        else:
            return k
    if not finite:
        raise ValueError("axis contains non-finite values")
    return x, y, z


def axis_angle_to_matrix(k: ArrayLike, theta: ArrayLike, degrees: bool = False) -> Array:
    """R_{k,θ}: rotation by ``theta`` about the axis ``k``.

    Parameters
    ----------
    k : array_like, shape S+(3,)
        Any non-zero axis; it is normalised.
    theta : float or array_like
        Angle; broadcasts with ``k``'s leading shape.
    degrees : bool
        ``theta`` is in degrees.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Raises
    ------
    ValueError
        For a zero, non-finite or wrongly shaped axis, or a non-finite angle.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.allclose(rl.axis_angle_to_matrix([0, 0, 2], 0.4), rl.rotz(0.4))
    True
    >>> np.allclose(rl.axis_angle_to_matrix([1, 1, 0], 0.4),
    ...             rl.axis_angle_to_matrix([-1, -1, 0], -0.4))   # R_{k,θ} = R_{-k,-θ}
    True
    """
    axis = _axis_components(k)
    check_degrees(degrees)
    if is_scalar(theta):               # only theta is converted: the axis is no angle
        if not finite_scalars((theta,), "angles"):
            raise ValueError(f"angle must be finite, got {theta}")
        theta = math.radians(theta) if degrees else theta
        if type(axis) is tuple:                        # one rotation: math floats only
            if not any(axis):
                raise ValueError(_ZERO_AXIS.format(where=""))
            return np.array(axis_angle_entries(SCALAR, axis[0], axis[1], axis[2], theta)).reshape(3, 3)
    else:
        theta = angles(theta, degrees=degrees)[2][0]   # checked, then converted
    if type(axis) is tuple:
        axis = np.array(axis)
    t = np.asarray(theta, dtype=float)
    shape = axis.shape[:-1]
    if t.shape != shape:                               # else no broadcasting needed
        try:
            shape = np.broadcast_shapes(shape, t.shape)
        except ValueError:
            raise ValueError(f"axis and angle shapes do not broadcast together: axes "
                             f"{axis.shape}, angles {t.shape}") from None
        axis, t = np.broadcast_to(axis, shape + (3,)), np.broadcast_to(t, shape)
    out = np.empty(shape + (3, 3))
    bad = batch("axis_angle", out.reshape(-1, 9), axis.reshape(-1, 3), t.reshape(-1))
    if bad >= 0:
        raise ValueError(_ZERO_AXIS.format(where=at_index(shape, bad)))
    return out


_ZERO_AXIS = "axis must be non-zero{where}: a zero vector defines no rotation axis"


def _axis_angle(r: Any, m: Namespace) -> tuple[Real, Real, Real, Real]:
    """(kx, ky, kz, θ) from the quaternion q = (w, x, y, z) = (c_{θ/2}, s_{θ/2} k) of R,
    taken (up to scale) from the best-conditioned row of 4 q q^T (:func:`shepperd_row`)."""
    w, x, y, z = shepperd_row(r, m)
    n2 = x * x + y * y + z * z                         # (s_{θ/2} times the row's scale)²
    f = 1.0
    if m.extent(n2)[0] < sys.float_info.min:          # θ < ~1e-150: the squares lost digits,
        f = m.where(n2 < sys.float_info.min, _UPSCALE, 1.0)   # so rescale exactly first
        x, y, z = x * f, y * f, z * f
        n2 = x * x + y * y + z * z
    n = m.sqrt(n2)
    theta = 2.0 * m.atan2(n / f, m.abs(w))
    zero = n == 0                                      # θ = 0: the axis is a convention
    scale = m.where(zero, 1.0, m.where(w < 0, -n, n))
    return (m.where(zero, _DEFAULT_AXIS[0], x / scale), m.where(zero, _DEFAULT_AXIS[1], y / scale),
            m.where(zero, _DEFAULT_AXIS[2], z / scale), theta)


def matrix_to_axis_angle(R: ArrayLike, degrees: bool = False, tol: float = DEFAULT_TOL
                         ) -> tuple[Array, Any]:
    """Axis and angle (k, θ) with R = R_{k,θ}.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices; checked (see :func:`rotlib.is_rotation`).
    degrees : bool
        Return θ in degrees.
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    k : ndarray, shape S+(3,)
        Unit axis; (0, 0, 1) where θ = 0.
    theta : float or ndarray, shape S
        In [0, π]. At θ = π both k and -k are valid; one is returned.

    Raises
    ------
    NotARotationError
        If R is not a rotation matrix (the message says why).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> k, theta = rl.matrix_to_axis_angle(rl.rotx(-0.5))
    >>> k, round(float(theta), 12)                 # -0.5 about x is 0.5 about -x
    (array([-1.,  0.,  0.]), 0.5)
    >>> rl.matrix_to_axis_angle(np.eye(3))
    (array([0., 0., 1.]), np.float64(0.0))
    """
    check_degrees(degrees)
    values, shape = apply_to_rotations(R, _axis_angle, tol)
    if shape is None:
        kx, ky, kz, theta = values
        return np.array((kx, ky, kz)), np.float64(math.degrees(theta) if degrees else theta)
    theta = values[..., 3]
    return values[..., :3], (np.rad2deg(theta) if degrees else theta)
