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
which uses no CPU, a call also ends once it has waited ``IDLE_FACTOR`` times its budget in
wall-clock time while using under ``IDLE_SHARE`` of a core, and in any case after
``WALL_FACTOR`` times its budget; the part's calls likewise: a "took too long" error, never
"too slow". A working function on a busy machine gets far more than ``IDLE_SHARE`` of a core,
so load slows it without ending it.

Forbidden functions are not this module's business: a part with ``forbid=`` is probed again
in a kernel where they do not exist (``rotlib.course.execute.strip``).
"""

_LIMIT = 2000   # at most this many numbers per value: an answer is a few matrices at most
CALL_BUDGET = 0.5   # CPU seconds per call of a function part
PART_BUDGET = 3.0   # CPU seconds for all the calls of a function part
WALL_FACTOR = 30    # wall-clock bound = this times the CPU budget, whatever the CPU use
IDLE_FACTOR = 3     # and this times it for code that is idle: under IDLE_SHARE of a core
IDLE_SHARE = 0.02   # a share of a core that a working process gets even on a busy machine
WATCH_INTERVAL = 0.02   # seconds between two looks at a running call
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


def _rotlib_idle(used, waited, budget, idle_factor=IDLE_FACTOR):
    """True when code that has used ``used`` CPU seconds in ``waited`` seconds of wall-clock
    time should stop for waiting: ``idle_factor`` times its budget while idle, or
    ``WALL_FACTOR`` times it in any case."""
    return waited > budget * WALL_FACTOR or (waited > budget * idle_factor
                                             and used < IDLE_SHARE * waited)


def _rotlib_call(fn, args, kwargs, budget, watch=None):
    """Call ``fn(*args, **kwargs)``, limited by ``watch`` (a :class:`_RotlibWatchdog`, if
    one could start) to ``budget``; what it prints is dropped (dozens of test calls would
    bury the check's one line)."""
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kwargs) if watch is None else watch.run(fn, args, kwargs, budget)


class _RotlibWatchdog:
    """Ends a call once it has used its CPU budget or waited too long (:func:`_rotlib_idle`).

    A thread of its own looks every ``WATCH_INTERVAL`` seconds and sends SIGALRM to the main
    thread alone (``pthread_kill``), whose handler raises ``TimeoutError`` in the call: no
    interval timer, whose signals could land in any thread (the kernel's ZMQ threads abort
    when a signal interrupts them). Made on the main thread only (``signal.signal``)."""

    def __init__(self):
        import signal
        import threading
        self.call, self.number, self.verdict = None, 0, None
        self.done = threading.Event()
        self.main = threading.get_ident()
        self.old = signal.signal(signal.SIGALRM, self._alarm)
        try:
            self.thread = threading.Thread(target=self._watch, daemon=True, name="rotlib-watch")
            self.thread.start()
        except BaseException:
            signal.signal(signal.SIGALRM, self.old)
            raise

    def _alarm(self, signum, frame):
        verdict, self.verdict = self.verdict, None
        if verdict is not None and self.call is not None and verdict[0] == self.call[0]:
            raise TimeoutError(verdict[1])   # in this call, not in one that ended since

    def _watch(self):
        import signal
        import time
        while not self.done.wait(WATCH_INTERVAL):
            call = self.call
            if call is None or self.verdict is not None:
                continue
            number, cpu, wall, budget = call
            used, waited = time.process_time() - cpu, time.monotonic() - wall
            if used > budget:
                self.verdict = (number, f"no answer after {budget:g} s of CPU time")
            elif _rotlib_idle(used, waited, budget):
                self.verdict = (number, "no answer: waiting, not computing")
            else:
                continue
            signal.pthread_kill(self.main, signal.SIGALRM)

    def run(self, fn, args, kwargs, budget):
        import time
        self.number += 1
        self.call = (self.number, time.process_time(), time.monotonic(), budget)
        try:
            return fn(*args, **kwargs)
        finally:
            self.call = None

    def close(self):
        import signal
        self.done.set()
        self.thread.join()
        signal.signal(signal.SIGALRM, self.old)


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
    try:
        watch = _RotlibWatchdog()
    except (ValueError, RuntimeError, AttributeError):  # off the main thread, no threads left
        watch = None                                     # (the grader's cell budget remains)
    cpu, wall = time.process_time(), time.monotonic()
    try:
        for x in inputs:
            for kw in call_kwargs:
                if time.process_time() - cpu > total:
                    outputs.append({"error": OUT_OF_TIME})
                    continue
                if _rotlib_idle(time.process_time() - cpu, time.monotonic() - wall, total):
                    outputs.append({"error": OUT_OF_WAITING})
                    continue
                try:
                    args = tuple(x) if unpack else (x,)
                    start = time.process_time()
                    value = _rotlib_call(answer, args, dict(kw), budget, watch)
                    if time.process_time() - start > budget:   # its alarm caught or ignored
                        raise TimeoutError(f"no answer within {budget:g} s of CPU time")
                    outputs.append(_rotlib_encode(value))
                except Exception as exc:
                    outputs.append(_rotlib_error(exc))
    finally:
        if watch is not None:
            watch.close()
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
