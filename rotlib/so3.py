"""SO(3) membership: checking that a matrix is a rotation, and projecting onto SO(3).

A rotation matrix has orthonormal columns (the text's constraints
:math:`\\sum_i r_{ij}^2 = 1` and :math:`r_{1i}r_{1j} + r_{2i}r_{2j} + r_{3i}r_{3j} = 0`,
i.e. :math:`R^T R = I`) and determinant +1 (a reflection has -1).
"""
import math
from typing import Any, Callable, Iterator, Optional, Sequence, cast

import numpy as np

from . import _compiled as compiled
from ._backend import (CHUNK, SCALAR, VECTOR, InputTypeError, at_index, check_tol, chunks,
                       precision_hint, real_array)
from ._typing import Array, ArrayLike, Bool, Mask, Namespace, Real

#: Default tolerance on ``max |R^T R - I|``: loose enough for matrices a notebook computes
#: (products carry ~1e-16 noise per entry), tight enough to reject rounded hand-typed ones.
DEFAULT_TOL = 1e-9


class NotARotationError(ValueError):
    """A matrix that should be a rotation is not: wrong shape, non-finite, not orthonormal,
    or a reflection. The message names the failing property and its size."""


class NotRealMatrixError(NotARotationError, InputTypeError):
    """A matrix whose entries are not real numbers (complex, bool, text, masked array):
    a :class:`NotARotationError` that is also a ``TypeError``."""


def _as_float_array(R: Any) -> tuple[Array, np.dtype[Any]]:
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


def _orthonormality(r: Any, m: Namespace) -> tuple[Real, Real]:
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


def _orthonormality_batch(r: Array) -> tuple[Array, Array]:
    """:func:`_orthonormality` of the matrices whose entries are the rows of r (9, n): one
    compiled loop where rotlib's C kernel was built (the same arithmetic, the same bits), so
    the check of a chunk releases the GIL once instead of ~40 times."""
    if compiled.orthonormality is None:
        return _orthonormality(r, VECTOR)
    err, det = np.empty(r.shape[1]), np.empty(r.shape[1])
    compiled.orthonormality(r, err, det)
    return err, det


