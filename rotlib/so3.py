"""SO(3) membership: checking that a matrix is a rotation, and projecting onto SO(3).

A rotation matrix has orthonormal columns (the text's constraints
:math:`\\sum_i r_{ij}^2 = 1` and :math:`r_{1i}r_{1j} + r_{2i}r_{2j} + r_{3i}r_{3j} = 0`,
i.e. :math:`R^T R = I`) and determinant +1 (a reflection has -1).
"""
import math

import numpy as np

from ._backend import CHUNK, SCALAR, VECTOR, InputTypeError, precision_hint, real_array

#: Default tolerance on ``max |R^T R - I|``: loose enough for matrices a notebook computes
#: (products carry ~1e-16 noise per entry), tight enough to reject rounded hand-typed ones.
DEFAULT_TOL = 1e-9


class NotARotationError(ValueError):
    """A matrix that should be a rotation is not: wrong shape, non-finite, not orthonormal,
    or a reflection. The message names the failing property and its size."""


class NotRealMatrixError(NotARotationError, InputTypeError):
    """A matrix whose entries are not real numbers (complex, bool, text, masked array):
    a :class:`NotARotationError` that is also a ``TypeError``."""


def _as_float_array(R):
    """``R`` as a float64 array and the dtype it came in (see :func:`rotlib._backend.real_array`).

    Raises
    ------
    NotARotationError
        When ``R`` is not real numbers (then also a TypeError) or exceeds float64.
    """
    try:
        return real_array(R, "entries")
    except InputTypeError as exc:
        raise NotRealMatrixError(f"not a rotation matrix: {exc}") from None
    except ValueError as exc:
        raise NotARotationError(f"not a rotation matrix: {exc}") from None


