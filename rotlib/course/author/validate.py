"""Validate an instructor source before it is released or graded (exercises/FORMAT.md).

A broken check must fail loudly at release time, not zero a class silently at grading time.
:func:`static_errors` reads the source without running anything of it: every ANSWER cell has
complete solution regions, a function part has a HIDDEN cell and a value part has none, every
check call parses (problem data over literals, ``np``, ``rl`` and ``pi`` only), evaluates and
uses only keywords its checker takes, and every HIDDEN input is of the kind the checker is
built for (a rotation matrix where its public inputs are rotations...). :func:`source_errors`
then grades the source itself with the real grader, as if a student had handed in the
solutions: every part must earn its full points. Errors are one line each,
``SET: part PART: reason``.
"""
import difflib
import inspect
import math
import re
from pathlib import Path

import numpy as np

from .format import BEGIN, END, cell_role, load_source, parse_role
from .written import written_role


ROLE_WORDS = ("ANSWER", "CHECK", "HIDDEN", "WRITTEN", "VARIANT")
_FIRST_WORD = re.compile(r"^\s*(?:<!--\s*)?#*\s*([A-Z][A-Z_]{3,})\b")


def role_line_errors(notebook):
    """One line per cell whose first line is a malformed role line: a WRITTEN line without
    its points, a code role without what it needs, or a word close to a role word that is
    none (``WRITEN``: the part would silently not exist)."""
    errors = []
    for number, cell in enumerate(notebook.get("cells", []), start=1):
        source = cell.get("source", "")
        first = ("".join(source) if isinstance(source, list) else source).split("\n", 1)[0]
        m = _FIRST_WORD.match(first)
        if m is None:
            continue
        word = m.group(1)
        after = re.match(r"\s*([A-Za-z_][A-Za-z0-9_]*)", first[m.end():])
        where = f"cell {number}" + (f", part {after.group(1)}" if after else "")
        if word == "WRITTEN":
            if written_role(cell) is None:
                errors.append(f"{where}: malformed WRITTEN line {first.strip()!r} (points "
                              "missing?): write '<!-- WRITTEN part points -->'")
        elif word in ROLE_WORDS[:3] and cell.get("cell_type") == "code":
            try:
                parse_role(first)
            except ValueError as exc:
                errors.append(f"{where}: {exc}")
        elif word not in ROLE_WORDS:
            close = difflib.get_close_matches(word, ROLE_WORDS, n=1, cutoff=0.75)
            if close:
                errors.append(f"{where}: unknown role word {word!r} in "
                              f"{first.strip()!r}: did you mean {close[0]}?")
    return errors


def static_errors(path):
    """Every authoring mistake of the source at `path` found without running it (strings)."""
    import nbformat
    from ..checks import plan_check
    try:
        roles = role_line_errors(nbformat.read(path, as_version=4))
    except (OSError, ValueError) as exc:
        return [f"{Path(path).stem}: not a readable notebook ({exc})"]
    if roles:
        return [f"{Path(path).stem}: {e}" for e in roles]
    try:
        exercise = load_source(path)
    except ValueError as exc:
        return [f"{Path(path).stem}: {exc}"]
    errors = [f"{exercise.name}: {e}" for e in _marker_errors(exercise.notebook.cells)]
    for part in exercise.parts:
        try:
            plan = plan_check(part.check_source, part.params)
            errors += [f"{exercise.name}: part {part.id}: {e}" for e in _plan_errors(plan, part)]
        except ValueError as exc:
            errors.append(f"{exercise.name}: part {part.id}: {exc}")
    return errors


def region_errors(source):
    """What is wrong with the solution regions of an ANSWER cell's `source` ([] if nothing).

    A region is a ``### BEGIN SOLUTION`` line, then a ``### END SOLUTION`` line; regions do
    not nest, and a cell has at least one (else the solution would be handed out).
    """
    errors, open_at, regions = [], None, 0
    for n, line in enumerate(source.splitlines(), start=1):
        marker = line.strip()
        if marker == BEGIN:
            if open_at is not None:
                errors.append(f"{BEGIN} on line {n} inside the region opened on line {open_at}")
            open_at = n
        elif marker == END:
            if open_at is None:
                errors.append(f"{END} on line {n} without a {BEGIN} before it")
            else:
                regions += 1
            open_at = None
    if open_at is not None:
        errors.append(f"{BEGIN} on line {open_at} has no {END} (the rest of the cell "
                      "would be dropped)")
    if not regions and not errors:
        errors.append(f"no solution region ({BEGIN} ... {END}): the release would hand out "
                      "the solution")
    return errors


def _marker_errors(cells):
    """Solution markers: complete in every ANSWER cell, absent from every other cell."""
    errors = []
    for number, cell in enumerate(cells, start=1):
        role = cell_role(cell)
        if role and role.role == "ANSWER":
            errors += [f"part {role.part}: ANSWER cell: {e}" for e in region_errors(cell.source)]
        elif written_role(cell):    # a model answer: the release strips it too
            errors += [f"part {written_role(cell)[0]}: WRITTEN cell: {e}"
                       for e in region_errors(cell.source) if "no solution region" not in e]
        elif any(ln.strip() in (BEGIN, END) for ln in cell.source.splitlines()):
            what = f"the {role.role} cell of part {role.part}" if role else f"cell {number}"
            errors.append(f"{what} has solution markers, but only ANSWER cells are stripped")
    return errors


