"""Rigid motions and homogeneous transformations (the text's sections 2.6 and 2.7).

A rigid motion is a pair (d, R): a translation d in R^3 and a rotation R in SO(3). A point
with coordinates p^1 in frame 1 has coordinates p^0 = R_1^0 p^1 + d_1^0 in frame 0. Written
with the homogeneous representation P = (p, 1) this is one matrix product, P^0 = H_1^0 P^1,

    H = [[R, d],
         [0, 1]],

and composition is the matrix product: H_2^0 = H_1^0 H_2^1. A free vector (a velocity, a
direction, the difference of two points) is V = (v, 0): the translation does not act on it.

The inverse of a homogeneous transformation is [[R^T, -R^T d], [0, 1]]: no general matrix
inverse is needed, and none is used. The basic transformations are the text's Rot_{x,α} (a
rotation, no translation) and Trans_{x,a} (a translation along x, no rotation), for x, y, z.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._backend import InputTypeError, at_index, real_array
from .basic import BASIC
from .composition import product_order
from .so3 import DEFAULT_TOL, NotARotationError, apply_to_rotations, is_rotation

Float = NDArray[np.float64]

#: the kinds of step of :func:`compose_homogeneous`
KINDS = ("rot", "trans")

BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])


class NotAHomogeneousTransformError(ValueError):
    """A matrix that should be a homogeneous transformation is not: wrong shape, non-finite,
    a bottom row other than [0, 0, 0, 1], or an upper-left block that is not a rotation. The
    message names the failing property and its size."""


class NotRealTransformError(NotAHomogeneousTransformError, InputTypeError):
    """A transformation whose entries are not real numbers (complex, bool, text, masked
    array): a :class:`NotAHomogeneousTransformError` that is also a ``TypeError``."""


def _no_outputs(r: Any, m: Any) -> tuple[()]:
    """A kernel for :func:`rotlib.so3.apply_to_rotations` that only validates."""
    return ()


def _check_rotations(R: ArrayLike, tol: float) -> None:
    """Raise :class:`NotARotationError` (rotlib's one rotation check) unless every R is one."""
    apply_to_rotations(R, _no_outputs, tol)


def _as_transforms(H: ArrayLike, tol: float = DEFAULT_TOL) -> Float:
    """``H`` as a float64 array S+(4, 4), checked to be homogeneous transformations.

    Raises
    ------
    NotAHomogeneousTransformError
        Naming the failing property, its size and (in a batch) the first offending index.
    """
    try:
        A: Float = real_array(H, "entries")[0]
    except InputTypeError as exc:
        raise NotRealTransformError(f"not a homogeneous transform: {exc}") from None
    except ValueError as exc:
        raise NotAHomogeneousTransformError(f"not a homogeneous transform: {exc}") from None
    if A.ndim < 2 or A.shape[-2:] != (4, 4):
        raise NotAHomogeneousTransformError(
            f"not a homogeneous transform: expected shape (4, 4) or (..., 4, 4), got {A.shape}")
    S = A.shape[:-2]
    flat = A.reshape(-1, 16)
    finite = np.isfinite(flat).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        bad = int((~np.isfinite(flat[i])).sum())
        raise NotAHomogeneousTransformError(
            f"not a homogeneous transform{at_index(S, i)}: contains non-finite values "
            f"({bad} of 16 entries)")
    off = np.abs(flat[:, 12:] - BOTTOM_ROW).max(axis=1, initial=0.0)
    if not off.max(initial=0.0) <= tol:
        i = int(np.argmax(off))
        raise NotAHomogeneousTransformError(
            f"not a homogeneous transform{at_index(S, i)}: bottom row is not [0, 0, 0, 1] "
            f"(max deviation {off[i]:.2g}); tolerance is {tol:.2g}")
    try:
        _check_rotations(A[..., :3, :3], tol)
    except NotARotationError as exc:
        raise NotAHomogeneousTransformError(
            f"not a homogeneous transform: its upper-left 3x3 block is {exc}") from None
    return A


def _as_vectors(v: ArrayLike, what: str) -> Float:
    """``v`` as a float64 array S+(3,), finite; ValueError naming ``what`` otherwise."""
    a: Float = real_array(v, what)[0]
    if a.ndim < 1 or a.shape[-1] != 3:
        raise ValueError(f"{what} must have shape (3,) or (..., 3), got {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        raise ValueError(f"{what} must be finite ({int(bad.sum())} non-finite of {a.size})")
    return a


def _apply(R: Float, v: Float) -> Float:
    """R v for stacks of matrices S+(3, 3) and vectors S'+(3,), broadcast together."""
    out: Float = np.einsum("...ij,...j->...i", R, v)
    return out


def _assemble(R: Float, d: Float) -> Float:
    """[[R, d], [0, 1]] from R S+(3, 3) and d S'+(3,), broadcast together."""
    S = np.broadcast_shapes(R.shape[:-2], d.shape[:-1])
    H = np.zeros(S + (4, 4))
    H[..., :3, :3] = R
    H[..., :3, 3] = d
    H[..., 3, 3] = 1.0
    return H


def homogeneous(R: ArrayLike, d: ArrayLike) -> Float:
    """The homogeneous transformation H = [[R, d], [0, 1]] of the rigid motion (d, R).

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Rotation matrices (checked as everywhere in rotlib).
    d : array_like, shape S'+(3,)
        Translations; S and S' broadcast.

    Returns
    -------
    ndarray, shape broadcast(S, S')+(4, 4)

    Raises
    ------
    NotARotationError
        If R is not a rotation matrix (the message names the property and its size).
    ValueError
        If d is not finite 3-vectors, or the shapes do not broadcast.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> H = rl.homogeneous(rl.rotz(90, degrees=True), [1.0, 2.0, 3.0])
    >>> np.round(H, 12)
    array([[ 0., -1.,  0.,  1.],
           [ 1.,  0.,  0.,  2.],
           [ 0.,  0.,  1.,  3.],
           [ 0.,  0.,  0.,  1.]])
    >>> rl.homogeneous(rl.rotx([0.1, 0.2]), [0.0, 0.0, 1.0]).shape
    (2, 4, 4)
    """
    _check_rotations(R, DEFAULT_TOL)
    rotations: Float = real_array(R, "rotation entries")[0]
    translations = _as_vectors(d, "translation d")
    try:
        return _assemble(rotations, translations)
    except ValueError:
        raise ValueError(f"shapes do not broadcast: R {rotations.shape}, "
                         f"d {translations.shape}") from None


def homogeneous_parts(H: ArrayLike) -> tuple[Float, Float]:
    """The rotation R and the translation d of H = [[R, d], [0, 1]].

    Parameters
    ----------
    H : array_like, shape S+(4, 4)

    Returns
    -------
    R : ndarray, shape S+(3, 3)
    d : ndarray, shape S+(3,)

    Raises
    ------
    NotAHomogeneousTransformError
        If H is not a homogeneous transformation.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> R, d = rl.homogeneous_parts(rl.homogeneous_translation("y", 2.5))
    >>> R.tolist(), d.tolist()
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 2.5, 0.0])
    """
    A = _as_transforms(H)
    return A[..., :3, :3].copy(), A[..., :3, 3].copy()


def is_homogeneous(H: ArrayLike, tol: float = DEFAULT_TOL) -> bool | NDArray[np.bool_]:
    """Whether H is a homogeneous transformation: bottom row [0, 0, 0, 1] and upper-left block
    a rotation, within ``tol``, and a finite translation.

    Never raises: NaN, infinite or non-numeric entries and wrong shapes answer False.

    Parameters
    ----------
    H : array_like, shape S+(4, 4)
    tol : float
        Largest accepted deviation of the bottom row, and of ``R^T R`` from I.

    Returns
    -------
    bool or ndarray of bool, shape S

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> bool(rl.is_homogeneous(rl.homogeneous_rotation("z", 0.3)))
    True
    >>> bool(rl.is_homogeneous(np.diag([1.0, 1.0, 1.0, 2.0])))   # bottom row [0, 0, 0, 2]
    False
    >>> rl.is_homogeneous([np.eye(4), np.full((4, 4), np.nan)]).tolist()
    [True, False]
    """
    try:
        A: Float = real_array(H, "entries")[0]
    except ValueError:                          # InputTypeError included
        return _all_false(H)
    if A.ndim < 2 or A.shape[-2:] != (4, 4):
        return False
    with np.errstate(invalid="ignore"):
        bottom = (np.abs(A[..., 3, :] - BOTTOM_ROW) <= tol).all(axis=-1)   # NaN compares False
        finite = np.isfinite(A[..., :3, 3]).all(axis=-1)
    ok = bottom & finite & is_rotation(A[..., :3, :3], tol)
    return bool(ok) if np.ndim(ok) == 0 else np.asarray(ok)


def _all_false(H: Any) -> bool | NDArray[np.bool_]:
    """False for every sample of what is shaped like a stack of 4x4 matrices, else False."""
    try:
        shape = np.shape(H)
    except ValueError:                          # ragged nested lists
        return False
    if len(shape) <= 2 or shape[-2:] != (4, 4):
        return False
    return np.zeros(shape[:-2], dtype=bool)


def inverse_homogeneous(H: ArrayLike) -> Float:
    """The inverse [[R^T, -R^T d], [0, 1]] of H = [[R, d], [0, 1]].

    Computed from the parts, never by a general matrix inverse: exact in structure (the
    result is again a homogeneous transformation) and cheaper. The classic mistake,
    [[R^T, -d], [0, 1]], undoes the translation before the rotation: it is not the inverse.

    Parameters
    ----------
    H : array_like, shape S+(4, 4)

    Returns
    -------
    ndarray, shape S+(4, 4)

    Raises
    ------
    NotAHomogeneousTransformError
        If H is not a homogeneous transformation.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> H = rl.homogeneous(rl.rotz(0.7), [1.0, -2.0, 0.5])
    >>> np.allclose(rl.inverse_homogeneous(H) @ H, np.eye(4))
    True
    >>> rl.inverse_homogeneous(rl.homogeneous_translation("x", 3.0))[0, 3]
    np.float64(-3.0)
    """
    A = _as_transforms(H)
    Rt = np.swapaxes(A[..., :3, :3], -1, -2)
    return _assemble(Rt, -_apply(Rt, A[..., :3, 3]))


def _rotated(H: ArrayLike, x: ArrayLike, what: str) -> tuple[Float, Float]:
    """(R x, d) for transformations H and 3-vectors x, broadcast together, both checked."""
    A = _as_transforms(H)
    vectors = _as_vectors(x, what)
    try:
        return _apply(A[..., :3, :3], vectors), A[..., :3, 3]
    except ValueError:
        raise ValueError(f"shapes do not broadcast: H {A.shape}, {what} {vectors.shape}") from None


def transform_points(H: ArrayLike, p: ArrayLike) -> Float:
    """Coordinates R p + d of points: P' = H P with P = (p, 1).

    Parameters
    ----------
    H : array_like, shape S+(4, 4)
    p : array_like, shape S'+(3,)
        Points, in the coordinates of the frame H maps from; S and S' broadcast.

    Returns
    -------
    ndarray, shape broadcast(S, S')+(3,)

    Raises
    ------
    NotAHomogeneousTransformError
        If H is not a homogeneous transformation.
    ValueError
        If p is not finite 3-vectors, or the shapes do not broadcast.

    Examples
    --------
    A point at p^1 = (1, 0, 0) of frame 1, frame 1 turned 90° about z0 and moved to (0, 0, 2):

    >>> import numpy as np, rotlib as rl
    >>> H = rl.homogeneous(rl.rotz(90, degrees=True), [0.0, 0.0, 2.0])
    >>> np.round(rl.transform_points(H, [1.0, 0.0, 0.0]), 12)
    array([0., 1., 2.])
    """
    Rp, d = _rotated(H, p, "points p")
    return Rp + d


def transform_vectors(H: ArrayLike, v: ArrayLike) -> Float:
    """Coordinates R v of free vectors (directions, velocities, differences of points):
    V' = H V with V = (v, 0), so the translation does not act. Shapes and errors as
    :func:`transform_points`.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> H = rl.homogeneous(rl.rotz(90, degrees=True), [0.0, 0.0, 2.0])
    >>> np.round(rl.transform_vectors(H, [1.0, 0.0, 0.0]), 12)   # the translation is ignored
    array([0., 1., 0.])
    """
    return _rotated(H, v, "vectors v")[0]


def _check_axis(axis: object) -> str:
    if not isinstance(axis, str) or axis not in BASIC:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', got {axis!r}")
    return axis


def homogeneous_rotation(axis: str, theta: ArrayLike, degrees: bool = False) -> Float:
    """The text's basic transformation Rot_{axis,θ}: R_{axis,θ}, no translation.

    Parameters
    ----------
    axis : {"x", "y", "z"}
    theta : float or array_like, shape S
    degrees : bool
        ``theta`` is in degrees.

    Returns
    -------
    ndarray, shape S+(4, 4)

    Raises
    ------
    ValueError
        For an unknown axis or a non-finite angle.

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> np.round(rl.homogeneous_rotation("x", 90, degrees=True), 12)
    array([[ 1.,  0.,  0.,  0.],
           [ 0.,  0., -1.,  0.],
           [ 0.,  1.,  0.,  0.],
           [ 0.,  0.,  0.,  1.]])
    """
    R = BASIC[_check_axis(axis)](theta, degrees=degrees)
    return _assemble(R, np.zeros(3))


def homogeneous_translation(axis: str, distance: ArrayLike) -> Float:
    """The text's basic transformation Trans_{axis,a}: a translation by ``distance`` along
    ``axis``, no rotation.

    Parameters
    ----------
    axis : {"x", "y", "z"}
    distance : float or array_like, shape S

    Returns
    -------
    ndarray, shape S+(4, 4)

    Raises
    ------
    ValueError
        For an unknown axis or a non-finite distance.

    Examples
    --------
    >>> import rotlib as rl
    >>> rl.homogeneous_translation("z", 2.0)[:, 3].tolist()
    [0.0, 0.0, 2.0, 1.0]
    >>> rl.homogeneous_translation("x", [1.0, 2.0, 3.0]).shape
    (3, 4, 4)
    """
    i = "xyz".index(_check_axis(axis))
    a = real_array(distance, "distance")[0]
    bad = ~np.isfinite(a)
    if bad.any():
        raise ValueError(f"distance must be finite ({int(bad.sum())} non-finite of {a.size})")
    d = np.zeros(a.shape + (3,))
    d[..., i] = a
    return _assemble(np.broadcast_to(np.eye(3), a.shape + (3, 3)), d)


def homogeneous_order(steps: Iterable[Any]) -> list[tuple[str, str, Any]]:
    """Validate ``(kind, axis, value, frame)`` steps; the factors in multiplication order.

    The rule of :func:`rotlib.compose`, and its validation: a ``"current"`` step is appended
    on the right, a ``"fixed"`` step on the left. Shared with the symbolic twin.

    Returns
    -------
    list of (kind, axis, value)

    Raises
    ------
    ValueError
        Naming the step (counted from 1) and what is wrong with it.
    """
    if isinstance(steps, (str, bytes)):
        raise ValueError("steps must be a sequence of (kind, axis, value, frame) tuples, "
                         "got a string")
    triples = []
    for n, step in enumerate(steps, start=1):
        try:
            kind, axis, value, frame = step
        except (TypeError, ValueError):
            raise ValueError(f"step {n}: expected (kind, axis, value, frame), "
                             f"got {step!r}") from None
        if kind not in KINDS:
            raise ValueError(f"step {n}: kind must be 'rot' or 'trans', got {kind!r}")
        triples.append((axis, (kind, value), frame))   # compose's steps, the kind kept along
    return [(kind, axis, value) for axis, (kind, value) in product_order(triples)]


def compose_homogeneous(steps: Iterable[Any], degrees: bool = False) -> Float:
    """The homogeneous transformation of a sequence of basic rotations and translations.

    Start from the identity; a step about or along the ``"current"`` frame post-multiplies,
    one about or along the ``"fixed"`` frame pre-multiplies (as :func:`rotlib.compose`).

    Parameters
    ----------
    steps : iterable of (kind, axis, value, frame)
        ``kind`` in ``{"rot", "trans"}`` (an angle or a distance), ``axis`` in
        ``{"x", "y", "z"}``, ``frame`` in ``{"current", "fixed"}``; values may be arrays,
        which broadcast.
    degrees : bool
        Angles are in degrees (distances are unaffected).

    Returns
    -------
    ndarray, shape S+(4, 4)

    Raises
    ------
    ValueError
        For an unknown kind, axis or frame, or a malformed step.

    Examples
    --------
    The text's H = Rot_{x,α} Trans_{x,b} Trans_{z,d} Rot_{z,θ}, all about current axes:

    >>> import numpy as np, rotlib as rl
    >>> H = rl.compose_homogeneous([("rot", "x", 0.3, "current"), ("trans", "x", 1.0, "current"),
    ...                             ("trans", "z", 2.0, "current"), ("rot", "z", 0.5, "current")])
    >>> np.allclose(H, rl.homogeneous_rotation("x", 0.3) @ rl.homogeneous_translation("x", 1.0)
    ...             @ rl.homogeneous_translation("z", 2.0) @ rl.homogeneous_rotation("z", 0.5))
    True

    Translating along x0 and then turning about z0 (fixed frame) is not the same motion as
    turning first: the order of a rotation and a translation matters.

    >>> a = rl.compose_homogeneous([("trans", "x", 1.0, "fixed"), ("rot", "z", 90, "fixed")], True)
    >>> b = rl.compose_homogeneous([("rot", "z", 90, "fixed"), ("trans", "x", 1.0, "fixed")], True)
    >>> np.round(a[:3, 3], 12), np.round(b[:3, 3], 12)
    (array([0., 1., 0.]), array([1., 0., 0.]))
    """
    H = np.eye(4)
    for kind, axis, value in homogeneous_order(steps):
        step = (homogeneous_rotation(axis, value, degrees) if kind == "rot"
                else homogeneous_translation(axis, value))
        H = H @ step
    return H