def _orthonormality(r, m):
    """Per sample: max |R^T R - I| and det R, from the nine row-major entries ``r``."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = r
    err = m.max(m.abs(r11 * r11 + r21 * r21 + r31 * r31 - 1.0),
                m.abs(r12 * r12 + r22 * r22 + r32 * r32 - 1.0),
                m.abs(r13 * r13 + r23 * r23 + r33 * r33 - 1.0),
                m.abs(r11 * r12 + r21 * r22 + r31 * r32),
                m.abs(r11 * r13 + r21 * r23 + r31 * r33),
                m.abs(r12 * r13 + r22 * r23 + r32 * r33))
    det = (r11 * (r22 * r33 - r23 * r32) - r12 * (r21 * r33 - r23 * r31)
           + r13 * (r21 * r32 - r22 * r31))
    return err, det


def apply_to_rotations(R, kernel, tol=DEFAULT_TOL):
    """Validate rotation matrices and evaluate ``kernel(entries, m)`` on them.

    The one path of every function that takes a rotation matrix.

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
        Candidate rotation matrix or matrices.
    kernel : callable
        ``kernel(r, m)`` with ``r`` the nine row-major entries (floats, or arrays over the
        batch) and ``m`` the matching namespace of :mod:`rotlib._backend`; returns a tuple
        of outputs.
    tol : float
        Largest accepted ``max |R^T R - I|``.

    Returns
    -------
    values : tuple of float, or ndarray of shape S+(n,)
        The kernel's n outputs: a tuple for a single matrix, stacked on the last axis for a
        batch.
    shape : tuple or None
        ``None`` for a single matrix, else the leading shape ``S``.

    Raises
    ------
    NotARotationError
        Naming the failing property, its size and (in a batch) the first offending index.
    """
    R, dtype = _as_float_array(R)
    if R.shape == (3, 3):
        r = R.ravel().tolist()
        err, det = _orthonormality(r, SCALAR)
        if not math.isfinite(err + det):         # NaN/inf entries, or huge ones (err = inf)
            bad = sum(not math.isfinite(x) for x in r)
            if bad:
                raise NotARotationError(f"not a rotation matrix: contains non-finite values "
                                        f"({bad} of 9 entries)")
        _raise_if_bad(err, det, tol, "", dtype)
        return kernel(r, SCALAR), None
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise NotARotationError(
            f"not a rotation matrix: expected shape (3, 3) or (..., 3, 3), got {R.shape}")
    S = R.shape[:-2]
    n = int(np.prod(S))
    out = None
    for start, r in _entry_chunks(R):
        if r.shape[1]:
            with np.errstate(over="ignore", invalid="ignore"):   # huge entries: err = inf
                err, det = _orthonormality(r, VECTOR)
            if not (err.max() <= tol and det.min() > 0):
                _raise_for_batch(r, err, det, tol, start, S, dtype)
        values = kernel(r, VECTOR)
        if out is None:
            out = np.empty((n, len(values)))
        for i, v in enumerate(values):
            out[start:start + CHUNK, i] = v
    return out.reshape(S + (out.shape[1],)), S


def _entry_chunks(R):
    """(start, r) per chunk of a stack S+(3, 3): r is the chunk's nine entries as contiguous
    rows (9, n), so that every pass over them stays in cache. At least one (maybe empty) chunk."""
    flat = R.reshape(-1, 9)
    for start in range(0, max(len(flat), 1), CHUNK):
        yield start, flat[start:start + CHUNK].T.copy()


def _raise_for_batch(r, err, det, tol, start, S, dtype):
    finite = np.isfinite(r).all(axis=0)
    if not finite.all():
        i = int(np.argmin(finite))
        raise NotARotationError("not a rotation matrix: contains non-finite values"
                                f"{_where(S, start + i)}")
    i = int(np.argmax(err)) if err.max() > tol else int(np.argmin(det))
    _raise_if_bad(float(err[i]), float(det[i]), tol, _where(S, start + i), dtype)


def _where(S, flat_index):
    if S == ():
        return ""
    return f" at index {tuple(int(i) for i in np.unravel_index(flat_index, S))}"


def _raise_if_bad(err, det, tol, where, dtype=None):
    if not err <= tol:
        raise NotARotationError(f"not a rotation matrix{where}: columns not orthonormal "
                                f"(max |R^T R - I| = {err:.2g}); tolerance is {tol:.2g}"
                                + precision_hint(dtype, err))
    if not det > 0:
        raise NotARotationError(f"not a rotation matrix{where}: determinant is {det:.6g} "
                                "(a reflection), expected +1")


def is_rotation(R, tol=DEFAULT_TOL):
    """Whether ``R`` is a rotation matrix: ``R^T R = I`` and ``det R = +1`` within ``tol``.

    Never raises: NaN, infinite or non-numeric input and wrong shapes answer False. So do
    inputs that the checked functions refuse: complex, boolean or text entries, integers
    beyond float64 (every sample False), and masked samples of a masked array (a sample with
    a masked entry is not known to be a rotation; the others are checked on their data).

    Parameters
    ----------
    R : array_like, shape S+(3, 3)
    tol : float
        Largest accepted ``max |R^T R - I|``.

    Returns
    -------
    bool or ndarray of bool, shape S

    Examples
    --------
    >>> import rotlib as rl
    >>> bool(rl.is_rotation(rl.rotz(0.3)))
    True
    >>> bool(rl.is_rotation([[1, 0, 0], [0, 1, 0], [0, 0, -1]]))  # a reflection
    False
    >>> rl.is_rotation([rl.rotx(1.0), 2 * rl.rotx(1.0)]).tolist()
    [True, False]
    """
    if type(R) is np.ndarray and R.shape == (3, 3) and R.dtype == np.float64:
        return _is_one_rotation(R, tol)                # the common case, in about 2 us
    masked = None
    if isinstance(R, np.ma.MaskedArray):
        masked, R = np.ma.getmaskarray(R), np.ma.getdata(R)
    try:
        R = real_array(R, "entries")[0]
    except ValueError:                                 # InputTypeError included
        return _all_false(R)
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        return False
    if R.shape == (3, 3) and masked is None:
        return _is_one_rotation(R, tol)
    ok = np.empty(R.shape[:-2], dtype=bool)
    flat_ok = ok.reshape(-1)
    with np.errstate(invalid="ignore", over="ignore"):
        for start, r in _entry_chunks(R):
            err, det = _orthonormality(r, VECTOR)
            flat_ok[start:start + CHUNK] = (err <= tol) & (det > 0)   # NaN compares False
    if masked is not None:
        ok &= ~masked.any(axis=(-2, -1))
    return bool(ok) if ok.ndim == 0 else ok


def _is_one_rotation(R, tol):
    err, det = _orthonormality(R.ravel().tolist(), SCALAR)
    return err <= tol and det > 0                      # NaN compares False


def _all_false(R):
    """False for every sample of what is shaped like a stack of 3x3 matrices, else False."""
    try:
        shape = np.shape(R)
    except ValueError:                                 # ragged nested lists
        return False
    if len(shape) < 2 or shape[-2:] != (3, 3) or len(shape) == 2:
        return False
    return np.zeros(shape[:-2], dtype=bool)


def nearest_rotation(M):
    """The rotation closest to ``M`` in the Frobenius norm (batched).

    With the SVD ``M = U S V^T``, the answer is ``U diag(1, 1, d) V^T`` with
    ``d = sign det(U V^T)``, so a reflection is never returned.

    Parameters
    ----------
    M : array_like, shape S+(3, 3)
        Any finite real matrices (noisy rotations, rounded hand-typed ones, ...).

    Returns
    -------
    ndarray, shape S+(3, 3)

    Raises
    ------
    ValueError
        For a wrong shape or non-finite entries; an ``InputTypeError`` (also a TypeError)
        for entries that are not real numbers (complex, bool, text, masked arrays).

    Examples
    --------
    >>> import numpy as np, rotlib as rl
    >>> M = np.round(rl.rotz(0.5), 2)            # rounded to two decimals
    >>> bool(rl.is_rotation(M)), bool(rl.is_rotation(rl.nearest_rotation(M)))
    (False, True)
    """
    M = real_array(M, "matrix")[0]
    if M.ndim < 2 or M.shape[-2:] != (3, 3):
        raise ValueError(f"expected shape (3, 3) or (..., 3, 3), got {M.shape}")
    if not np.isfinite(M).all():
        raise ValueError("matrix contains non-finite values")
    U, _, Vt = np.linalg.svd(M)
    d = np.where(np.linalg.det(U @ Vt) < 0, -1.0, 1.0)
    U[..., :, 2] *= d[..., None]
    return U @ Vt
