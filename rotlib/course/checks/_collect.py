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

Forbidden functions at call time (the *tripwire*). A static scan of the student's code cannot
see every route to a function (``operator.attrgetter("matrix_to_zyz")(rl)``,
``rl.zyz_to_matrix.__globals__[...]``, ``pickle.loads``, a wrapper in a module written to
disk...). While the student's function is called, the code of every forbidden Python function
that is loaded (a named function, or every function and method of a forbidden module) is
swapped in place, ``f.__code__ = wire``, for a *wire* with the same free variables: any route
to the same function object runs the wire. The wire finds its caller's frame (from a
traceback: no patchable ``sys`` function) and

- if the caller's code lies in the forbidden function's own package (``rotlib/``, not
  ``rotlib/course/``; ``scipy/`` for scipy), lets the call through to the original code: the
  library's functions call each other legitimately (``rl.matrix_to_rpy`` uses
  ``rotlib.euler._check_branch``);
- else appends the function's name to the probe's ``tripped`` list, *then* raises
  ``ForbiddenCall``: catching it in the student's function does not undo the record.

An import hook does the same for forbidden modules not yet loaded. After the calls the code is
put back; a wire or hook that is gone by then (the student's code replaced it) marks the run
``tampered``. The grader decides from the emitted ``tripped``/``tampered`` fields; a probe
that emits nothing earns nothing. C functions (numpy's ufuncs) have no ``__code__``: they are
left to the static scan.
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
                    budget=CALL_BUDGET, total=PART_BUDGET, forbid=()):
    """Evaluate the answer and return ``{"part", "value"}`` or ``{"part", "outputs"}``.

    ``thunk()`` gives the student's answer. For a function part (``inputs`` is a list) the
    answer is called on every input with every ``call_kwargs``, each call caught separately
    and limited to ``budget`` seconds, ``total`` seconds in all, with the tripwires of the
    ``forbid`` names in place (see the module docstring): then the result also holds
    ``"tripped"`` (the forbidden names called) and ``"tampered"`` (the wires were changed).
    """
    import warnings
    import numpy as np
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # the student's 0/0 is judged, not printed
        return _rotlib_collect_quietly(thunk, part, inputs, call_kwargs, unpack, budget, total,
                                       forbid)


def _rotlib_collect_quietly(thunk, part, inputs, call_kwargs, unpack, budget, total, forbid):
    """The body of ``_rotlib_collect``, run with warnings silenced."""
    import time
    try:
        answer = thunk()
    except Exception as exc:
        return {"part": part, "value": _rotlib_error(exc)}
    if inputs is None or not callable(answer):
        return {"part": part, "value": _rotlib_encode(answer)}
    outputs, tripped = [], []
    cpu, wall = time.process_time(), time.monotonic()
    undo = _rotlib_wire_up(forbid, tripped)
    try:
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
    finally:
        intact = undo()
    data = {"part": part, "outputs": outputs}
    if tripped or not intact:
        data.update(tripped=sorted(set(tripped)), tampered=not intact)
    return data


def _rotlib_wire_up(forbid, tripped):
    """Put the tripwires of ``forbid`` in place; return ``undo() -> intact``."""
    import sys
    import types
    swapped = []
    targets = list(_rotlib_targets(forbid))
    codes = {fn.__code__: (label, home) for label, fn, home in targets}
    known = {id(fn) for _, fn, _ in targets}
    import gc   # copies made from a forbidden function's code (types.FunctionType(f.__code__...))
    targets += [(codes[f.__code__][0], f, codes[f.__code__][1]) for f in gc.get_objects()
                if type(f) is types.FunctionType and id(f) not in known
                and f.__code__ in codes]
    for label, fn, home in targets:
        twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__, fn.__defaults__,
                                  fn.__closure__)
        twin.__kwdefaults__ = fn.__kwdefaults__
        saved = (fn.__code__, fn.__defaults__, fn.__kwdefaults__)
        try:
            fn.__code__ = _rotlib_wire_code(len(fn.__code__.co_freevars))
        except (TypeError, ValueError):   # pragma: no cover - an exotic function: static scan
            continue
        fn.__defaults__ = None
        fn.__kwdefaults__ = {"_rotlib_wire": _RotlibWire(label, twin, home, tripped)}
        swapped.append((fn, saved, fn.__code__))
    hook = _RotlibImportWire(forbid, tripped)
    sys.meta_path.insert(0, hook)

    def undo():
        intact = hook in sys.meta_path
        if intact:
            sys.meta_path.remove(hook)
        for fn, (code, defaults, kwdefaults), wire in swapped:
            intact = intact and fn.__code__ is wire
            fn.__code__, fn.__defaults__, fn.__kwdefaults__ = code, defaults, kwdefaults
        return intact
    return undo


_ROTLIB_WIRE_CODES = {}


def _rotlib_wire_code(n_free):
    """The code of a wire with ``n_free`` free variables (a function's ``__code__`` can only
    be replaced by code with as many)."""
    if n_free not in _ROTLIB_WIRE_CODES:
        names = [f"_rotlib_free{i}" for i in range(n_free)]
        src = "def _outer():\n" + "".join(f"    {v} = None\n" for v in names)
        src += "    def _wire(*args, _rotlib_wire=None, **kwargs):\n"
        if names:   # referenced, never run: they become free variables
            src += f"        if False:\n            ({', '.join(names)},)\n"
        src += "        return _rotlib_wire(args, kwargs)\n    return _wire\n"
        ns = {}
        exec(src, ns)
        _ROTLIB_WIRE_CODES[n_free] = ns["_outer"]().__code__
    return _ROTLIB_WIRE_CODES[n_free]


