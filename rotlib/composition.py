"""Composition of rotations about the current frame and about the fixed frame.

The text's rule: a rotation about the **current** frame post-multiplies,
R_2^0 = R_1^0 R_2^1; a rotation about the **fixed** frame pre-multiplies, R_2^0 = R R_1^0.
"""
from collections import deque
from typing import Any, Iterable

import numpy as np

from ._backend import check_degrees
from .basic import BASIC
from ._typing import Array

FRAMES = ("current", "fixed")


def parse_steps(steps: Iterable[Any]) -> list[tuple[str, Any, str]]:
    """Validate a sequence of ``(axis, angle, frame)`` steps; return it as a list.

    Shared by the numeric and the symbolic ``compose`` so both reject the same input.

    Raises
    ------
    ValueError
        Naming the step (counted from 1) and what is wrong with it.
    """
    if isinstance(steps, (str, bytes)):
        raise ValueError("steps must be a sequence of (axis, angle, frame) tuples, got a string")
    out = []
    for n, step in enumerate(steps, start=1):
        try:
            axis, angle, frame = step
        except (TypeError, ValueError):
            raise ValueError(f"step {n}: expected (axis, angle, frame), got {step!r}") from None
        if axis not in BASIC:
            raise ValueError(f"step {n}: axis must be one of 'x', 'y', 'z', got {axis!r}")
        if frame not in FRAMES:
            raise ValueError(f"step {n}: frame must be 'current' or 'fixed', got {frame!r}")
        out.append((axis, angle, frame))
    return out


def product_order(steps: Iterable[Any]) -> list[tuple[str, Any]]:
    """The factors of a step sequence in the order they are multiplied.

    A current-frame step is appended on the right, a fixed-frame step on the left: the
    text's five-step example ``[x θ current, z φ current, z α fixed, y β current, x δ fixed]``
    gives ``[(x, δ), (z, α), (x, θ), (z, φ), (y, β)]``, i.e. R_{x,δ} R_{z,α} R_{x,θ} R_{z,φ} R_{y,β}.

    Returns
    -------
    list of (axis, angle)
    """
    factors: deque[tuple[str, Any]] = deque()
    for axis, angle, frame in parse_steps(steps):
        if frame == "current":
            factors.append((axis, angle))
        else:
            factors.appendleft((axis, angle))
    return list(factors)


def compose(steps: Iterable[Any], degrees: bool = False) -> Array:
    """The rotation produced by a sequence of basic rotations.

    Start from the identity; a step about the ``"current"`` frame post-multiplies, a step
    about the ``"fixed"`` frame pre-multiplies.

    Parameters
    ----------
    steps : iterable of (axis, angle, frame)
        ``axis`` in ``{"x", "y", "z"}``, ``frame`` in ``{"current", "fixed"}``; angles may be
        arrays, which broadcast.
    degrees : bool
        Angles are in degrees.

    Returns
    -------
    ndarray, shape S+(3, 3)

    Raises
    ------
    ValueError
        For an unknown axis or frame name or a malformed step.

    Examples
    --------
    The text's closing example, 90° about z0, then 30° about y0, then 60° about x0 (all fixed):

    >>> import numpy as np, rotlib as rl
    >>> R = rl.compose([("z", 90, "fixed"), ("y", 30, "fixed"), ("x", 60, "fixed")],
    ...                degrees=True)
    >>> np.allclose(R, rl.rotx(60, True) @ rl.roty(30, True) @ rl.rotz(90, True))
    True
    """
    check_degrees(degrees)
    R = np.eye(3)
    for axis, angle in product_order(steps):
        R = R @ BASIC[axis](angle, degrees=degrees)
    return R