def apply_to_rotations(R: ArrayLike, kernel: Callable[[Sequence[Real], Namespace], Sequence[Real]],
                       tol: float = DEFAULT_TOL, loop: Optional[Callable[..., int]] = None,
                       width: int = 0) -> tuple[Any, Optional[tuple[int, ...]]]:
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
    loop, width : callable, int
        Where rotlib's C kernel was built: its loop ``loop(r, tol, out)`` of the check and
        of the same ``kernel`` (same operations, same order, same bits) over the matrices
        ``r`` (n, 9) into ``out`` (n, width); it returns -1, or the index of a matrix that
        fails the check, whose error is then the one of the numpy path.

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
    InputTypeError, ValueError
        For a ``tol`` that is not a finite positive real number.
    """
    tol = check_tol(tol)
    R, dtype = _as_float_array(R)
    if R.shape == (3, 3):
        r: Any = R.ravel().tolist()                # Python floats: the fast scalar path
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
    if loop is not None and R.flags.c_contiguous:     # one compiled call, the GIL released once
        rows = np.empty(S + (width,))
        if loop(R.reshape(-1, 9), tol, rows.reshape(-1, width)) < 0:
            return rows, S
        del rows                                   # a bad matrix: the numpy path names it
    n = int(np.prod(S))
    out: Any = None                                # sized by the first chunk's values
    for part, r in _entry_chunks(R):
        if r.shape[1]:
            with np.errstate(over="ignore", invalid="ignore"):   # huge entries: err = inf
                err, det = _orthonormality_batch(r)
            if not (err.max() <= tol and det.min() > 0):
                _raise_for_batch(r, err, det, tol, part.start, S, dtype)
        values = kernel(r, VECTOR)
        if out is None:
            out = np.empty((n, len(values)))
        for i, v in enumerate(values):
            out[part, i] = v
    return out.reshape(S + (out.shape[1],)), S


def _entry_chunks(R: Array) -> Iterator[tuple[slice, Array]]:
    """(slice, r) per chunk of a stack S+(3, 3): r is the chunk's nine entries as contiguous
    rows (9, n), so that every pass over them stays in cache. At least one (maybe empty) chunk."""
    flat = R.reshape(-1, 9)
    for part in chunks(len(flat)):
        yield part, flat[part].T.copy()


def _raise_for_batch(r: Array, err: Array, det: Array, tol: float, start: int,
                     S: tuple[int, ...], dtype: Optional[np.dtype[Any]]) -> None:
    finite = np.isfinite(r).all(axis=0)
    if not finite.all():
        i = int(np.argmin(finite))
        raise NotARotationError("not a rotation matrix: contains non-finite values"
                                f"{at_index(S, start + i)}")
    overflowed = np.isnan(err) | np.isnan(det)   # finite entries whose products overflow
    if overflowed.any():
        i = int(np.argmax(overflowed))
    else:
        i = int(np.argmax(err)) if err.max() > tol else int(np.argmin(det))
    _raise_if_bad(float(err[i]), float(det[i]), tol, at_index(S, start + i), dtype)


def _distinct(err: float, tol: float) -> tuple[str, str]:
    """`err` and `tol` with two digits, or as many as it takes to tell them apart."""
    for digits in (2, 4, 8, 12, 17):
        shown, limit = f"{err:.{digits}g}", f"{tol:.{digits}g}"
        if shown != limit:
            break
    return shown, limit


def _raise_if_bad(err: float, det: float, tol: float, where: str,
                  dtype: Optional[np.dtype[Any]] = None) -> None:
    if not err <= tol:
        if not math.isfinite(err):   # finite entries whose products overflow
            raise NotARotationError(f"not a rotation matrix{where}: columns not orthonormal "
                                    "(R^T R overflows: entries far from unit size)")
        shown, limit = _distinct(err, tol)
        raise NotARotationError(f"not a rotation matrix{where}: columns not orthonormal "
                                f"(max |R^T R - I| = {shown}); tolerance is {limit}"
                                + precision_hint(dtype, err))
    if not det > 0:
        raise NotARotationError(f"not a rotation matrix{where}: determinant is {det:.6g} "
                                "(a reflection), expected +1")


def is_rotation(R: ArrayLike, tol: float = DEFAULT_TOL) -> Bool:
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
    tol = check_tol(tol)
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
        for part, r in _entry_chunks(R):
            err, det = _orthonormality_batch(r)
            flat_ok[part] = (err <= tol) & (det > 0)   # NaN compares False
    if masked is not None:
        ok &= ~masked.any(axis=(-2, -1))
    return bool(ok) if ok.ndim == 0 else ok


def _is_one_rotation(R: Array, tol: float) -> bool:
    err, det = _orthonormality(R.ravel().tolist(), SCALAR)
    return bool(err <= tol and det > 0)                # NaN compares False


def _all_false(R: ArrayLike) -> Bool:
    """False for every sample of what is shaped like a stack of 3x3 matrices, else False."""
    try:
        shape = np.shape(R)
    except ValueError:                                 # ragged nested lists
        return False
    if len(shape) < 2 or shape[-2:] != (3, 3) or len(shape) == 2:
        return False
    return np.zeros(shape[:-2], dtype=bool)


def nearest_rotation(M: ArrayLike) -> Array:
    """The rotation closest to ``M`` in the Frobenius norm (batched).

    With the SVD ``M = U S V^T``, the answer is ``U diag(1, 1, d) V^T`` with
    ``d = sign det(U V^T)`` (the special-orthogonal Procrustes answer), so a reflection is
    never returned. It is computed without an SVD: the answer maximises ``tr(R^T M)``, which
    for R = R(q) is the quadratic form ``q^T K q`` of a symmetric 4x4 matrix K built from
    sums and differences of the m_ij (Bar-Itzhack), so q is K's top eigenvector: its
    eigenvalue by Newton's method on the characteristic polynomial, from an upper bound,
    the vector from the adjugate of ``K - lambda I``. Matrices whose top eigenvalue is
    (nearly) double, where the answer is ill-conditioned or not unique (e.g. M = 0), go to
    the SVD, and so does a single matrix (one LAPACK call is quicker there).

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
    >>> np.allclose(rl.nearest_rotation(np.diag([3.0, 2.0, -1.0])), np.eye(3))  # det < 0
    True
    """
    M = real_array(M, "matrix")[0]
    if M.ndim < 2 or M.shape[-2:] != (3, 3):
        raise ValueError(f"expected shape (3, 3) or (..., 3, 3), got {M.shape}")
    if M.shape == (3, 3):                              # one matrix: LAPACK beats ~300 ufuncs
        if not math.isfinite(sum(map(abs, M.ravel().tolist()))) and not np.isfinite(M).all():
            raise ValueError("matrix contains non-finite values")
        return _nearest_one_by_svd(M)
    if not np.isfinite(M).all():
        raise ValueError("matrix contains non-finite values")
    if compiled.nearest_rows is not None:
        return _nearest_compiled(M)
    out = np.empty(M.shape)
    flat = out.reshape(-1, 9)
    with np.errstate(all="ignore"):                    # ill-conditioned samples: see below
        for part, r in _entry_chunks(M):
            if not r.shape[1]:                         # an empty batch
                continue
            R, hard = _nearest_by_quaternion(r)
            block = flat[part]
            block[...] = R.T
            if hard.any():
                block[hard] = _nearest_by_svd(r.T[hard].reshape(-1, 3, 3)).reshape(-1, 9)
    return out


def _nearest_compiled(M: Array) -> Array:
    """The batch of :func:`nearest_rotation` by the compiled loop of
    :func:`_nearest_by_quaternion` (the same operations, chunk by chunk as numpy's, so the
    same bits), its hard samples by the SVD."""
    out = np.empty(M.shape)
    flat = out.reshape(-1, 9)
    hard = np.empty(len(flat), dtype=np.uint8)
    rows = M.reshape(-1, 9)                            # a copy only if M is not contiguous
    assert compiled.nearest_rows is not None
    compiled.nearest_rows(rows if rows.flags.c_contiguous else np.ascontiguousarray(rows),
                          CHUNK, flat, hard)
    if hard.any():
        i = np.flatnonzero(hard)
        with np.errstate(all="ignore"):
            flat[i] = _nearest_by_svd(rows[i].reshape(-1, 3, 3)).reshape(-1, 9)
    return out


def _nearest_one_by_svd(M: Array) -> Array:
    """:func:`_nearest_by_svd` of one matrix, its determinant in Python floats."""
    U, _, Vt = np.linalg.svd(M)
    R: Array = U @ Vt
    if _orthonormality(R.ravel().tolist(), SCALAR)[1] < 0:    # U diag(1, 1, -1) V^T
        R -= 2.0 * np.outer(U[:, 2], Vt[2])
    return R


def _nearest_by_svd(M: Array) -> Array:
    U, _, Vt = np.linalg.svd(M)
    d = np.where(np.linalg.det(U @ Vt) < 0, -1.0, 1.0)
    U[..., :, 2] *= d[..., None]
    return cast(Array, U @ Vt)


def _nearest_by_quaternion(r: Array) -> tuple[Array, Mask]:
    """Nearest rotations to the matrices whose entries are the rows of ``r`` (9, n).

    Returns their entries (9, n) and a mask of the samples left to the SVD: those whose top
    eigenvalue of K is not well separated (relative gap below ~1e-3) or non-finite.
    """
    scale = np.abs(r).max(axis=0)                      # scale invariance: entries in [-1, 1]
    scale[scale == 0] = 1.0
    m11, m12, m13, m21, m22, m23, m31, m32, m33 = r / scale
    # K, with q^T K q = tr(R(q)^T M) for unit q (its diagonal is 4 q_i^2 - 1 for a rotation)
    k = [[m11 + m22 + m33, m32 - m23, m13 - m31, m21 - m12],
         [None, m11 - m22 - m33, m12 + m21, m13 + m31],
         [None, None, m22 - m11 - m33, m23 + m32],
         [None, None, None, m33 - m11 - m22]]
    for i in range(4):
        for j in range(i):
            k[i][j] = k[j][i]
    # det(K - l I) = l^4 + c2 l^2 + c1 l + c0 (K is traceless)
    frob2 = m11 * m11 + m12 * m12 + m13 * m13 + m21 * m21 + m22 * m22 + m23 * m23 \
        + m31 * m31 + m32 * m32 + m33 * m33
    c2 = -2.0 * frob2
    c1 = -8.0 * (m11 * (m22 * m33 - m23 * m32) - m12 * (m21 * m33 - m23 * m31)
                 + m13 * (m21 * m32 - m22 * m31))
    c0 = _det4(k)
    lam = np.sqrt(3.0 * frob2)                         # >= s1 + s2 + s3 >= the top eigenvalue
    for _ in range(60):                                # from above: monotone, then quadratic
        l2 = lam * lam
        dp = (4.0 * l2 + 2.0 * c2) * lam + c1          # = prod(lam - lj)
        step = ((l2 + c2) * l2 + c1 * lam + c0) / dp
        lam -= step
        if not np.abs(step).max() > 1e-15 * 3.0:       # entries scaled to |m| <= 1
            break
    a = [[k[i][j] - lam if i == j else k[i][j] for j in range(4)] for i in range(4)]
    adj = _adjugate(a)                                 # = -prod(l1 - lj) q q^T
    d0, d1, d2, d3 = (np.abs(adj[i][i]) for i in range(4))
    use0, use1, use2 = d0 >= np.maximum(np.maximum(d1, d2), d3), d1 >= np.maximum(d2, d3), d2 >= d3
    w, x, y, z = (np.where(use0, adj[0][i], np.where(use1, adj[1][i],
                                                        np.where(use2, adj[2][i], adj[3][i])))
                  for i in range(4))
    n2 = w * w + x * x + y * y + z * z
    # prod(l1 - lj) = p'(l1) bounds the smallest gap from below by prod / (4 l1)^2: the
    # eigenvector is accurate to ~1e-16 l1 / gap; below a relative gap of ~1e-2, the SVD
    hard = ~((np.abs(dp) > 0.1 * lam ** 3) & (np.abs(step) <= 1e-15 * 3.0))
    inv = 1.0 / np.sqrt(n2)
    w, x, y, z = w * inv, x * inv, y * inv, z * inv
    return np.array(_quaternion_entries(w, x, y, z)), hard


def _quaternion_entries(w: Real, x: Real, y: Real, z: Real) -> tuple[Real, ...]:
    """The nine row-major entries of the rotation of the unit quaternion (w, x, y, z)."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
            2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
            2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))


