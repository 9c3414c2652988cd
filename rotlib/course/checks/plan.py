"""The grader's side of a check: parse a CHECK cell, emit a probe, judge what it printed."""
import ast
import inspect
import math
import pickle
from dataclasses import dataclass

import numpy as np

from . import _collect, verify
from ._core import CHECKERS, Verdict
from .scope import statements

SAFE_NAMES = {"np", "rl", "pi", "nan", "inf"}
SAFE_NODES = (ast.Expression, ast.Constant, ast.Name, ast.Attribute, ast.Call, ast.keyword,
              ast.BinOp, ast.UnaryOp, ast.List, ast.Tuple, ast.Dict, ast.Subscript, ast.Slice,
              ast.Load, ast.operator, ast.unaryop)


def _check_line(line):
    """``(part, points)`` from a ``# CHECK <part> <points>`` line."""
    from ..author.format import parse_role   # the one parser of role lines
    role = parse_role(line)
    if role is None or role.role != "CHECK":
        raise ValueError(f"a check cell starts with '# CHECK <part> <points>', not {line!r}")
    return role.part, role.points


def _safe_source(node, source, names=()):
    """The source text of a problem-data expression, refused unless plain data over np/rl
    (and the set's per-student parameters `names`)."""
    for sub in ast.walk(node):
        bad = (not isinstance(sub, SAFE_NODES)
               or (isinstance(sub, ast.Name) and sub.id not in SAFE_NAMES | set(names))
               or (isinstance(sub, ast.Attribute) and sub.attr.startswith("_")))
        if bad:
            raise ValueError("problem data may use only literals, np, rl and pi: "
                             f"{ast.get_source_segment(source, node)!r}")
    return ast.get_source_segment(source, node)


def evaluate_data(source, params=()):
    """One problem-data expression (text that ``_safe_source`` let through) evaluated with
    the checker's own ``np``, ``rl`` and ``pi``, never a notebook's, and the set's
    per-student `params` (``((name, value), ...)``, see ``# VARIANT``)."""
    import rotlib as rl
    ns = {**dict(params), "np": np, "rl": rl, "pi": math.pi, "nan": math.nan,
          "inf": math.inf, "__builtins__": {}}
    return eval(source, ns)  # noqa: S307


def called_name(call):
    """``check_matrix`` for ``check_matrix(...)`` and ``checks.check_matrix(...)``."""
    return call.func.attr if isinstance(call.func, ast.Attribute) else getattr(call.func, "id", None)


def _names_in(keywords):
    """Every plain name the keyword values read."""
    return {n.id for k in keywords for n in ast.walk(k.value) if isinstance(n, ast.Name)}


def _the_call(body, source):
    """The single checker call of a check cell's code."""
    if len(body) != 1 or not isinstance(body[0], ast.Expr) or not isinstance(body[0].value, ast.Call):
        raise ValueError("a check cell holds exactly one call of a checker")
    call = body[0].value
    name = called_name(call)
    if name not in CHECKERS:
        raise ValueError(f"unknown checker {name!r}; known: {', '.join(sorted(CHECKERS))}")
    if len(call.args) != 1 or any(k.arg is None for k in call.keywords):
        raise ValueError("a checker takes the answer, then keyword arguments only")
    answer = call.args[0]
    if not isinstance(answer, (ast.Name, ast.Attribute)):
        raise ValueError("the answer (first argument) must be a name")
    return name, ast.get_source_segment(source, answer), call.keywords