def _plan_errors(plan, part):
    """A parsed check against its checker: keywords, problem data, HIDDEN cell and inputs."""
    from ..checks import CHECKERS
    checker = CHECKERS[plan.checker]
    errors = _keyword_errors(plan, checker)
    if errors:
        return errors
    try:
        problem = plan.problem
    except Exception as exc:  # noqa: BLE001 -- the instructor's expression, reported
        return [f"the problem data of {plan.checker} does not evaluate "
                f"({type(exc).__name__}: {exc})"]
    if checker.is_function and part.hidden_cell is None:
        return [f"{plan.checker} tests a function: the part needs a '# HIDDEN {part.id}' cell "
                "(else it is graded on the public inputs the students see)"]
    if not checker.is_function and part.hidden_cell is not None:
        return [f"{plan.checker} checks a value: a HIDDEN cell is for function parts only"]
    if checker.is_function:
        try:
            public = checker.public_inputs(**problem)
            checker.call_kwargs(**problem)
        except Exception as exc:  # noqa: BLE001 -- e.g. convention="zxz"
            return [f"{plan.checker} rejects its problem data ({type(exc).__name__}: {exc})"]
        errors += hidden_errors(checker, part.hidden_source, public)
    return errors


def _keyword_errors(plan, checker):
    """Keywords of the check call that its checker does not take, or required ones missing."""
    params = list(inspect.signature(checker.diagnose).parameters.values())
    params = params[3:] if checker.is_function else params[1:]  # (output, x, kw) / (value)
    taken = {p.name for p in params} | {"forbid"}
    given = {name for name, _ in plan.problem_source}
    errors = [f"{plan.checker} takes no keyword {name!r} (it takes: "
              f"{', '.join(sorted(taken))})" for name in sorted(given - taken)]
    if not checker.is_function:
        errors += [f"{plan.checker} needs the keyword {p.name!r}" for p in params
                   if p.default is inspect.Parameter.empty and p.name not in given]
    return errors


def hidden_errors(checker, hidden_source, public):
    """What is wrong with the HIDDEN inputs for `checker` ([] if nothing): each input must be
    of the kind of the checker's own `public` inputs (a rotation where those are all
    rotations, a 3x3 matrix where they are matrices, composition steps where they are
    steps)."""
    from ..checks._kinds import eval_hidden
    try:
        from .variants import hidden_inputs_source
        inputs = eval_hidden(hidden_inputs_source(hidden_source, "validate"))
    except Exception as exc:  # noqa: BLE001 -- the instructor's code, reported
        return [f"the HIDDEN cell fails ({type(exc).__name__}: {exc}); it may use np, rl, pi"]
    if not inputs:
        return ["HIDDEN is an empty list"]
    kind = _input_kind(public)
    return [f"HIDDEN input {i} (counting from 0) {defect}"
            for i, x in enumerate(inputs) if (defect := _defect(kind, x))]


def _input_kind(public):
    """"rotation", "matrix", "transform" or "steps": what all of a checker's public inputs
    are."""
    if all(_defect("rotation", x) is None for x in public):
        return "rotation"
    if all(_defect("matrix", x) is None for x in public):
        return "matrix"
    if all(_defect("transform", x) is None for x in public):
        return "transform"
    return "steps"


def _defect(kind, x):
    """Why input `x` is not of `kind`, or None."""
    from ..checks._core import rotation_defect
    import rotlib as rl
    if kind == "transform":
        return None if rl.is_homogeneous(x) is True else \
            "is not a homogeneous transformation (a 4x4 [[R, d], [0, 1]], R a rotation)"
    if kind == "steps":
        try:
            rl.compose(x)
        except Exception as exc:  # noqa: BLE001
            return f"is not a list of (axis, angle, frame) steps ({type(exc).__name__}: {exc})"
        return None
    try:
        M = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return "is not a 3x3 matrix"
    if M.shape != (3, 3):
        return f"is not a 3x3 matrix (shape {M.shape})"
    if kind == "rotation":
        if not np.all(np.isfinite(M)):
            return "is not a rotation matrix (it holds NaN or infinity)"
        defect = rotation_defect(M)
        return f"is not a rotation matrix ({defect})" if defect else None
    return None


def source_errors(name, path, marks):
    """Parts of the source that its own grading (`marks`, ``{part: (points, max, message)}``
    or a status string when it could not be graded) does not give full points."""
    if isinstance(marks, str):
        return [f"{name}: the source could not be graded ({marks})"]
    return [f"{name}: part {part}: the instructor source earns {_num(got)} / {_num(full)}, "
            f"not full marks: {message}"
            for part, (got, full, message) in marks.items() if not math.isclose(got, full)]


def _num(x):
    return f"{x:g}"
