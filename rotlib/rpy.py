"""Roll, pitch, yaw in the text's naming: R = R_{z,φ} R_{y,θ} R_{x,ψ}.

Yaw ψ about x0, then pitch θ about y0, then roll φ about z0, all about the fixed frame;
equivalently roll, pitch, yaw about the current z, y, x axes. Note: aerospace and ROS call
the rotation about x "roll" and about z "yaw"; this text does the opposite. scipy's
``Rotation.from_euler("ZYX", [φ, θ, ψ])`` is the same matrix.

Inverse, accurate everywhere: φ from the first column (c_φ c_θ, s_φ c_θ, -s_θ), then θ and ψ
from R_{z,-φ} R = R_{y,θ} R_{x,ψ}, whose second row is (0, c_ψ, -s_ψ) whatever θ is.
"""
from functools import partial
from typing import Sequence

from ._backend import check_branch, check_degrees, matrix_from_angles, to_output_angles
from .singularity import first_angle
from . import _compiled as compiled
from .so3 import DEFAULT_TOL, apply_to_rotations
from ._typing import Array, ArrayLike, Namespace, Real


#: the compiled loop of _rpy_entries (rotlib/_kernel.c), where built
_LOOP = (None if compiled.euler_rows is None
         else partial(compiled.euler_rows, 1))


def _rpy_entries(m: Namespace, f: Real, t: Real, p: Real) -> tuple[Real, ...]:
    cf, sf, ct, st, cp, sp = m.cos(f), m.sin(f), m.cos(t), m.sin(t), m.cos(p), m.sin(p)
    return (
        cf * ct, -sf * cp + cf * st * sp, sf * sp + cf * st * cp,
        sf * ct, cf * cp + sf * st * sp, -cf * sp + sf * st * cp,
        -st, ct * sp, ct * cp,
    )


def rpy_to_matrix(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike,
                  degrees: bool = False) -> Array:
    """R = R_{z,φ} R_{y,θ} R_{x,ψ}: roll φ (about z0), pitch θ (y0), yaw ψ (x0).

    Parameters
    ----------
    phi, theta, psi : float or array_like
        Roll, pitch, yaw in the text's naming; they broadcast to a shape S.
    degrees : bool
        Angles are in degrees.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> R = rl.rpy_to_matrix(0.1, 0.2, 0.3)
    >>> np.allclose(R, rl.rotz(0.1) @ rl.roty(0.2) @ rl.rotx(0.3))
    True
    """
    return matrix_from_angles(_rpy_entries, phi, theta, psi, degrees=degrees,
                              loop=_LOOP)


def _rpy(r: Sequence[Real], b: float, m: Namespace) -> tuple[Real, Real, Real]:
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = r
    h, c, s, phi = first_angle(r11, r21, b, m)             # (r11, r21) = c_θ (c_φ, s_φ)
    theta = m.atan2(-r31, b * h)
    psi = m.atan2(s * r13 - c * r23, c * r22 - s * r12)   # row 2 of R_{z,-φ} R
    return phi, theta, psi


def matrix_to_rpy(R: ArrayLike, branch: int = 1, degrees: bool = False,
                  tol: float = DEFAULT_TOL) -> Array:
    """Roll, pitch, yaw (φ, θ, ψ) with R = R_{z,φ} R_{y,θ} R_{x,ψ}.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices; checked (see :func:`rotlib.is_rotation`).
    branch : {1, -1}
        ``1``: θ in [-π/2, π/2]; ``-1``: cos θ <= 0.
    degrees : bool
        Return degrees.
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    ndarray, shape S+(3,)
        φ, θ, ψ in [-π, π]. Where hypot(r11, r21) <= 1e-15 (θ = ±π/2 to rounding), φ = 0.

    Raises
    ------
    NotARotationError
        If R is not a rotation matrix (the message says why).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.matrix_to_rpy(rl.rpy_to_matrix(0.1, 0.2, 0.3)), 12)
    array([0.1, 0.2, 0.3])
    >>> np.round(rl.matrix_to_rpy(rl.roty(np.pi / 2)), 8)     # singular: phi = 0
    array([0.        , 1.57079633, 0.        ])
    """
    b = check_branch(branch)
    check_degrees(degrees)
    angles_, shape = apply_to_rotations(R, lambda r, m: _rpy(r, b, m), tol)
    return to_output_angles(angles_, shape, degrees)
