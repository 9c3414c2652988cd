"""One formula, two evaluators: Python floats for a single rotation, numpy arrays for a batch.

Each conversion in rotlib is written once, as a function of scalar-like entries and a namespace
``m`` that supplies ``atan2, hypot, sqrt, cos, sin, where, abs``. For one rotation ``m`` is
:data:`SCALAR` (the ``math`` module: about a microsecond per call, no array overhead); for a
batch it is :data:`VECTOR` (numpy ufuncs over the whole batch at once, no Python loop).
"""
import math
from types import SimpleNamespace

import numpy as np

# extent(x): (smallest, largest) value, for range checks without temporary arrays
SCALAR = SimpleNamespace(
    atan2=math.atan2, hypot=math.hypot, sqrt=math.sqrt, cos=math.cos, sin=math.sin,
    abs=abs, max=max, extent=lambda x: (x, x), where=lambda cond, a, b: a if cond else b,
)
VECTOR = SimpleNamespace(
    atan2=np.arctan2, hypot=np.hypot, sqrt=np.sqrt, cos=np.cos, sin=np.sin,
    abs=np.abs, max=lambda *a: np.maximum.reduce(a), where=np.where,
    extent=lambda x: (x.min(), x.max()) if x.size else (1.0, 1.0),
)


#: the types that take the fast single-rotation path (exact types: a bool is not an angle)
SCALAR_TYPES = frozenset({float, int, np.float64})


def is_scalar(x):
    """True for a plain Python/numpy real scalar (the fast single-rotation path)."""
    return type(x) in SCALAR_TYPES


def angles(*values, degrees=False):
    """Validate angles; return ``(namespace, shape, values)``.

    ``shape`` is ``None`` when every value is a scalar, else the broadcast shape, and the
    values are then float64 arrays of that shape.

    Raises
    ------
    ValueError
        If an angle is not a finite real number, naming the first offender.
    """
    if all(type(v) in SCALAR_TYPES for v in values):
        if not math.isfinite(sum(values)):
            bad = next(v for v in values if not math.isfinite(v))
            raise ValueError(f"angle must be finite, got {bad}")
        if degrees:
            return SCALAR, None, [math.radians(v) for v in values]
        return SCALAR, None, values
    try:
        arrays = [np.asarray(v, dtype=float) for v in values]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"angles must be real numbers or arrays of them ({exc})") from None
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise ValueError(f"angle shapes do not broadcast together: {shapes}") from None
    for a in arrays:
        bad = ~np.isfinite(a)
        if bad.any():
            raise ValueError(f"angles must be finite, got {a[bad].flat[0]} "
                             f"({int(bad.sum())} non-finite of {a.size})")
    if degrees:
        arrays = [np.deg2rad(a) for a in arrays]
    return VECTOR, arrays[0].shape, arrays


#: Batches are processed in chunks of this many samples so that every temporary stays in
#: cache (about 3x faster than whole-batch passes for 10^6 rotations).
CHUNK = 8192


def matrix_from_angles(entries, *values, degrees=False):
    """Evaluate ``entries(m, *angles)`` (nine row-major entries) into matrices S+(3, 3).

    The one path of every forward map: validates the angles (see :func:`angles`), then
    evaluates with ``math`` for scalars, or with numpy chunk by chunk for a batch.
    """
    m, shape, vals = angles(*values, degrees=degrees)
    if shape is None:
        return np.array(entries(m, *vals), dtype=float).reshape(3, 3)
    flat = [v if v.ndim == 1 else v.ravel() for v in vals]   # 1-d views are sliced, not copied
    n = flat[0].size
    out = np.empty((n, 9))
    # the only overflow possible here is squaring a huge axis, which the kernel rescales
    with np.errstate(over="ignore"):
        for start in range(0, n, CHUNK):
            chunk = out[start:start + CHUNK]
            for i, e in enumerate(entries(m, *(v[start:start + CHUNK] for v in flat))):
                chunk[:, i] = e
    return out.reshape(shape + (3, 3))


def to_output_angles(values, shape, degrees):
    """Angles out (a tuple for one rotation, an S+(n,) array for a batch): normalise -0.0
    to 0.0 and convert to degrees on request."""
    if shape is None:
        if degrees:
            values = [math.degrees(v) for v in values]
        return np.array([v + 0.0 for v in values])
    values += 0.0
    return np.rad2deg(values, out=values) if degrees else values
