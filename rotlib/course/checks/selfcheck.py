"""The self-check, in the student's kernel: the same verdict as the grader's (:func:`.verify.judge`)
on the cells the kernel ran.

It finds the cells in the kernel's input history ``In`` (IPython keeps it in the user
namespace, the CHECK cell being run last) and the answer's name by parsing that CHECK cell
with :func:`.plan.plan_check`, as the grader does. Without a history (code run outside
IPython, a check called from another cell) it falls back to the live function's source and
the imports of the globals it uses.
"""
import inspect
import sys

from . import lesson
from ._core import Verdict, as_json
from .plan import plan_check
from .scope import statements
from .verify import judge


def self_check(checker, answer, problem, forbid):
    """The self-check's verdict in the kernel: collect like the probe, judge like the grader."""
    from . import _collect
    forbid = tuple(forbid or ())
    data = _collect._rotlib_collect(lambda: answer, "self-check",
                                    **checker.collect_args(problem, None))
    stmts, answer_expr = kernel_scope(answer) if forbid or checker.is_function else ([], None)
    return judge(checker, as_json(data), None, problem, stmts, answer_expr, forbid,
                 located=False)


def _user_globals():
    """The namespace of the code that called the checker (the notebook's)."""
    frame = sys._getframe(1)
    while frame is not None and frame.f_globals.get("__name__", "").startswith(__package__):
        frame = frame.f_back
    return frame.f_globals if frame is not None else {}


def current_cell():
    """The source of the cell now running in IPython (the CHECK cell), or ""."""
    history = _user_globals().get("In")
    return str(history[-1]) if isinstance(history, list) and history else ""


def kernel_scope(answer):
    """``(statements, answer expression)`` that the self-check scans: the cells of the
    input history before the running CHECK cell, or the live function's source."""
    history = _user_globals().get("In")
    if isinstance(history, list) and len(history) >= 2:
        try:
            answer_expr = plan_check(str(history[-1]), lenient=True).answer_expr
        except ValueError:
            answer_expr = None
        if answer_expr is None:   # a lesson's check cell: the call alone, no '# CHECK' line
            answer_expr = lesson.answer_of_call(str(history[-1]))
        if answer_expr:
            cells = [(i, str(src)) for i, src in enumerate(history[1:-1], start=1)]
            return statements(cells), answer_expr
    if callable(answer):
        return statements([(None, function_sources(answer))]), getattr(answer, "__name__", "")
    return [], None


def function_sources(fn, depth=2):
    """Source of ``fn``, of the notebook functions it calls, and the imports of the global
    names it uses (``Rotation`` -> ``from scipy.spatial.transform._rotation import
    Rotation``): the self-check's text when there is no input history."""
    try:
        texts = [inspect.getsource(fn)]
    except (OSError, TypeError):
        return ""
    glob = getattr(fn, "__globals__", {})
    for name in getattr(getattr(fn, "__code__", None), "co_names", ()):
        obj = glob.get(name)
        if inspect.ismodule(obj):                 # import scipy.linalg as la
            texts.append(f"import {obj.__name__} as {name}")
        elif getattr(obj, "__module__", None) not in (None, fn.__module__):
            real = getattr(obj, "__name__", name)                  # from scipy... import X
            texts.append(f"from {obj.__module__} import {real} as {name}")
        elif inspect.isfunction(obj) and obj is not fn and depth:
            texts.append(function_sources(obj, depth - 1))        # the notebook's helpers
    return "\n".join(t for t in texts if t)


def checker_failed(exc):
    """The verdict when a checker itself fails: told, never raised."""
    return Verdict(0.0, f"✘ The check itself failed ({type(exc).__name__}); tell your teacher.",
                   "checker_error")