def plan_check(check_cell_source, params=None, lenient=False):
    """Parse a CHECK cell (``ast``, no execution) into a :class:`CheckPlan`.

    `params` (``{name: value}``) are the set's per-student parameters (a ``# VARIANT``
    cell): problem data may use their names, and the plan evaluates with these values
    (:meth:`CheckPlan.for_params` gives another student's plan). With `lenient`, any name
    is let through (for reading a CHECK cell's answer and checker without its set, as the
    self-check does); such a plan's problem data may not evaluate.

    Raises
    ------
    ValueError
        If the cell is not a ``# CHECK part points`` line followed by one checker call whose
        first argument is a name and whose keyword arguments are plain problem data.
    """
    first, _, code = check_cell_source.partition("\n")
    part, points = _check_line(first)
    try:
        tree = ast.parse(code)
    except SyntaxError as exc:
        raise ValueError(f"check cell of {part!r} does not parse: {exc}") from None
    name, answer, keywords = _the_call(tree.body, code)
    params = dict(params or {})
    names = _names_in(keywords) if lenient else params
    data = {k.arg: _safe_source(k.value, code, names) for k in keywords}
    forbid = ast.literal_eval(data.pop("forbid")) if "forbid" in data else ()
    return CheckPlan(part, points, name, answer, tuple(sorted(data.items())), tuple(forbid),
                     tuple(params.items()))


@dataclass(frozen=True)
class CheckPlan:
    """A parsed CHECK cell: which checker, on which answer, with which problem data."""
    part: str
    points: float
    checker: str
    answer_expr: str
    problem_source: tuple     # ((name, source text), ...) of the problem data
    forbid: tuple = ()
    params: tuple = ()        # ((name, value), ...): one student's numbers (# VARIANT)

    def for_params(self, params):
        """This plan with another student's numbers."""
        from dataclasses import replace
        return replace(self, params=tuple(dict(params).items()))

    @property
    def is_function(self):
        """Is the answer a function tested on hidden inputs?"""
        return CHECKERS[self.checker].is_function

    @property
    def problem(self):
        """The problem data, evaluated here (trusted: it comes from the instructor's source)."""
        return {name: evaluate_data(src, self.params) for name, src in self.problem_source}

    def emit_code(self, hidden_source, marker):
        """Code for the student's kernel printing one line ``marker + JSON`` of the values.

        For a function part the code carries the HIDDEN cell's inputs (never outputs),
        computed here and pickled: the kernel need not run a library function to make them,
        which it may not have (a part with ``forbid=``); without a HIDDEN cell, the checker's
        public inputs.
        """
        checker, problem = CHECKERS[self.checker], self.problem
        options = {"is_function": checker.is_function}
        if checker.is_function:
            inputs = list(checker.inputs(hidden_source, problem))
            options.update(hidden_inputs=pickle.dumps(inputs, protocol=4),
                           call_kwargs=checker.call_kwargs(**problem), unpack=checker.unpack)
        args = ", ".join(f"{k}={v!r}" for k, v in options.items())
        return (f"# rotlib probe for part {self.part}\n"
                "def __rotlib_probe(answer):\n"
                "    ns = {}\n"
                f"    exec({inspect.getsource(_collect)!r}, ns)\n"
                f"    ns['_rotlib_emit'](answer, {marker!r}, {self.part!r}, {args})\n"
                "try:\n"
                f"    __rotlib_probe(lambda: ({self.answer_expr}))\n"
                "except Exception as __rotlib_exc:\n"
                f"    print({marker!r} + '{{\"part\": \"{self.part}\", \"value\": "
                "{\"error\": \"probe failed\"}}')\n"
                "finally:\n"
                "    globals().pop('__rotlib_probe', None)\n")

    def judge(self, emitted_json, hidden_source, student_source=None):
        """The verdict, computed in the grader's process from the emitted values.

        ``emitted_json`` is the text after the marker (``None``: nothing was emitted);
        ``hidden_source`` the instructor's HIDDEN cell (or ``None``); ``student_source``: the
        student's cells that ran before the check, ``[(cell number, source), ...]`` (or one
        source text), whose part of the answer's scope is scanned for this part's forbidden
        functions (see :mod:`.verify`).
        """
        if isinstance(student_source, str):
            student_source = [(None, student_source)]
        stmts = statements(student_source) if student_source and self.forbid else []
        try:
            return verify.judge(CHECKERS[self.checker], emitted_json, hidden_source,
                                self.problem, stmts, self.answer_expr, self.forbid)
        except Exception as exc:  # a bug in a checker must not stop a class's grading
            return Verdict(0.0, f"✘ The check could not be judged ({type(exc).__name__}).",
                           "checker_error")
