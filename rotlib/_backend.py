"""One formula, two evaluators: Python floats for a single rotation, numpy arrays for a batch.

Each conversion in rotlib is written once, as a function of scalar-like entries and a namespace
``m`` that supplies ``atan2, sqrt, cos, sin, where, abs, max``. For one rotation ``m`` is
:data:`SCALAR` (the ``math`` module: about a microsecond per call, no array overhead); for a
batch it is :data:`VECTOR` (numpy ufuncs over the whole batch at once, no Python loop).

Every number that enters rotlib (angles, axes, matrices) goes through :func:`real_array` or
the scalar fast paths beside it, so one set of rules decides what is a real number.
"""
import math
from types import SimpleNamespace
from typing import Any, Callable, Iterable, Optional, Sequence, TypeGuard, cast

import numpy as np

from ._typing import Array, ArrayLike, Namespace, Real

# extent(x): (smallest, largest) value, for range checks without temporary arrays
SCALAR = SimpleNamespace(
    atan2=math.atan2, sqrt=math.sqrt, cos=math.cos, sin=math.sin,
    abs=abs, max=max, extent=lambda x: (x, x), where=lambda cond, a, b: a if cond else b,
)
VECTOR = SimpleNamespace(
    atan2=np.arctan2, sqrt=np.sqrt, cos=np.cos, sin=np.sin,
    abs=np.abs, max=lambda *a: np.maximum.reduce(a), where=np.where,
    extent=lambda x: (x.min(), x.max()) if x.size else (1.0, 1.0),
)


#: the types that take the fast single-rotation path (exact types: a bool is not an angle)
SCALAR_TYPES = frozenset({float, int, np.float64})


class InputTypeError(TypeError, ValueError):
    """Input that is not real numbers: complex, bool, text, dates, masked arrays, objects.

    Both a ``TypeError`` (the kind of value is wrong) and a ``ValueError`` (what rotlib raised
    for such input before, and what callers catch), like numpy's ``AxisError``.
    """


#: dtype kinds, by what they are, for the messages of :func:`real_array`
_NOT_REAL = {
    "c": "complex numbers (the imaginary part would be dropped silently)",
    "b": "booleans (True and False are not numbers here)",
    "U": "text", "S": "bytes", "M": "dates", "m": "time spans", "V": "structured records",
}
_REAL_KINDS = frozenset("fiu")


def is_scalar(x: object) -> TypeGuard[float]:
    """True for a plain Python/numpy real scalar (the fast single-rotation path)."""
    return type(x) in SCALAR_TYPES


def finite_scalars(values: Sequence[Any], what: str) -> bool:
    """Whether Python/numpy real scalars are all finite; ValueError for an int beyond float64.

    Each value is tested on its own: a sum of finite values can overflow.
    """
    try:
        return all(map(math.isfinite, values))
    except OverflowError:
        digits = max(len(str(abs(v))) for v in values if type(v) is int)
        raise ValueError(f"{what} must fit in float64: an integer of {digits} digits is "
                         "beyond its range (about 1.8e308)") from None


def real_array(x: Any, what: str) -> tuple[Array, np.dtype[Any]]:
    """``x`` as a float64 array, with the dtype it came in.

    Accepted: Python and numpy integers and floats (float16/float32/longdouble are computed
    in float64) and arrays or nested sequences of them, including object arrays of numbers
    (``Fraction``, ``Decimal``, SymPy numbers).

    Raises
    ------
    InputTypeError
        For complex (even with a zero imaginary part), boolean, text, date and other
        non-numbers, and for masked arrays (their mask would be lost: rotlib refuses them).
    ValueError
        For integers beyond the float64 range, or ragged sequences.
    """
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x, x.dtype
    if isinstance(x, np.ma.MaskedArray):
        raise InputTypeError(f"{what}: masked arrays are not supported (the mask would be "
                             "lost); pass x.filled(value) or x.compressed()")
    try:
        a = np.asarray(x)
        if a.dtype.kind == "O":                 # re-infer: object arrays hide bools, text ...
            objects, a = a, np.array(a.tolist())
        else:
            objects = None
    except ValueError as exc:
        raise ValueError(f"{what} must be real numbers or arrays of them ({exc})") from None
    if (np.any(_is_bool(objects)) if objects is not None and objects.size else
            type(x) in (list, tuple) and a.dtype.kind in _REAL_KINDS and _has_bool(x)):
        raise InputTypeError(f"{what} must be real numbers, got booleans among them "
                             "(True and False are not numbers here)")
    kind = a.dtype.kind
    if kind in _NOT_REAL:
        raise InputTypeError(f"{what} must be real numbers, got {_NOT_REAL[kind]} "
                             f"(dtype {a.dtype})")
    if kind in _REAL_KINDS:
        return a.astype(np.float64, copy=False), a.dtype
    if np.equal(a, None).any():  # type: ignore[call-overload]                 # astype would make None a NaN
        raise InputTypeError(f"{what} must be real numbers, got None")
    try:                                        # objects: Fraction, Decimal, huge ints
        return a.astype(np.float64), a.dtype
    except OverflowError:
        raise ValueError(f"{what} must fit in float64: an integer is beyond its range "
                         "(about 1.8e308)") from None
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{what} must be real numbers ({exc})") from None


