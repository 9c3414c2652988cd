"""The batch kernel of every map into matrices from an axis: R = c I + a [k]_x + b k k^T.

Rodrigues' formula (the text's R_{k,θ} for a unit k: c = c_θ, a = s_θ, b = v_θ = 1 - c_θ), the
exponential of a rotation vector w (k = w, a = s_θ / θ, b = v_θ / θ²) and the matrix of a
quaternion (w, v) (k = v, a = 2w / |q|², b = 2 / |q|², c = 2w² / |q|² - 1) are this one
formula with different coefficients, so one kernel evaluates them all: a compiled loop
(``rotlib/_kernel.c``, optional) or 21 numpy passes over contiguous rows, each entry written
straight into the output; the coefficients are computed with numpy either way.

The angle enters through t = tan(θ/2) (numpy vectorises tan, not sin and cos, in float64):
with g = 2 / (1 + t²), s_θ = t g and v_θ = t² g, both without cancellation for small θ
(v_θ = 1 - c_θ would lose its digits) and finite at θ = π (tan(π/2) is 1.6e16 in floats).
"""
import math
import threading

import numpy as np

from ._backend import CHUNK
from ._compiled import COMPILED
from ._compiled import axis_angle_rows as compiled_axis_angle
from ._compiled import rotation_rows as _compiled

#: Cody-Waite split of 2π = C1 + C2 + C3 (from a 200-bit 2π): C1 has 8 significant bits and
#: C2 30, so j C1 and j C2 are exact for |j| <= 2^20 turns, and C3 carries the rest; j turns
#: then come off with an error of a few ulps of the reduced angle, not j ulp(2π)
_C1 = 6.28125
_C2 = 0.0019353071802470367
_C3 = -6.605598148970637e-13
#: beyond this many turns the angle is reduced by sin and cos themselves (exact reduction)
_MAX_TURNS = 1 << 20
#: scratch rows a chunk needs (:func:`workspace`)
ROWS = 20
_local = threading.local()


def workspace(n):
    """Scratch (ROWS, n) for one chunk, kept per thread and reused by every call.

    Fresh temporaries would be cheaper to write, but the allocator hands the memory of a
    call's temporaries back to the system when it ends (glibc trims the heap top), and the
    next call pays a page fault per 4 kB again: measured here 3-5x slower for batches of
    4,096-16,384 rotations. Chunks longer than :data:`rotlib._backend.CHUNK` (big batches,
    where numpy's allocations are huge-page mmaps anyway) get a fresh array.
    """
    if n > CHUNK:
        return np.empty((ROWS, n))
    ws = getattr(_local, "ws", None)
    if ws is None:
        ws = _local.ws = np.empty((ROWS, CHUNK))
    return ws[:, :n]


def vector_rows(chunk):
    """``(ws, V, n2)`` for a chunk (n, m) of vectors: this thread's scratch
    (:func:`workspace`), the vectors as contiguous rows ``V = ws[12:12+m]`` and their squared
    norms ``n2`` in the row after; None for an empty chunk."""
    n, m = chunk.shape
    if not n:
        return None
    ws = workspace(n)
    V = ws[12:12 + m]
    np.copyto(V, chunk.T)
    return ws, V, np.einsum("ij,ij->j", V, V, out=ws[12 + m])


def rotation_rows(x, y, z, a, b, c, out, W):
    """Write R = c I + a [k]_x + b k k^T into ``out`` (n, 9), k = (x, y, z) rows (n,).

    ``a``, ``b``, ``c`` are contiguous rows (n,); ``W`` is scratch (9, n) (rows 0-8 of a
    workspace). Evaluated by the compiled loop of ``rotlib/_kernel.c`` where it was built
    (one pass, the GIL released once), else by :func:`rotation_rows_numpy`: the same
    arithmetic in the same order, so the same bits either way.
    """
    if _compiled is not None:
        _compiled(x, y, z, a, b, c, out)
    else:
        rotation_rows_numpy(x, y, z, a, b, c, out, W)


def rotation_rows_numpy(x, y, z, a, b, c, out, W):
    """:func:`rotation_rows` in 21 numpy passes, each entry written straight into ``out``."""
    bx, by, bz = (np.multiply(b, v, out=W[i]) for i, v in enumerate((x, y, z)))
    for i, (bv, v) in enumerate(((bx, x), (by, y), (bz, z))):
        np.add(np.multiply(bv, v, out=W[3]), c, out=out[:, 4 * i])   # r_ii = c + b k_i²
    xy, xz, yz = np.multiply(bx, y, out=W[3]), np.multiply(bx, z, out=W[4]), np.multiply(by, z, out=W[5])
    ax, ay, az = (np.multiply(a, v, out=W[6 + i]) for i, v in enumerate((x, y, z)))
    np.subtract(xy, az, out=out[:, 1])
    np.add(xy, az, out=out[:, 3])
    np.add(xz, ay, out=out[:, 2])
    np.subtract(xz, ay, out=out[:, 6])
    np.subtract(yz, ax, out=out[:, 5])
    np.add(yz, ax, out=out[:, 7])


def half_angle_tan(theta, out):
    """t = tan(θ/2) of a row of angles into ``out``, θ first reduced to [-π, π] (the same
    rotation). None when some |θ| exceeds ~10^6 turns: the caller then uses sin and cos,
    whose argument reduction is exact."""
    low, high = theta.min(), theta.max()
    if -math.pi <= low and high <= math.pi:
        np.multiply(theta, 0.5, out=out)
    elif max(-low, high) <= _MAX_TURNS * 2.0 * math.pi:
        turns = np.rint(np.multiply(theta, 1.0 / (2.0 * math.pi), out=out), out=out)
        reduced = theta - turns * _C1
        reduced -= turns * _C2
        reduced -= turns * _C3
        np.multiply(reduced, 0.5, out=out)
    else:
        return None
    return np.tan(out, out=out)


def sin_vers(theta, W, t):
    """(s_θ, v_θ = 1 - c_θ, c_θ) of a row of angles, in rows 0-2 of the scratch ``W``, from
    ``t = tan(θ/2)`` already in ``W[0]`` (:func:`half_angle_tan`; None: from sin and cos)."""
    s, v, c = W[0], W[1], W[2]
    if t is None:                                       # huge angles: exact reduction
        np.sin(np.multiply(theta, 0.5, out=c), out=s)   # sin θ/2
        np.multiply(s, s, out=v)
        v *= 2.0                                        # v_θ = 2 sin²(θ/2)
        np.cos(np.multiply(theta, 0.5, out=c), out=c)
        s *= c
        s *= 2.0                                        # s_θ = 2 sin(θ/2) cos(θ/2)
    else:
        g = np.multiply(t, t, out=v)                    # t²
        np.add(g, 1.0, out=c)
        np.divide(2.0, c, out=c)                        # g = 2 / (1 + t²) = 1 + c_θ
        v *= c                                          # v_θ = t² g
        s *= c                                          # s_θ = t g
    np.subtract(1.0, v, out=c)
    return s, v, c
