"""Per-student numbers: a set's ``# VARIANT`` cell, drawn from the student id and a secret.

A source may hold one code cell whose first line is ``# VARIANT``. Its code assigns the
problem's parameters from a ``numpy.random.Generator``::

    # VARIANT
    from rotlib.course.author.variants import variant_rng
    rng = variant_rng("composition")     # the public numbers in the instructor's own run
    alpha = round(float(rng.uniform(0.2, 1.4)), 3)
    axis = str(rng.choice(["x", "y", "z"]))

CHECK cells use these names in their problem data (``steps=[(axis, alpha, "fixed")]``),
answers compute from them, and HIDDEN cells may draw from ``rng`` too. Who draws with which
seed:

- the student of id S in a class with secret K: ``seed(set, S, K)``. ``release --roster R
  --secret K`` writes S's notebook with these numbers; ``grade --secret K`` draws them again
  from the id, so nothing about the numbers travels with the submission;
- everyone else (the generic release for self-study, a grade run without ``--secret``, the
  instructor's own run of the source through :func:`variant_rng`): the set's public numbers;
- HIDDEN inputs that use ``rng``: drawn once per class from a seed of their own domain
  (``seed(set, "", K, domain="hidden")``), so the public source does not reveal the graded
  inputs when a secret is used, and no student id (not even ``hidden``) draws the same
  stream: the two kinds of seed hash different labels.

A student's copy says whose numbers it holds: its numbers cell's ``metadata.rotlib.student``
(:func:`released_for`), which ``grade`` checks against the id the file name gives.

The secret is a file kept outside the repository (any bytes; 32 random bytes will do:
``python -c "import secrets; print(secrets.token_hex(32))" > ~/course-secret``).
"""
import contextlib
import contextvars
import io
import hashlib
import math
import types
from pathlib import Path

import numpy as np

VARIANT_LINE = "# VARIANT"
GENERIC = "(generic)"
"""The 'student' whose numbers the generic release and ungraded self-study show."""


def is_variant_cell(cell):
    """Is `cell` the source's ``# VARIANT`` cell?"""
    source = cell.get("source", "")
    source = "".join(source) if isinstance(source, list) else source
    return cell.get("cell_type") == "code" and source.split("\n", 1)[0].strip() == VARIANT_LINE


def variant_source(notebook):
    """The code of the notebook's VARIANT cell without its first line, or ``None``.

    Raises
    ------
    ValueError
        If there are two VARIANT cells.
    """
    cells = [c for c in notebook.get("cells", []) if is_variant_cell(c)]
    if len(cells) > 1:
        raise ValueError("a set has at most one # VARIANT cell")
    return cells[0]["source"].split("\n", 1)[1] if cells else None


DOMAINS = ("variant", "hidden")
"""What a seed is for: a student's numbers, or the class's hidden inputs (never the same)."""


def seed(set_name, who=GENERIC, secret=None, domain="variant"):
    """The 128-bit seed of `who`'s numbers in `set_name` (with the class `secret`, bytes);
    `domain` ``"hidden"`` for the hidden inputs.

    >>> seed("s", "hidden") != seed("s", "", domain="hidden")
    True
    """
    if domain not in DOMAINS:
        raise ValueError(f"domain is one of {DOMAINS}, not {domain!r}")
    h = hashlib.sha256(b"rotlib-" + domain.encode() + b"\0" + set_name.encode() + b"\0"
                       + str(who).encode())
    if secret is not None and who != GENERIC:
        h.update(b"\0" + hashlib.sha256(secret).digest())
    return int.from_bytes(h.digest()[:16], "big")


_DRAWING = contextvars.ContextVar("rotlib_variant_rng", default=None)


def variant_rng(set_name, who=GENERIC, secret=None):
    """The generator a VARIANT (or HIDDEN) cell draws from.

    In the source, ``rng = variant_rng("composition")`` in the VARIANT cell gives the
    instructor's own run the public numbers; while :func:`draw` runs that cell for a
    student, the same call returns that student's generator."""
    drawing = _DRAWING.get()
    return drawing if drawing is not None else np.random.default_rng(seed(set_name, who, secret))


