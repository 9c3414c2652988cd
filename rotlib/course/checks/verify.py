"""One verdict for a part, the same on both paths: forbidden code first, then the checker.

Order of the verdict (:func:`judge`), in the grader (``CheckPlan.judge``) and in the
self-check (:func:`.selfcheck.self_check`) alike:

1. the part's scope (:func:`.scope.scope`, from the cell sources) uses a forbidden name:
   ``forbidden`` (the self-check's teaching hint; the grader's note for the teacher);
2. the values were computed where the forbidden functions do not exist (the grader probes
   such a part in a kernel with a stripped rotlib, ``rotlib.course.execute.strip``) and one
   of them is the error a removed function raises: ``forbidden``;
3. the scope hides what it runs (``exec``, ``run_cell``, an import of a module the notebook
   wrote, ``__code__``...): ``unverifiable``, 0 points and an integrity note for the
   teacher, on both paths alike;
4. otherwise the checker's own verdict on the values.


The self-check's side (the cells it scans, in the kernel) is :mod:`.selfcheck`.
"""
from ._core import parse_emitted, wrong
from .forbid import scan, where
from .scope import scope

UNVERIFIABLE_NOTE = "could not be verified"


def static_verdict(stmts, answer_expr, forbid, located=True, is_function=False):
    """``(forbidden verdict or None, [unverifiable verdict])`` from the part's scope in
    ``stmts``; ``located``: name the cell and line of each use (the grader's feedback)."""
    def text(uses):
        return ", ".join(w + (where(c, n) if located else "") for w, c, n in uses)
    found, hidden = scan(scope(stmts, answer_expr), forbid) if forbid and answer_expr \
        else ([], [])
    if found:
        return wrong("forbidden", text(found)), []
    return None, ([wrong("unverifiable", text(hidden))] if hidden else [])


REMOVED = "ForbiddenFunctionError"
"""The error a function raises in the grader's stripped rotlib (``execute.strip.ERROR``)."""


def removed_verdict(emitted_json, forbid):
    """``forbidden`` if a value is the error of a removed function (the kernel's text is
    not shown: only that a forbidden function was reached)."""
    if not forbid:
        return None
    data = parse_emitted(emitted_json) or {}
    values = data.get("outputs") if isinstance(data.get("outputs"), list) else [data.get("value")]
    if any(isinstance(v, dict) and str(v.get("error", "")).startswith(REMOVED) for v in values):
        return wrong("forbidden", "a function this part forbids (it was reached while your "
                                  "answer was computed, where it does not exist)")
    return None


def judge(checker, emitted_json, hidden_source, problem, stmts, answer_expr, forbid,
          located=True):
    """The part's verdict (see the module docstring)."""
    forbidden, hiding = static_verdict(stmts, answer_expr, forbid, located,
                                       checker.is_function)
    verdict = forbidden or removed_verdict(emitted_json, forbid)
    if verdict is None and hiding:
        verdict = hiding[0]
    if verdict is not None:
        return verdict
    return checker.judge(emitted_json, hidden_source, problem)