_is_bool = np.frompyfunc(lambda v: type(v) in (bool, np.bool_), 1, 1)


def _has_bool(nested: Iterable[Any]) -> bool:
    """Whether nested lists/tuples hold a bool (numpy casts [True, 0.5] to [1.0, 0.5])."""
    stack = [nested]
    while stack:
        for v in stack.pop():
            t = type(v)
            if t is bool or t is np.bool_:
                return True
            if t is list or t is tuple:
                stack.append(v)
            elif t is np.ndarray and v.dtype.kind in "bO":
                stack.append(v.tolist() if v.ndim else [v.item()])
    return False


_REAL_SCALARS = (int, float, np.integer, np.floating)


def check_degrees(degrees: object) -> bool:
    """``degrees`` itself if it is True or False; InputTypeError for anything else (a
    string such as 'yes' is truthy, and 1 or 0 would pass for a flag by accident)."""
    if type(degrees) is not bool and type(degrees) is not np.bool_:
        raise InputTypeError(f"degrees must be True or False, got {degrees!r}")
    return bool(degrees)


def check_branch(branch: object) -> float:
    """``branch`` as the float 1.0 or -1.0: it must be the integer 1 or -1 (not a bool)."""
    if type(branch) is bool or not isinstance(branch, (int, np.integer)):
        raise InputTypeError(f"branch must be the integer 1 or -1, got {branch!r}")
    if branch not in (1, -1):
        raise ValueError(f"branch must be 1 or -1, got {branch!r}")
    return float(branch)


def check_tol(tol: object) -> float:
    """``tol`` as a float: it must be a finite positive real number (InputTypeError for a
    non-number or a bool, ValueError for NaN, infinity, zero or a negative value)."""
    if type(tol) is float and 0.0 < tol < math.inf:      # the common case, at once
        return tol
    if type(tol) is bool or type(tol) is np.bool_ or not isinstance(tol, _REAL_SCALARS):
        raise InputTypeError(f"tol must be a real number, got {tol!r}")
    try:
        value = float(tol)
    except OverflowError:
        value = math.inf
    if not 0.0 < value < math.inf:
        raise ValueError(f"tol must be finite and positive (the largest accepted "
                         f"max |R^T R - I|), got {tol!r}")
    return value


def at_index(S: tuple[int, ...], flat_index: int) -> str:
    """" at index (i, j, ...)" of sample `flat_index` in a batch of shape `S` (for error
    messages), or "" for a single sample."""
    if S == ():
        return ""
    return f" at index {tuple(int(i) for i in np.unravel_index(flat_index, S))}"


def precision_hint(dtype: Optional[np.dtype[Any]], err: float) -> str:
    """For a rotation rejected at ``max |R^T R - I| = err``: a suggested tol if the input's
    dtype is coarser than float64 and its rounding could explain ``err``, else ''."""
    if dtype is None or dtype.kind != "f" or dtype.itemsize >= 8:
        return ""
    exponent = math.ceil(math.log10(8 * np.finfo(dtype).eps))
    if not err <= 10.0 ** exponent:
        return ""
    return f"; {dtype} input is rounded to ~{np.finfo(dtype).eps:.0e}: pass tol=1e{exponent}"


def angles(*values: Any, degrees: bool = False
           ) -> tuple[Namespace, Optional[tuple[int, ...]], Sequence[Real]]:
    """Validate angles; return ``(namespace, shape, values)``.

    ``shape`` is ``None`` when every value is a scalar, else the broadcast shape, and the
    values are then float64 arrays of that shape.

    Raises
    ------
    InputTypeError
        If an angle is not a real number (complex, bool, text, masked ...).
    ValueError
        If an angle is not finite or beyond float64, naming the first offender.
    """
    check_degrees(degrees)
    if all(type(v) in SCALAR_TYPES for v in values):
        return SCALAR, None, _scalar_angles(values, degrees)
    arrays = _angle_arrays(values)
    _check_finite_angles(arrays)
    if degrees:
        arrays = [np.deg2rad(a) for a in arrays]
    return VECTOR, arrays[0].shape, arrays


def _scalar_angles(values: Sequence[Any], degrees: bool) -> Sequence[Real]:
    """Python/numpy real scalars (``degrees`` already checked) as radians; ValueError for a
    non-finite one."""
    if not finite_scalars(values, "angles"):
        bad = next(v for v in values if not math.isfinite(v))
        raise ValueError(f"angle must be finite, got {bad}")
    if degrees:
        return [math.radians(v) for v in values]
    return values


