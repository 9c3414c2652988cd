"""The one formula of every map into matrices from an axis: R = c I + a [k]_x + b k k^T.

Rodrigues' formula (the text's R_{k,θ} for a unit k: a = s_θ, b = v_θ = 1 - c_θ, c = c_θ),
the exponential of a rotation vector w (k = w / |w|, θ = |w|) and the matrix of a quaternion
(w, v) (k = v, a = 2w / |q|², b = 2 / |q|², c = 2w² / |q|² - 1) are this one formula with
different coefficients. Each map is written once below, as a function of its inputs and a
namespace ``m`` of :mod:`rotlib._backend`: the single call evaluates it with Python floats,
a batch with numpy, and the compiled loops of ``rotlib/_kernel.c`` (where built) repeat the
same operations in the same order, so all three give the same bits.

The angle enters through sin and cos of θ/2 (their argument reduction is exact for any
finite angle): s_θ = 2 s c, v_θ = 2 s² (no cancellation for small θ, where 1 - c_θ would
lose its digits) and c_θ = (c - s)(c + s) (accurate near θ = π/2, where 1 - v_θ is not). Vectors are divided by their largest component
before they are squared, so no finite input overflows or loses digits to underflow.
"""
from typing import Callable, Optional

import numpy as np

from ._backend import VECTOR, chunks
from ._typing import Array, Namespace, Real
from . import _compiled as compiled


def rotation_entries(x: Real, y: Real, z: Real, a: Real, b: Real, c: Real
                     ) -> tuple[Real, ...]:
    """The nine row-major entries of c I + a [k]_x + b k k^T, k = (x, y, z)."""
    bx, by, bz = b * x, b * y, b * z
    xy, xz, yz = bx * y, bx * z, by * z
    ax, ay, az = a * x, a * y, a * z
    return (bx * x + c, xy - az, xz + ay,
            xy + az, by * y + c, yz - ax,
            xz - ay, yz + ax, bz * z + c)


def half_angle_coefficients(m: Namespace, half: Real) -> tuple[Real, Real, Real]:
    """(s_θ, v_θ = 1 - c_θ, c_θ) from the half angle θ/2."""
    sh, ch = m.sin(half), m.cos(half)
    s2 = 2.0 * sh
    return s2 * ch, s2 * sh, (ch - sh) * (ch + sh)


def axis_angle_entries(m: Namespace, x: Real, y: Real, z: Real, theta: Real
                       ) -> tuple[Real, ...]:
    """R_{k,θ} for any non-zero axis k = (x, y, z)."""
    scale = m.max(m.abs(x), m.abs(y), m.abs(z))
    x, y, z = x / scale, y / scale, z / scale         # a subnormal scale has no reciprocal
    n = 1.0 / m.sqrt(x * x + y * y + z * z)
    a, b, c = half_angle_coefficients(m, 0.5 * theta)
    return rotation_entries(x * n, y * n, z * n, a, b, c)


def rotvec_entries(m: Namespace, x: Real, y: Real, z: Real) -> tuple[Real, ...]:
    """exp([w]_x) for any finite w = (x, y, z): the rotation by |w| about w / |w|."""
    scale = m.max(m.abs(x), m.abs(y), m.abs(z))
    scale = m.where(scale > 0.0, scale, 1.0)          # w = 0: the identity, below
    x, y, z = x / scale, y / scale, z / scale
    n = m.sqrt(x * x + y * y + z * z)                 # |w| = n scale, never overflowing
    n1 = 1.0 / m.where(n > 0.0, n, 1.0)
    a, b, c = half_angle_coefficients(m, n * (0.5 * scale))
    return rotation_entries(x * n1, y * n1, z * n1, a, b, c)


def quaternion_entries(m: Namespace, w: Real, x: Real, y: Real, z: Real
                       ) -> tuple[Real, ...]:
    """R(q) for any non-zero q = (w, x, y, z)."""
    scale = m.max(m.abs(w), m.abs(x), m.abs(y), m.abs(z))
    w, x, y, z = w / scale, x / scale, y / scale, z / scale
    b = 2.0 / (w * w + x * x + y * y + z * z)
    a = w * b
    return rotation_entries(x, y, z, a, b, a * w - 1.0)


def _zero_row(v: Array) -> int:
    """Index of the first all-zero row of v (n, m), or -1."""
    zero = ~v.any(axis=1)
    return int(np.argmax(zero)) if zero.any() else -1


def batch(kind: str, out: Array, *inputs: Array) -> int:
    """Evaluate the map ``kind`` ("axis_angle", "rotvec", "quaternion") of the rows of
    ``inputs`` ((n, 3) or (n, 4) vectors, then (n,) angles for axis-angle) into ``out``
    (n, 9), by the compiled loop where it was built, else by numpy chunk by chunk.

    Returns -1, or the index of the first zero axis or quaternion (``out`` is then partly
    written).
    """
    loop = getattr(compiled, kind + "_rows")
    if loop is not None:
        if all(a.flags.c_contiguous for a in inputs):
            return _bad(loop(*inputs, out))           # one call, the GIL released once
        for part in chunks(len(out)):                 # copies a chunk at a time
            bad = _bad(loop(*(np.ascontiguousarray(a[part]) for a in inputs), out[part]))
            if bad >= 0:
                return int(part.start) + bad
        return -1
    if kind != "rotvec":
        bad = _zero_row(inputs[0])
        if bad >= 0:
            return bad
    entries = _ENTRIES[kind]
    for part in chunks(len(out)):
        v = inputs[0][part]
        columns = [v[:, i] for i in range(v.shape[1])] + [a[part] for a in inputs[1:]]
        chunk = out[part]
        for i, e in enumerate(entries(VECTOR, *columns)):
            chunk[:, i] = e
    return -1


def _bad(result: Optional[int]) -> int:
    return -1 if result is None else result


_ENTRIES: dict[str, Callable[..., tuple[Real, ...]]] = {"axis_angle": axis_angle_entries, "rotvec": rotvec_entries,
            "quaternion": quaternion_entries}
