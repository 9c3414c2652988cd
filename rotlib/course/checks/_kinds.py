"""The two kinds of checker: a value part and a function part (tested on hidden inputs)."""
import ast
import linecache
import math
import sys
from collections import Counter

import numpy as np

from . import _collect, ladders
from ..author.variants import literal
from ._core import (Raised, Verdict, correct, decode, parse_emitted, raised_name, register,
                    wrong)

RETURNS_NONE = Verdict(0.0, "✘ Not answered yet. Your function returns None for every input. "
                             "Hint: fill in its body and end it with return (a function that "
                             "only prints returns None).", "not_answered")

NOT_EVALUATED = Verdict(0.0, "✘ Your answer could not be evaluated: nothing was reported "
                             "(did an earlier cell fail or hang?).", "not_evaluated")


GENERIC = {None, "wrong", "not_finite", "raised", "singular_unhandled", "half_turn_unhandled",
           "not_a_rotation", "not_evaluated"}
"""Mistakes that a function failing only in the singular cases makes there (or in any exactly
singular one): then the singular case is the news. A named mistake (an axis not normalized,
the other branch) is named instead, whichever cases show it, so that the self-check's public
inputs and the grader's hidden ones give the same diagnosis."""


def eval_hidden(hidden_source):
    """The inputs that the instructor's HIDDEN cell assigns to ``HIDDEN``."""
    import rotlib as rl
    ns = {"np": np, "rl": rl, "pi": math.pi, "nan": math.nan, "inf": math.inf}
    exec(hidden_source, ns)  # trusted: the instructor's own source
    return list(ns["HIDDEN"])


class ValueChecker:
    """A part whose answer is a value (number, matrix, angles); ``diagnose(value, **problem)``."""
    is_function = False

    def __init__(self, diagnose, name=None):
        self.diagnose = diagnose
        self.name = name or diagnose.__name__.replace("diagnose_", "check_")
        self.__doc__ = diagnose.__doc__

    def collect_args(self, problem, hidden_source):
        """Keyword arguments of the collector: a value needs none."""
        return {}

    def judge(self, emitted_json, hidden_source, problem):
        """Verdict on the emitted JSON (``None``: nothing was emitted)."""
        data = parse_emitted(emitted_json)
        if data is None or "value" not in data:
            return NOT_EVALUATED
        return self.diagnose(decode(data["value"]), **problem)

    def __call__(self, answer, **problem):
        """The self-check: print one feedback line, never raise (``forbid``: see verify)."""
        problem = problem_as_written(self.name, problem, sys._getframe(1))
        forbid = problem.pop("forbid", ())
        _report(self, answer, problem, forbid)


class FunctionChecker(ValueChecker):
    """A part whose answer is a function, called on inputs the student does not see.

    ``diagnose_case(output, x, kwargs, **problem)`` judges one call; ``public_inputs(**problem)``
    are the self-check's inputs; ``call_kwargs(**problem)`` the keyword sets each input is
    called with (``handles_errors``: ``diagnose_case`` judges exceptions itself);
    ``describe_case(x, kwargs, **problem)`` gives ``(text, category)``: the kind of input, named
    in the feedback when a call on it fails ("theta = pi", with "on branch -1" if only that
    call failed; never its values), and ``None``, ``"singular"`` or ``"near"`` (singular
    cases are described by ``singular_text(**problem)``, and named by ``singular_code``);
    ``unpack``: call ``f(*x)``.
    """
    is_function = True

    def __init__(self, diagnose_case, public_inputs, singular_text=lambda **p: "",
                 describe_case=lambda x, kw, **p: (None, None), call_kwargs=lambda **p: [{}],
                 unpack=False, handles_errors=False, name=None,
                 singular_code="singular_unhandled"):
        super().__init__(diagnose_case, name)
        self.singular_code = singular_code
        self.handles_errors = handles_errors
        self.public_inputs, self.describe_case = public_inputs, describe_case
        self.singular_text, self.call_kwargs, self.unpack = singular_text, call_kwargs, unpack

    def inputs(self, hidden_source, problem):
        """The hidden inputs if given, else the public (self-check) ones."""
        return eval_hidden(hidden_source) if hidden_source else self.public_inputs(**problem)

    def hidden_source(self, hidden_source, problem):
        """The HIDDEN cell to send to the kernel (the public inputs as a literal if none)."""
        return hidden_source or f"HIDDEN = {literal(self.public_inputs(**problem))}\n"

    def collect_args(self, problem, hidden_source):
        """Inputs, keyword sets and unpacking for the collector."""
        return {"inputs": self.inputs(hidden_source, problem),
                "call_kwargs": self.call_kwargs(**problem), "unpack": self.unpack}

    def judge(self, emitted_json, hidden_source, problem):
        """Verdict on the function's emitted outputs: the fraction of cases that pass."""
        data = parse_emitted(emitted_json)
        if data is None:
            return NOT_EVALUATED
        if "outputs" not in data:
            value = decode(data.get("value"))
            if value is None or isinstance(value, Raised):
                return self.diagnose(value, None, {}, **problem)
            return wrong("wrong_shape", "expected a function")
        cases = [(x, kw) for x in self.inputs(hidden_source, problem)
                 for kw in self.call_kwargs(**problem)]
        outputs = decode(data["outputs"])
        if len(outputs) != len(cases):
            return NOT_EVALUATED
        if all(out is None for out in outputs):
            return RETURNS_NONE
        verdicts = [self._case(out, x, kw, problem) for out, (x, kw) in zip(outputs, cases)]
        kinds = [self.describe_case(x, kw, **problem) for x, kw in cases]
        calls = [_call_text(kw) for _, kw in cases]
        return self._aggregate(verdicts, kinds, calls, self.singular_text(**problem))

    def _case(self, output, x, kw, problem):
        """The verdict on one call: an exception is a mistake of its own."""
        if isinstance(output, Raised) and output.text == _collect.OUT_OF_TIME:
            return wrong("too_slow", f"{_collect.PART_BUDGET:g}")
        if isinstance(output, Raised) and not self.handles_errors:
            timeout = output.text.startswith("TimeoutError")
            return wrong("timeout") if timeout else wrong("raised", raised_name(output.text))
        return self.diagnose(output, x, kw, **problem)

    def _aggregate(self, verdicts, kinds, calls, singular_text):
        """One verdict for all cases: score = fraction passed, the dominant mistake named, and
        the kinds of the failing cases (never their values)."""
        n_ok = sum(v.score == 1.0 for v in verdicts)
        if n_ok == len(verdicts):
            return correct(f"All {len(verdicts)} test cases pass"
                           + (", singular ones included." if any(c for _, c in kinds) else "."))
        failed = [(v, kind) for v, kind in zip(verdicts, kinds) if v.score < 1.0]
        slow = [v for v, _ in failed if v.mistake in ("too_slow", "timeout")]
        if slow:   # the cases not run say nothing of the answer: time is the news
            verdict = next((v for v in slow if v.mistake == "timeout"), slow[0])   # a hang first
        else:
            counts = Counter(v.mistake for v, _ in failed)
            code = max(counts, key=lambda c: (counts[c] - 0.5 * (c in GENERIC), c or ""))
            verdict = next(v for v, _ in failed if v.mistake == code)
            if n_ok and all(category for _, (_, category) in failed) and (code in GENERIC or any(
                    c == "singular" and v.mistake in GENERIC for v, (_, c) in failed)):
                verdict = wrong(self.singular_code, singular_text)
        names = _failing_kinds(verdicts, kinds, calls)
        head = f"{n_ok} of {len(verdicts)} test cases pass" + \
            (f" (failing: {'; '.join(names)})" if names else "")
        return Verdict(n_ok / len(verdicts), f"✘ {head}. {verdict.message[2:]}", verdict.mistake)