def _angle_arrays(values: Sequence[Any]) -> Sequence[Array]:
    """The angles as float64 arrays of their broadcast shape (not yet checked finite)."""
    arrays: Sequence[Array] = [real_array(v, "angles")[0] for v in values]
    if len({a.shape for a in arrays}) > 1:
        try:
            arrays = np.broadcast_arrays(*arrays)
        except ValueError:
            shapes = ", ".join(str(a.shape) for a in arrays)
            raise ValueError(f"angle shapes do not broadcast together: {shapes}") from None
    return arrays


def _check_finite_angles(arrays: Sequence[Array]) -> None:
    """ValueError naming the first non-finite angle of the first array that has one."""
    for a in arrays:
        if not np.isfinite(a).all():
            bad = ~np.isfinite(a)
            raise ValueError(f"angles must be finite, got {a[bad].flat[0]} "
                             f"({int(bad.sum())} non-finite of {a.size})")


#: Batches are processed in chunks of this many samples, so that every temporary stays in
#: cache (about 3x faster than whole-batch passes for 10^6 rotations) and, being small, is
#: reused by the allocator rather than left resident after the call (chunks that grew with
#: the batch kept ~240 MB resident after nearest_rotation of 10^7 matrices).
CHUNK = 8192


def chunks(n: int) -> list[slice]:
    """Slices covering ``range(n)`` in chunks of :data:`CHUNK` (at least one slice, maybe
    empty)."""
    return [slice(start, start + CHUNK) for start in range(0, max(n, 1), CHUNK)]


def matrix_from_angles(entries: Callable[..., Sequence[Real]], *values: ArrayLike,
                       degrees: bool = False, given: tuple[float, ...] = (),
                       loop: Optional[Callable[..., int]] = None) -> Array:
    """Evaluate ``entries(m, *angles, *given)`` (nine row-major entries) into matrices
    S+(3, 3).

    The one path of every forward map: validates the angles (see :func:`angles`), then
    evaluates with ``math`` for scalars, or with numpy chunk by chunk for a batch.
    ``given`` are further scalar arguments, validated by the caller (an axis). ``loop``,
    where rotlib's C kernel was built, is its loop of the same ``entries`` (same operations,
    same order, same bits): a batch is then one compiled call, which also checks that the
    angles are finite (the error is then :func:`angles`' own).
    """
    if all(type(v) in SCALAR_TYPES for v in values):   # one rotation: math floats only
        check_degrees(degrees)
        return np.array(entries(SCALAR, *_scalar_angles(values, degrees), *given),
                        dtype=float).reshape(3, 3)
    if loop is not None:
        return _compiled_angles(loop, values, degrees)
    m, shape, vals = angles(*values, degrees=degrees)
    if shape is None:
        return np.array(entries(m, *vals, *given), dtype=float).reshape(3, 3)
    flat = [v if v.ndim == 1 else v.ravel() for v in vals]   # 1-d views are sliced, not copied
    n = flat[0].size
    out = np.empty((n, 9))
    # the only overflow possible here is squaring a huge axis, which the kernel rescales
    with np.errstate(over="ignore"):
        for part in chunks(n):
            chunk = out[part]
            for i, e in enumerate(entries(m, *(v[part] for v in flat), *given)):
                chunk[:, i] = e
    return out.reshape(shape + (3, 3))


def _compiled_angles(loop: Callable[..., int], values: Sequence[ArrayLike],
                     degrees: bool) -> Array:
    """:func:`matrix_from_angles` of a batch by the compiled ``loop(f, t, p, out)``."""
    check_degrees(degrees)
    arrays = _angle_arrays(values)
    shape = arrays[0].shape
    rad = [np.deg2rad(a) for a in arrays] if degrees else arrays   # finite stays finite
    flat = [a.reshape(-1) for a in rad]
    out = np.empty(shape + (3, 3))
    rows = out.reshape(-1, 9)
    if all(a.flags.c_contiguous for a in flat):
        bad = loop(*flat, rows)                        # one call, the GIL released once
    else:                                              # broadcast views: a chunk at a time
        bad = -1
        for part in chunks(len(rows)):
            bad = loop(*(np.ascontiguousarray(a[part]) for a in flat), rows[part])
            if bad >= 0:
                break
    if bad >= 0:
        _check_finite_angles(arrays)                   # raises, naming the first one
    return out


def to_output_angles(values: Any, shape: Optional[tuple[int, ...]], degrees: bool) -> Array:
    """Angles out (a tuple for one rotation, an S+(n,) array for a batch): normalise -0.0
    to 0.0 and convert to degrees on request."""
    check_degrees(degrees)
    if shape is None:
        if degrees:
            values = [math.degrees(v) for v in values]
        return np.array([v + 0.0 for v in values])
    values += 0.0
    return cast(Array, np.rad2deg(values, out=values) if degrees else values)
