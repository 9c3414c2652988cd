"""Read an instructor source notebook (see exercises/FORMAT.md) and strip its solutions.

>>> role = parse_role("# CHECK compose_fixed 2")
>>> role.role, role.part, role.points
('CHECK', 'compose_fixed', 2.0)
"""
import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

EXERCISES = Path(__file__).resolve().parents[3] / "exercises"
"""The course's exercises folder: ``source/`` (instructor notebooks) and ``release/``."""


def source_path(name, source=None):
    """The instructor notebook of set `name`: `source` if given, else ``source/NAME.ipynb``."""
    return Path(source) if source else EXERCISES / "source" / f"{name}.ipynb"


def release_cell_id(set_name, index, cell):
    """The release id of a source cell: its own id, or one derived from its place if none."""
    if cell.get("id"):
        return cell["id"]
    return hashlib.sha1(f"{set_name}:{index}".encode()).hexdigest()[:12]

ROLE_LINE = re.compile(r"^#\s*(ANSWER|CHECK|HIDDEN)\s+([a-z][a-z0-9_]*)(?:\s+(\d+(?:\.\d+)?))?\s*$")
# What a role line announces, read leniently (any identifier, anything after it): how the
# grader recognises a student's possibly edited copy; parse_role validates the teacher's.
_ROLE_PREFIX = re.compile(r"\s*#\s*(ANSWER|CHECK|HIDDEN)\s+([A-Za-z_][A-Za-z0-9_]*)")
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
PLACEHOLDER = "...  # YOUR CODE HERE"


@dataclass(frozen=True)
class Role:
    """The role of a code cell: ``ANSWER``, ``CHECK`` (with points) or ``HIDDEN``, for a part."""
    role: str
    part: str
    points: float | None = None


def parse_role(first_line):
    """The :class:`Role` announced by a cell's first line, or ``None`` for an ordinary cell.

    Raises
    ------
    ValueError
        If the line starts like a role but is malformed (no part, CHECK without points).
    """
    line = first_line.strip()
    m = ROLE_LINE.match(line)
    if m is None:
        if re.match(r"^#\s*(ANSWER|CHECK|HIDDEN)\b", line):
            raise ValueError(f"malformed role line {line!r}: '# ANSWER part', "
                             "'# CHECK part points' or '# HIDDEN part'")
        return None
    role, part, points = m.groups()
    if (role == "CHECK") != (points is not None):
        raise ValueError(f"{line!r}: points go on the CHECK line, and only there")
    return Role(role, part, float(points) if points else None)


def announced_role(first_line):
    """``(role, part)`` that a first line announces, leniently (no validation), or None.

    For cells the grader did not write: ``"# CHECK zyz"`` without its points still announces
    ``("CHECK", "zyz")``.
    """
    m = _ROLE_PREFIX.match(first_line)
    return m.groups() if m else None


def cell_role(cell):
    """The :class:`Role` of a notebook cell (``None`` for markdown and ordinary cells)."""
    if cell.get("cell_type") != "code":
        return None
    return parse_role(cell.get("source", "").split("\n", 1)[0])


@dataclass
class Part:
    """One graded part: its cells in the source, and their sources."""
    id: str
    points: float = 0.0
    answer_cell: dict | None = None
    check_cell: dict | None = None
    hidden_cell: dict | None = None
    params: dict = field(default_factory=dict)   # the set's public numbers (# VARIANT)

    @property
    def check_source(self):
        return self.check_cell["source"]

    @property
    def hidden_source(self):
        """The HIDDEN cell's code without its role line, or ``None``."""
        return self.hidden_cell["source"].split("\n", 1)[1] if self.hidden_cell else None

    @property
    def answer_source(self):
        return self.answer_cell["source"]


@dataclass
class ExerciseSet:
    """An instructor source: its name (file stem), notebook and parts in order."""
    name: str
    notebook: dict
    parts: list = field(default_factory=list)

    @property
    def max_points(self):
        return sum(p.points for p in self.parts)

    def part(self, part_id):
        return next(p for p in self.parts if p.id == part_id)


def _attach(parts, role, cell):
    """Record ``cell`` as the ``role`` cell of its part, checking the format's rules."""
    part = parts.setdefault(role.part, Part(role.part))
    slot = {"ANSWER": "answer_cell", "CHECK": "check_cell", "HIDDEN": "hidden_cell"}[role.role]
    if getattr(part, slot) is not None:
        raise ValueError(f"part {role.part!r} has two {role.role} cells")
    if role.role == "CHECK":
        if part.answer_cell is None:
            raise ValueError(f"the CHECK cell of {role.part!r} comes before its ANSWER cell")
        part.points = role.points
    setattr(part, slot, cell)


def load_source(path):
    """Read and validate ``exercises/source/NAME.ipynb`` into an :class:`ExerciseSet`.

    Raises
    ------
    ValueError
        If a part lacks its ANSWER or CHECK cell, has two of one, or a role line is malformed.
    """
    import nbformat
    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    parts = {}
    for cell in nb.cells:
        role = cell_role(cell)
        if role:
            _attach(parts, role, cell)
    for part in parts.values():
        if part.answer_cell is None or part.check_cell is None:
            raise ValueError(f"{path.name}: part {part.id!r} needs an ANSWER and a CHECK cell")
    from .variants import draw, variant_source
    try:
        public = draw(variant_source(nb), path.stem)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 -- the instructor's code, reported
        raise ValueError(f"{path.name}: the VARIANT cell fails ({type(exc).__name__}: {exc}); "
                         "it may use np, rl, pi and variant_rng") from None
    for part in parts.values():
        part.params = public
    return ExerciseSet(path.stem, nb, list(parts.values()))


def solution_lines(source):
    """The lines between the solution markers (the instructor's solution)."""
    inside, lines = False, []
    for line in source.splitlines():
        if line.strip() in (BEGIN, END):
            inside = line.strip() == BEGIN
        elif inside:
            lines.append(line)
    return lines


def _indent(line):
    return len(line) - len(line.lstrip())


def _is_code(line):
    """A line that does something: not blank, not a comment, not a one-line docstring."""
    text = line.strip()
    return bool(text) and not text.startswith(("#", '"' * 3, "'" * 3))


def strip_solution(source):
    """``source`` with every solution block removed (FORMAT.md).

    Where a block leaves the enclosing Python block with nothing but comments (a function
    body), a ``...  # YOUR CODE HERE`` placeholder takes its place, at the block's indentation.
    """
    lines, out, inside = source.splitlines(), [], False
    for i, line in enumerate(lines):
        if line.strip() == BEGIN:
            inside, depth, start = True, _indent(line), len(out)
        elif line.strip() == END:
            inside = False
            if depth and not _has_code_around(out, lines[i + 1:], depth):
                out.insert(start, " " * depth + PLACEHOLDER)
        elif not inside:
            out.append(line)
    return "\n".join(out).rstrip("\n")


def _has_code_around(before, after, depth):
    """Is there code at indentation >= ``depth`` in the block around a removed solution?"""
    for seq in (reversed(before), after):
        for line in seq:
            if _is_code(line) and _indent(line) < depth:
                break
            if _is_code(line):
                return True
    return False