def _minors(a: Any) -> tuple[Any, Any]:
    """The 2x2 minors of the first two and of the last two rows of the 4x4 matrix ``a``
    (nested lists of entries), in the order of the Laplace expansion."""
    top = [a[0][i] * a[1][j] - a[1][i] * a[0][j] for i, j in _PAIRS]
    bottom = [a[2][i] * a[3][j] - a[3][i] * a[2][j] for i, j in _PAIRS]
    return top, bottom


_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def _det4(a: Any) -> Any:
    """Determinant of the 4x4 matrix ``a`` (Laplace expansion by the first two rows)."""
    (s0, s1, s2, s3, s4, s5), (c0, c1, c2, c3, c4, c5) = _minors(a)
    return s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0


def _adjugate(a: Any) -> list[list[Any]]:
    """Adjugate of the symmetric 4x4 matrix ``a`` (nested lists of entries), from its 2x2
    minors: the ten entries of its upper triangle, the lower one by symmetry."""
    (s0, s1, s2, s3, s4, s5), (c0, c1, c2, c3, c4, c5) = _minors(a)
    a00, a01, a02, a03 = a[0]
    a11, a12, a13 = a[1][1:]
    a22, a23 = a[2][2:]
    a33 = a[3][3]
    b00 = a11 * c5 - a12 * c4 + a13 * c3
    b01 = -a01 * c5 + a02 * c4 - a03 * c3
    b02 = a13 * s5 - a23 * s4 + a33 * s3
    b03 = -a12 * s5 + a22 * s4 - a23 * s3
    b11 = a00 * c5 - a02 * c2 + a03 * c1
    b12 = -a03 * s5 + a23 * s2 - a33 * s1
    b13 = a02 * s5 - a22 * s2 + a23 * s1
    b22 = a03 * s4 - a13 * s2 + a33 * s0
    b23 = -a02 * s4 + a12 * s2 - a23 * s0
    b33 = a02 * s3 - a12 * s1 + a22 * s0
    return [[b00, b01, b02, b03], [b01, b11, b12, b13], [b02, b12, b22, b23],
            [b03, b13, b23, b33]]