def _namespace(rng):
    import rotlib as rl
    return {"np": np, "rl": rl, "pi": math.pi, "math": math, "rng": rng}


def _plain(value):
    """A drawn value as plain Python (numbers, strings, lists, arrays kept as arrays)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return type(value)(_plain(v) for v in value)
    return value


def draw(source, set_name, student=GENERIC, secret=None):
    """The parameters (``{name: value}``, in assignment order) the VARIANT code draws for
    `student` (trusted: the instructor's source)."""
    if source is None:
        return {}
    rng = variant_rng(set_name, student, secret)
    ns = _namespace(rng)
    base = set(ns) | {"__builtins__", "variant_rng"}
    token = _DRAWING.set(rng)
    try:
        with contextlib.redirect_stdout(io.StringIO()):   # the cell may print its numbers
            exec(source, ns)  # noqa: S102 -- the instructor's own code
    finally:
        _DRAWING.reset(token)
    return {k: _plain(v) for k, v in ns.items() if k not in base and not k.startswith("_")
            and not (callable(v) or isinstance(v, (types.ModuleType, np.random.Generator)))}


def hidden_inputs_source(hidden_source, set_name, secret=None):
    """A HIDDEN cell that draws from ``rng``, evaluated once per class and written back as
    literals (the grader sends the student's kernel inputs, never a seed); a cell that does
    not use ``rng`` comes back as it is."""
    if hidden_source is None or "rng" not in hidden_source:
        return hidden_source
    ns = _namespace(np.random.default_rng(seed(set_name, "", secret, domain="hidden")))
    exec(hidden_source, ns)  # noqa: S102 -- the instructor's own code
    return f"HIDDEN = {literal(list(ns['HIDDEN']))}\n"


def literal(value):
    """Python source that rebuilds ``value`` exactly (arrays, lists, tuples, floats)."""
    if isinstance(value, np.ndarray):
        return f"np.array({literal(value.tolist())})"
    if isinstance(value, (list, tuple)):
        items = ", ".join(literal(v) for v in value)
        return f"({items},)" if isinstance(value, tuple) else f"[{items}]"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def params_cell_source(params, student=GENERIC):
    """The student's copy of the VARIANT cell: their numbers as plain assignments."""
    who = ("the generic copy, for self-study" if student == GENERIC
           else f"the numbers of {student}")
    lines = [f"# Your numbers ({who}): the checks use them; do not change them"]
    lines += [f"{name} = {literal(value) if not isinstance(value, str) else repr(value)}"
              for name, value in params.items()]
    shown = ", ".join(f"{name} = {{{name}!r}}" for name in params)
    return "\n".join(lines + [f'print(f"{shown}")'])


def released_for(notebook):
    """The student id a released copy was written for (its numbers cell's metadata), or
    None (the generic copy, or the metadata deleted)."""
    for cell in notebook.get("cells", []):
        meta = cell.get("metadata", {}).get("rotlib")
        if isinstance(meta, dict) and meta.get("role") == "VARIANT" and meta.get("student"):
            return str(meta["student"])
    return None


def read_secret(path, project=None):
    """The class secret in file `path` (bytes, stripped).

    Raises
    ------
    ValueError
        If the file is missing, empty, or inside `project` (the secret must stay out of the
        repository that students may see).
    """
    path = Path(path)
    if project is not None:
        real, top = path.resolve(), Path(project).resolve()
        if real == top or top in real.parents:
            raise ValueError(f"the secret {path} is inside the course repository: keep it "
                             "outside (students may see the repository)")
    try:
        data = path.read_bytes().strip()
    except OSError as exc:
        raise ValueError(f"cannot read the secret {path}: {exc.strerror}") from None
    if not data:
        raise ValueError(f"the secret {path} is empty")
    return data
