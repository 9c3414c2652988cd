"""Collect a student's answer as plain values: the part of a check that runs in the kernel.

This module is self-contained (stdlib and numpy, imported inside the functions) because its
source text is also pasted into the grader's probe cell by ``CheckPlan.emit_code``: the same
code computes the values in the self-check and in the graded run. It never sees expected values.

Encoding (JSON): floats via ``repr`` (``json`` does that), ``{"$f": "nan" | "inf" | "-inf"}``
for non-finite floats, ``{"$c": [re, im]}`` for complex numbers, arrays and sequences as nested
lists, ``{"error": "TypeError: ..."}`` for an exception, ``{"$type": name}`` for anything else.
"""

_LIMIT = 2000   # at most this many numbers per value: an answer is a few matrices at most


def _rotlib_encode(value, _depth=0):
    """Turn ``value`` into JSON-ready data (see the module docstring); never raises."""
    import math
    import numbers
    import numpy as np
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    if isinstance(value, str):
        return value[:200]
    if isinstance(value, numbers.Real):
        x = float(value)
        return x if math.isfinite(x) else {"$f": repr(x)}
    if isinstance(value, numbers.Complex):
        return {"$c": [_rotlib_encode(value.real), _rotlib_encode(value.imag)]}
    if _depth > 6:
        return {"$type": "nested too deep"}
    if isinstance(value, (list, tuple)):
        if len(value) > _LIMIT:
            return {"$type": "sequence too long"}
        return [_rotlib_encode(v, _depth + 1) for v in value]
    try:  # numpy arrays, sympy matrices, anything array-like
        arr = np.asarray(value)
        if arr.dtype == object:
            arr = arr.astype(float)
    except Exception:
        return {"$type": type(value).__name__}
    if arr.size > _LIMIT:
        return {"$type": "array too large"}
    if arr.ndim == 0:
        return _rotlib_encode(arr.item(), _depth + 1)
    return [_rotlib_encode(v, _depth + 1) for v in arr]


def _rotlib_error(exc):
    """The encoded form of an exception: its type and the start of its message."""
    return {"error": f"{type(exc).__name__}: {str(exc)[:160]}"}


def _rotlib_call(fn, args, kwargs, budget):
    """Call ``fn(*args, **kwargs)`` with an alarm after ``budget`` seconds (main thread only)."""
    import signal

    def _alarm(signum, frame):
        raise TimeoutError(f"no answer after {budget:g} s")

    try:
        old = signal.signal(signal.SIGALRM, _alarm)
    except (ValueError, AttributeError):  # not the main thread, or no SIGALRM: no budget
        return fn(*args, **kwargs)
    signal.setitimer(signal.ITIMER_REAL, budget)
    try:
        return fn(*args, **kwargs)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _rotlib_collect(thunk, part, inputs=None, call_kwargs=({},), unpack=False,
                    budget=0.5, total=3.0):
    """Evaluate the answer and return ``{"part", "value"}`` or ``{"part", "outputs"}``.

    ``thunk()`` gives the student's answer. For a function part (``inputs`` is a list) the
    answer is called on every input with every ``call_kwargs``, each call caught separately
    and limited to ``budget`` seconds, ``total`` seconds in all.
    """
    import warnings
    import numpy as np
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # the student's 0/0 is judged, not printed
        return _rotlib_collect_quietly(thunk, part, inputs, call_kwargs, unpack, budget, total)


def _rotlib_collect_quietly(thunk, part, inputs, call_kwargs, unpack, budget, total):
    """The body of ``_rotlib_collect``, run with warnings silenced."""
    import time
    try:
        answer = thunk()
    except Exception as exc:
        return {"part": part, "value": _rotlib_error(exc)}
    if inputs is None or not callable(answer):
        return {"part": part, "value": _rotlib_encode(answer)}
    outputs, start = [], time.monotonic()
    for x in inputs:
        for kw in call_kwargs:
            if time.monotonic() - start > total:
                outputs.append({"error": "TimeoutError: out of time for this part"})
                continue
            try:
                args = tuple(x) if unpack else (x,)
                outputs.append(_rotlib_encode(_rotlib_call(answer, args, dict(kw), budget)))
            except Exception as exc:
                outputs.append(_rotlib_error(exc))
    return {"part": part, "outputs": outputs}


def _rotlib_emit(thunk, marker, part, hidden_source=None, call_kwargs=({},), unpack=False,
                 is_function=False):
    """Print one line ``marker + JSON`` of the student's values (the grader's probe)."""
    import json
    import math
    data = {"part": part, "value": {"error": "probe failed"}}
    try:
        inputs = None
        if is_function:
            import numpy as np
            import rotlib as rl
            ns = {"np": np, "rl": rl, "pi": math.pi, "nan": math.nan, "inf": math.inf}
            exec(hidden_source, ns)   # the instructor's HIDDEN cell: inputs, never outputs
            inputs = list(ns["HIDDEN"])
        data = _rotlib_collect(thunk, part, inputs, call_kwargs, unpack)
        line = json.dumps(data, allow_nan=False)
    except Exception as exc:
        line = json.dumps({"part": part, "value": _rotlib_error(exc)})
    print(marker + line, flush=True)
