"""Collect a student's answer as plain values: the part of a check that runs in the kernel.

This module is self-contained (stdlib and numpy, imported inside the functions) because its
source text is also pasted into the grader's probe cell by ``CheckPlan.emit_code``: the same
code computes the values in the self-check and in the graded run. It never sees expected values.

Encoding (JSON): floats via ``repr`` (``json`` does that), ``{"$f": "nan" | "inf" | "-inf"}``
for non-finite floats, ``{"$c": [re, im]}`` for complex numbers, arrays and sequences as nested
lists, ``{"error": "TypeError: ..."}`` for an exception, ``{"$type": name}`` for anything else.

Time: each call of a function part gets ``CALL_BUDGET`` seconds of CPU time, all its calls
together ``PART_BUDGET`` (``time.process_time()`` of the kernel: a busy machine does not
change it); the calls left when the part's CPU time is out are reported as ``OUT_OF_TIME``
errors (the judge says "too slow", not a wrong answer). Against code that sleeps or blocks,
which uses no CPU, a call also ends after ``WALL_FACTOR`` times its budget in wall-clock time,
and the part's calls after ``WALL_FACTOR`` times the part's: a "took too long" error, never
"too slow".

Forbidden functions are not this module's business: a part with ``forbid=`` is probed again
in a kernel where they do not exist (``rotlib.course.execute.strip``).
"""

_LIMIT = 2000   # at most this many numbers per value: an answer is a few matrices at most
CALL_BUDGET = 0.5   # CPU seconds per call of a function part
PART_BUDGET = 3.0   # CPU seconds for all the calls of a function part
WALL_FACTOR = 10    # wall-clock bound = this times the CPU budget (sleeping, blocked code)
OUT_OF_TIME = "TimeoutError: out of time for this part"
OUT_OF_WAITING = "TimeoutError: no answer in the part's waiting time"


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
    """Call ``fn(*args, **kwargs)`` with a CPU-time alarm after ``budget`` seconds and a
    wall-clock one after ``WALL_FACTOR`` times that (main thread only); what it prints is
    dropped (dozens of test calls would bury the check's one line)."""
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()):
        return _rotlib_call_quietly(fn, args, kwargs, budget)


def _rotlib_call_quietly(fn, args, kwargs, budget):
    import signal

    def _cpu(signum, frame):
        raise TimeoutError(f"no answer after {budget:g} s of CPU time")

    def _wall(signum, frame):
        raise TimeoutError(f"no answer after {budget * WALL_FACTOR:g} s of waiting")

    try:
        old = (signal.signal(signal.SIGPROF, _cpu), signal.signal(signal.SIGALRM, _wall))
    except (ValueError, AttributeError):  # not the main thread, or no such signal: no budget
        return fn(*args, **kwargs)
    signal.setitimer(signal.ITIMER_PROF, budget)
    signal.setitimer(signal.ITIMER_REAL, budget * WALL_FACTOR)
    try:
        return fn(*args, **kwargs)
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGPROF, old[0])
        signal.signal(signal.SIGALRM, old[1])


def _rotlib_collect(thunk, part, inputs=None, call_kwargs=({},), unpack=False,
                    budget=CALL_BUDGET, total=PART_BUDGET):
    """Evaluate the answer and return ``{"part", "value"}`` or ``{"part", "outputs"}``.

    ``thunk()`` gives the student's answer. For a function part (``inputs`` is a list) the
    answer is called on every input with every ``call_kwargs``, each call caught separately
    and limited to ``budget`` seconds of CPU, ``total`` in all (see the module docstring).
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
    outputs = []
    cpu, wall = time.process_time(), time.monotonic()
    for x in inputs:
        for kw in call_kwargs:
            if time.process_time() - cpu > total:
                outputs.append({"error": OUT_OF_TIME})
                continue
            if time.monotonic() - wall > total * WALL_FACTOR:
                outputs.append({"error": OUT_OF_WAITING})
                continue
            try:
                args = tuple(x) if unpack else (x,)
                outputs.append(_rotlib_encode(_rotlib_call(answer, args, dict(kw), budget)))
            except Exception as exc:
                outputs.append(_rotlib_error(exc))
    return {"part": part, "outputs": outputs}


def _rotlib_emit(thunk, marker, part, hidden_inputs=None, call_kwargs=({},), unpack=False,
                 is_function=False):
    """Print one line ``marker + JSON`` of the student's values (the grader's probe).
    ``hidden_inputs``: the pickled inputs of the instructor's HIDDEN cell, computed by the
    grader (never outputs), so that no library function has to run here to make them."""
    import json
    import pickle
    data = {"part": part, "value": {"error": "probe failed"}}
    try:
        inputs = list(pickle.loads(hidden_inputs)) if is_function else None
        data = _rotlib_collect(thunk, part, inputs, call_kwargs, unpack)
        line = json.dumps(data, allow_nan=False)
    except Exception as exc:
        line = json.dumps({"part": part, "value": _rotlib_error(exc)})
    print(marker + line, flush=True)
