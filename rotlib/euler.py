"""ZYZ Euler angles: R_ZYZ = R_{z,φ} R_{y,θ} R_{z,ψ} (rotations about the current axes).

Inverse, accurate everywhere: the text's formulas read θ from r33 alone (acos-like, poor near
θ = 0, π) and, at the singularity, switch to φ ± ψ. Instead, φ is taken from the third column,
R_{z,φ} is removed, and θ and ψ are read from R_{z,-φ} R = R_{y,θ} R_{z,ψ}, whose second row is
(s_ψ, c_ψ, 0) whatever θ is. With the text's Atan2(x, y) = arctan2(y, x):
θ = Atan2(r33, ±hypot(r13, r23)), φ = Atan2(±r13, ±r23).
"""

from functools import partial
from typing import Sequence

from ._backend import check_branch, check_degrees, matrix_from_angles, to_output_angles
from .singularity import first_angle
from . import _compiled as compiled
from .so3 import DEFAULT_TOL, apply_to_rotations
from ._typing import Array, ArrayLike, Namespace, Real


#: the compiled loop of _zyz_entries (rotlib/_kernel.c), where built
_LOOP = (None if compiled.euler_rows is None
         else partial(compiled.euler_rows, 0))


def _zyz_entries(m: Namespace, f: Real, t: Real, p: Real) -> tuple[Real, ...]:
    cf, sf, ct, st, cp, sp = m.cos(f), m.sin(f), m.cos(t), m.sin(t), m.cos(p), m.sin(p)
    return (
        cf * ct * cp - sf * sp, -cf * ct * sp - sf * cp, cf * st,
        sf * ct * cp + cf * sp, -sf * ct * sp + cf * cp, sf * st,
        -st * cp, st * sp, ct,
    )


def zyz_to_matrix(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike,
                  degrees: bool = False) -> Array:
    """R_ZYZ = R_{z,φ} R_{y,θ} R_{z,ψ}.

    Parameters
    ----------
    phi, theta, psi : float or array_like
        Euler angles; they broadcast to a shape S.
    degrees : bool
        Angles are in degrees.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> R = rl.zyz_to_matrix(0.1, 0.2, 0.3)
    >>> np.allclose(R, rl.rotz(0.1) @ rl.roty(0.2) @ rl.rotz(0.3))
    True
    """
    return matrix_from_angles(_zyz_entries, phi, theta, psi, degrees=degrees,
                              loop=_LOOP)


def _zyz(r: Sequence[Real], b: float, m: Namespace) -> tuple[Real, Real, Real]:
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = r
    h, c, s, phi = first_angle(r13, r23, b, m)             # (r13, r23) = s_θ (c_φ, s_φ)
    theta = m.atan2(b * h, r33)
    psi = m.atan2(c * r21 - s * r11, c * r22 - s * r12)   # row 2 of R_{z,-φ} R
    return phi, theta, psi


def matrix_to_zyz(R: ArrayLike, branch: int = 1, degrees: bool = False,
                  tol: float = DEFAULT_TOL) -> Array:
    """ZYZ Euler angles (φ, θ, ψ) with R = R_{z,φ} R_{y,θ} R_{z,ψ}.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrix or matrices; checked (see :func:`rotlib.is_rotation`).
    branch : {1, -1}
        ``1``: θ in [0, π]; ``-1``: θ in [-π, 0] (the text's second solution).
    degrees : bool
        Return degrees.
    tol : float
        Orthonormality tolerance of the input check.

    Returns
    -------
    ndarray, shape S+(3,)
        φ, θ, ψ in [-π, π]. Where hypot(r13, r23) <= 1e-15 (θ = 0 or π to rounding),
        φ = 0 and ψ carries the whole rotation about z.

    Raises
    ------
    NotARotationError
        If R is not a rotation matrix (the message says why).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.matrix_to_zyz(rl.zyz_to_matrix(0.1, 0.2, 0.3)), 12)
    array([0.1, 0.2, 0.3])
    >>> np.round(rl.matrix_to_zyz(rl.zyz_to_matrix(0.1, 0.2, 0.3), branch=-1), 6)
    array([-3.041593, -0.2     , -2.841593])
    >>> np.round(rl.matrix_to_zyz(rl.rotz(0.7)), 12)           # singular: phi = 0
    array([0. , 0. , 0.7])
    """
    b = check_branch(branch)
    check_degrees(degrees)
    angles_, shape = apply_to_rotations(R, lambda r, m: _zyz(r, b, m), tol)
    return to_output_angles(angles_, shape, degrees)
