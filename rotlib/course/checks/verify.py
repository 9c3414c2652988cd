"""One verdict for a part, the same on both paths: forbidden code first, then the checker.

Order of the verdict (:func:`judge`), in the grader (``CheckPlan.judge``) and in the
self-check (:func:`self_check`) alike:

1. the part's scope (:func:`.scope.scope`, from the cell sources) uses a forbidden name:
   ``forbidden``;
2. the tripwire of the probe (:mod:`._collect`) recorded a call of a forbidden function while
   the student's function ran: ``forbidden`` (the names are kept only if they are in the
   part's ``forbid`` list: the record comes from the student's kernel);
3. the scope hides what it runs (``exec``, ``run_cell``, an import of a module the notebook
   wrote, ``__code__``...), or the tripwire was changed during the calls: ``unverifiable``,
   0 points and an integrity note for the teacher, rather than a guess either way;
4. otherwise the checker's own verdict on the values.

The self-check finds the cells in the kernel's input history ``In`` (IPython keeps it in the
user namespace, the CHECK cell being run last) and the answer's name by parsing that CHECK
cell with :func:`.plan.plan_check`, as the grader does. Without a history (code run outside
IPython, a check called from another cell) it falls back to the live function's source and
the imports of the globals it uses.
"""
import inspect
import re
import sys

from ._core import Verdict, as_json, parse_emitted, wrong
from .forbid import scan, where
from .scope import statements, scope

UNVERIFIABLE_NOTE = "could not be verified"


def static_verdict(stmts, answer_expr, forbid, located=True):
    """``(forbidden verdict or None, [unverifiable verdict])`` from the part's scope in
    ``stmts``; ``located``: name the cell and line of each use (the grader's feedback)."""
    if not forbid or not answer_expr:
        return None, []
    found, hidden = scan(scope(stmts, answer_expr), forbid)

    def text(uses):
        return ", ".join(w + (where(c, n) if located else "") for w, c, n in uses)
    if found:
        return wrong("forbidden", text(found)), []
    return None, ([wrong("unverifiable", text(hidden))] if hidden else [])


def call_verdict(emitted_json, forbid):
    """``forbidden`` or ``unverifiable`` from the tripwire's record in the emitted values."""
    data = parse_emitted(emitted_json) or {}
    tripped = data.get("tripped")
    if tripped:
        names = [t for t in tripped if _forbidden_name(t, forbid)] if isinstance(tripped, list) else []
        return wrong("forbidden", ", ".join(names or ["a forbidden function"])
                     + " (called while your function ran)")
    if data.get("tampered"):
        return wrong("unverifiable", "the check's tripwire was changed while your function ran")
    return None


def _forbidden_name(name, forbid):
    """Is the kernel's ``name`` a dotted name that ``forbid`` covers (safe to show)?"""
    return (isinstance(name, str) and re.fullmatch(r"[A-Za-z_][\w.]{0,120}", name) is not None
            and any(name == f or name.startswith(f + ".") for f in forbid))


def judge(checker, emitted_json, hidden_source, problem, stmts, answer_expr, forbid,
          located=True):
    """The part's verdict (see the module docstring)."""
    forbidden, hiding = static_verdict(stmts, answer_expr, forbid, located)
    verdict = forbidden or call_verdict(emitted_json, forbid)
    if verdict is None and hiding:
        verdict = hiding[0]
    if verdict is not None:
        return verdict
    return checker.judge(emitted_json, hidden_source, problem)


def self_check(checker, answer, problem, forbid):
    """The self-check's verdict in the kernel: collect like the probe, judge like the grader."""
    from . import _collect
    forbid = tuple(forbid or ())
    data = _collect._rotlib_collect(lambda: answer, "self-check", forbid=forbid,
                                    **checker.collect_args(problem, None))
    stmts, answer_expr = kernel_scope(answer) if forbid else ([], None)
    return judge(checker, as_json(data), None, problem, stmts, answer_expr, forbid,
                 located=False)


def _user_globals():
    """The namespace of the code that called the checker (the notebook's)."""
    frame = sys._getframe(1)
    while frame is not None and frame.f_globals.get("__name__", "").startswith(__package__):
        frame = frame.f_back
    return frame.f_globals if frame is not None else {}


def kernel_scope(answer):
    """``(statements, answer expression)`` that the self-check scans: the cells of the
    input history before the running CHECK cell, or the live function's source."""
    from .plan import plan_check
    history = _user_globals().get("In")
    if isinstance(history, list) and len(history) >= 2:
        try:
            answer_expr = plan_check(str(history[-1]), lenient=True).answer_expr
        except ValueError:
            answer_expr = None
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