def _call_text(kw):
    """How a call's keyword arguments read in the feedback: ``{"branch": -1}`` -> "branch -1"."""
    return ", ".join(f"{k} {v}" for k, v in kw.items())


def _failing_kinds(verdicts, kinds, calls):
    """The kinds of the failing cases, in order, each with the calls that failed on it
    unless all did: "theta = 0", "theta = pi on branch -1"."""
    failing, tried = {}, {}
    for v, (text, _), call in zip(verdicts, kinds, calls):
        if text:
            tried.setdefault(text, set()).add(call)
            if v.score < 1.0:
                failing.setdefault(text, []).append(call)
    return [text if set(bad) == tried[text] or not any(bad) else
            f"{text} on {' and '.join(dict.fromkeys(bad))}" for text, bad in failing.items()]


def problem_as_written(name, problem, frame):
    """The problem data of a CHECK call evaluated again from the cell's own text, with the
    checker's ``np``, ``rl`` and ``pi`` as the grader does, so that a student's scratch
    ``pi = 3.14`` cannot change the problem. ``frame`` is the caller's; a keyword keeps the
    value passed when the text is not at hand (a call from a script) or is not plain data."""
    from .plan import _safe_source, called_name, evaluate_data
    source = "".join(linecache.getlines(frame.f_code.co_filename))
    try:
        calls = [node for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Call)
                 and called_name(node) == name and node.lineno <= frame.f_lineno <= node.end_lineno]
    except (SyntaxError, ValueError):
        return problem
    if len(calls) != 1:
        return problem
    written = dict(problem)
    for keyword in calls[0].keywords:
        if keyword.arg in problem:
            try:
                written[keyword.arg] = evaluate_data(_safe_source(keyword.value, source))
            except Exception:   # not plain problem data: keep what the notebook passed
                pass
    return written


def _report(checker, answer, problem, forbid):
    """Print the verdict of the self-check; a bug in a checker must not reach the student."""
    from . import hints, lesson, selfcheck
    failed = hints.answer_failed(selfcheck.current_cell())
    if failed:
        print(wrong("answer_cell_failed", failed).message + "\n", end="", flush=True)
        return
    try:
        verdict = selfcheck.self_check(checker, answer, problem, forbid)
        verdict = ladders.climb(verdict, checker.name, problem.get("convention"))
        verdict = lesson.lesson_verdict(verdict, checker.name, selfcheck.current_cell())
    except Exception as exc:  # pragma: no cover - a checker bug, reported, not raised
        verdict = selfcheck.checker_failed(exc)
    print(verdict.message + "\n", end="", flush=True)   # one write: one stream output


def value_checker(diagnose):
    """Decorator: register ``diagnose_x`` as the value checker ``check_x``."""
    return register(ValueChecker(diagnose))


def function_checker(**options):
    """Decorator: register ``diagnose_x`` (one case) as the function checker ``check_x``."""
    return lambda diagnose: register(FunctionChecker(diagnose, **options))
