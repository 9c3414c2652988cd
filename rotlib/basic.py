"""The basic rotations R_{x,θ}, R_{y,θ}, R_{z,θ} (active: they rotate vectors, as in the text).

SymPy's ``rot_axis1/2/3`` are the transposes of these; ``rot_ccw_axis1/2/3`` equal them.
"""
from typing import Callable

from ._backend import matrix_from_angles
from ._typing import Array, ArrayLike, Namespace, Real


def _x(m: Namespace, t: Real) -> tuple[Real, ...]:
    c, s = m.cos(t), m.sin(t)
    return (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)


def _y(m: Namespace, t: Real) -> tuple[Real, ...]:
    c, s = m.cos(t), m.sin(t)
    return (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)


def _z(m: Namespace, t: Real) -> tuple[Real, ...]:
    c, s = m.cos(t), m.sin(t)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


def rotx(theta: ArrayLike, degrees: bool = False) -> Array:
    """R_{x,θ}: rotation by ``theta`` about the x-axis.

    Parameters
    ----------
    theta : float or array_like, shape S
    degrees : bool
        ``theta`` is in degrees.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.rotx(90, degrees=True) @ [0, 1, 0], 12)   # y0 goes to z0
    array([0., 0., 1.])
    >>> rl.rotx([0.1, 0.2, 0.3]).shape
    (3, 3, 3)
    """
    return matrix_from_angles(_x, theta, degrees=degrees)


def roty(theta: ArrayLike, degrees: bool = False) -> Array:
    """R_{y,θ}: rotation by ``theta`` about the y-axis (see :func:`rotx`).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.roty(90, degrees=True) @ [0, 0, 1], 12)   # z0 goes to x0
    array([1., 0., 0.])
    """
    return matrix_from_angles(_y, theta, degrees=degrees)


def rotz(theta: ArrayLike, degrees: bool = False) -> Array:
    """R_{z,θ}: rotation by ``theta`` about the z-axis (see :func:`rotx`).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.rotz(90, degrees=True) @ [1, 0, 0], 12)   # x0 goes to y0
    array([0., 1., 0.])
    """
    return matrix_from_angles(_z, theta, degrees=degrees)


#: axis name -> function, the one place axis names are defined
BASIC: dict[str, Callable[..., Array]] = {"x": rotx, "y": roty, "z": rotz}
