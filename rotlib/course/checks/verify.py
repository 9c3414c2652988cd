"""One verdict for a part, the same on both paths: forbidden code first, then the checker.

Order of the verdict (:func:`judge`), in the grader (``CheckPlan.judge``) and in the
self-check (:func:`.selfcheck.self_check`) alike:

1. the part's scope (:func:`.scope.scope`, from the cell sources) uses a forbidden name:
   ``forbidden``;
2. the tripwire of the probe (:mod:`._collect`) recorded a call of a forbidden function while
   the student's function ran: ``forbidden`` (the names are kept only if they are in the
   part's ``forbid`` list: the record comes from the student's kernel);
3. the scope hides what it runs (``exec``, ``run_cell``, an import of a module the notebook
   wrote, ``__code__``...), or the tripwire was changed during the calls: ``unverifiable``,
   0 points and an integrity note for the teacher, rather than a guess either way;
4. otherwise the checker's own verdict on the values.


The self-check's side (the cells it scans, in the kernel) is :mod:`.selfcheck`.
"""
import re

from ._core import parse_emitted, wrong
from .forbid import scan, tampering, where
from .scope import scope

UNVERIFIABLE_NOTE = "could not be verified"


def static_verdict(stmts, answer_expr, forbid, located=True, is_function=False):
    """``(forbidden verdict or None, [unverifiable verdict])`` from the part's scope in
    ``stmts`` and, for a part that forbids functions or is a function, from what anywhere in
    the notebook changes the grading environment (:func:`.forbid.tampering`); ``located``:
    name the cell and line of each use (the grader's feedback)."""
    def text(uses):
        return ", ".join(w + (where(c, n) if located else "") for w, c, n in uses)
    found, hidden = scan(scope(stmts, answer_expr), forbid) if forbid and answer_expr \
        else ([], [])
    if found:
        return wrong("forbidden", text(found)), []
    if forbid or is_function:
        hidden = hidden + tampering(stmts)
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
    forbidden, hiding = static_verdict(stmts, answer_expr, forbid, located,
                                       checker.is_function)
    verdict = forbidden or call_verdict(emitted_json, forbid)
    if verdict is None and hiding:
        verdict = hiding[0]
    if verdict is not None:
        return verdict
    return checker.judge(emitted_json, hidden_source, problem)