class _RotlibForbiddenCall(Exception):
    """Raised by a wire: the student's code called a forbidden function."""


def _rotlib_caller(depth):
    """The frame ``depth`` levels above the caller (from a traceback, not ``sys``)."""
    try:
        raise _RotlibForbiddenCall
    except _RotlibForbiddenCall as exc:
        frame = exc.__traceback__.tb_frame
    for _ in range(depth + 1):
        frame = frame.f_back if frame is not None else None
    return frame


def _rotlib_inside(frame, home):
    """Is ``frame`` running code of the package folder ``home`` (not the course's own)?"""
    import os
    name = os.path.abspath(frame.f_code.co_filename) if frame is not None else ""
    course = os.path.join(home, "course") + os.sep if home.endswith(os.sep + "rotlib") else None
    return name.startswith(home + os.sep) and not (course and name.startswith(course))


class _RotlibWire:
    """What a wired function runs: the original for the library's own calls, else a trip."""

    def __init__(self, label, twin, home, tripped):
        self.label, self.twin, self.home, self.tripped = label, twin, home, tripped

    def __call__(self, args, kwargs):
        if _rotlib_inside(_rotlib_caller(2), self.home):
            return self.twin(*args, **kwargs)
        self.tripped.append(self.label)
        raise _RotlibForbiddenCall(f"{self.label} may not be used in this part")


class _RotlibImportWire:
    """A ``sys.meta_path`` finder that trips on a fresh import of a forbidden module."""

    def __init__(self, forbid, tripped):
        self.forbid, self.tripped = [f for f in forbid if f], tripped

    def find_spec(self, name, path=None, target=None):
        hit = next((f for f in self.forbid if name == f or name.startswith(f + ".")
                    or f.startswith(name + ".") and name.count(".") > 0), None)
        if hit is not None and not self._internal(name):
            self.tripped.append(hit)
        return None   # the import itself goes on: the record decides

    @staticmethod
    def _internal(name):
        """Is the import done by the package itself (its submodules, lazily)?"""
        import os
        import sys
        top = sys.modules.get(name.split(".")[0])
        frame = _rotlib_caller(2)
        while frame is not None and "importlib" in frame.f_code.co_filename:
            frame = frame.f_back
        home = os.path.dirname(os.path.abspath(getattr(top, "__file__", None) or "/nowhere"))
        return top is not None and _rotlib_inside(frame, home)


def _rotlib_targets(forbid):
    """``(label, function, package folder)`` of every loaded Python function ``forbid``
    names: a function (labelled by its entry), or all functions and methods defined in a
    forbidden module (labelled by their full names, ``rotlib.so3.is_rotation``)."""
    import os
    import sys
    found, seen = [], set()
    for entry in forbid:
        fns = _rotlib_functions_of(entry)
        for fn in fns:
            top = sys.modules.get(fn.__module__.split(".")[0])
            if id(fn) in seen or not getattr(top, "__file__", None):
                continue
            seen.add(id(fn))
            home = os.path.dirname(os.path.abspath(top.__file__))
            label = entry if len(fns) == 1 else f"{fn.__module__}.{fn.__qualname__}"
            found.append((label, fn, home))
    return found


def _rotlib_functions_of(label):
    """The loaded Python functions that the forbidden name ``label`` covers."""
    import sys
    import types
    parts = label.split(".")
    for k in range(len(parts), 0, -1):
        module = sys.modules.get(".".join(parts[:k]))
        if module is not None:
            break
    else:
        return []
    obj = module
    for attr in parts[k:]:
        obj = getattr(obj, attr, None)
    if obj is None:
        return []
    if isinstance(obj, types.ModuleType):
        prefix = obj.__name__
        modules = [m for n, m in list(sys.modules.items()) if m is not None
                   and (n == prefix or n.startswith(prefix + "."))]
        return [fn for m in modules for fn in _rotlib_defined_in(m)]
    return _rotlib_unwrap(obj)


def _rotlib_defined_in(module):
    """Functions and methods defined in ``module`` (not the course's own checkers)."""
    name = module.__name__
    if name == "rotlib.course" or name.startswith("rotlib.course."):
        return []
    out = []
    for obj in list(vars(module).values()):
        if getattr(obj, "__module__", None) == name:
            out += _rotlib_unwrap(obj)
    return out


def _rotlib_unwrap(obj):
    """The Python functions behind ``obj``: itself, a class's methods, a property's."""
    import types
    if isinstance(obj, types.FunctionType):
        return [obj]
    if isinstance(obj, (staticmethod, classmethod)):
        return _rotlib_unwrap(obj.__func__)
    if isinstance(obj, property):
        return [f for f in (obj.fget, obj.fset, obj.fdel) if isinstance(f, types.FunctionType)]
    if isinstance(obj, type):
        return [f for v in list(vars(obj).values()) if not isinstance(v, type)
                for f in _rotlib_unwrap(v)]
    return []


def _rotlib_emit(thunk, marker, part, hidden_source=None, call_kwargs=({},), unpack=False,
                 is_function=False, forbid=()):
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
        data = _rotlib_collect(thunk, part, inputs, call_kwargs, unpack, forbid=forbid)
        line = json.dumps(data, allow_nan=False)
    except Exception as exc:
        line = json.dumps({"part": part, "value": _rotlib_error(exc)})
    print(marker + line, flush=True)
