"""The instructor's side of a set, as the grader needs it: parts, checks, hidden inputs.

A set with a ``# VARIANT`` cell (:mod:`..author.variants`) is graded per student:
:meth:`ExerciseSet.for_student` gives the parts with that student's numbers, drawn again
from the id and the class secret; without a secret every student has the public numbers.
"""
import dataclasses
import hashlib
import json
from pathlib import Path

from ..author import variants
from ..author.written import written_parts
from .graded import Part
from .options import UsageError


class ExerciseSet:
    """The instructor's side of a set, as the grader needs it.

    `marks` are what tells a notebook of this set from one of another (:func:`set_of`): for
    this set and every other known set, ``(name, cell ids, part ids)``.
    """

    def __init__(self, name, parts, source_bytes, marks=(), variant_source=None, secret=None,
                 written=()):
        self.name, self.parts, self.marks = name, parts, list(marks)
        self.written = list(written)
        self.variant_source, self.secret = variant_source, secret
        digest = hashlib.sha256(source_bytes)
        if secret is not None:  # other numbers, other grades: part of every result's key
            digest.update(b"\0secret\0" + hashlib.sha256(secret).digest())
        self.digest = digest.hexdigest()

    @property
    def max_points(self):
        """The points of all parts."""
        return sum(p.points for p in self.parts)

    @property
    def has_variants(self):
        """Does the set draw per-student numbers?"""
        return self.variant_source is not None

    numbers_of = None
    """The id whose numbers every submission is graded on (:meth:`numbered_for`), if fixed."""

    def params(self, student):
        """The numbers of `student` (the public ones without a secret)."""
        who = student if self.secret is not None else variants.GENERIC
        return variants.draw(self.variant_source, self.name, who, self.secret)

    def for_student(self, student):
        """This set as `student` is graded on it (itself when the set has no variants): on
        their own numbers, or those of :attr:`numbers_of` when set."""
        if not self.has_variants:
            return self
        return self.with_params(self.params(self.numbers_of or student))

    def numbered_for(self, who):
        """This set graded on the numbers of `who` whoever the student (the id a copy was
        released for; :data:`~..author.variants.GENERIC`: the public numbers)."""
        clone = ExerciseSet.__new__(ExerciseSet)
        clone.__dict__.update(self.__dict__)
        clone.numbers_of = who
        return clone

    def with_params(self, params):
        """This set with the numbers `params` in every check."""
        clone = ExerciseSet.__new__(ExerciseSet)
        clone.__dict__.update(self.__dict__)
        clone.parts = [dataclasses.replace(p, plan=p.plan.for_params(params)) for p in self.parts]
        return clone


def load_set(name, source=None, secret=None):
    """The parts of set `name` (from `source`, or ``exercises/source/NAME.ipynb``), for a
    class with the given `secret` (bytes, or None)."""
    from ..author import format as fmt
    from ..checks import plan_check
    from ..author.format import EXERCISES, release_cell_id, source_path
    path = source_path(name, source)
    if not path.is_file():
        raise UsageError(f"unknown exercise set {name!r} (no {path})")
    try:
        exercise = fmt.load_source(path)
        variant = variants.variant_source(exercise.notebook)
        plans = [plan_check(p.check_source, p.params) for p in exercise.parts]
        written = written_parts(exercise.notebook)
    except ValueError as exc:
        raise UsageError(f"exercise set {name!r} is malformed: {exc}") from None
    cells = exercise.notebook.cells

    def as_released(cell):  # the id and source this cell has in the student's notebook
        index = next(i for i, c in enumerate(cells) if c is cell)
        return {"id": release_cell_id(exercise.name, index, cell), "source": cell.source}

    parts = [Part(p.id, p.points, as_released(p.answer_cell), as_released(p.check_cell),
                  variants.hidden_inputs_source(p.hidden_source, name, secret), plan)
             for p, plan in zip(exercise.parts, plans)]
    ids = {release_cell_id(exercise.name, i, c) for i, c in enumerate(cells)}
    marks = [(name, ids, {p.id for p in parts}), *_other_sets(EXERCISES / "source", name)]
    return ExerciseSet(name, parts, path.read_bytes(), marks, variant, secret, written)


def _other_sets(folder, name):
    """``(name, cell ids, part ids)`` of the other sets in `folder` (read as plain JSON)."""
    from ..author.format import announced_role
    out = []
    for path in sorted(folder.glob("*.ipynb")):
        if path.stem == name:
            continue
        try:
            cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        except (OSError, ValueError, KeyError):
            continue
        ids = {c["id"] for c in cells if c.get("id")}
        roles = (announced_role(_first_line(c)) for c in cells if c.get("cell_type") == "code")
        out.append((path.stem, ids, {r[1] for r in roles if r}))
    return out


def _first_line(cell):
    src = cell.get("source", "")
    return ("".join(src) if isinstance(src, list) else str(src)).split("\n", 1)[0]


def set_of(nb, exercise):
    """The set a submitted notebook belongs to: ``exercise.name``, another known set's name,
    or ``""`` if no part of any set is recognisable.

    Each cell votes for the sets its ``metadata.rotlib.set``, its id and its role line name
    (students may delete any of them); this set wins ties, and needs one vote at least.
    """
    from ..author.format import announced_role
    votes = {name: 0 for name, _, _ in exercise.marks}
    for cell in nb.cells:
        meta = cell.get("metadata", {}).get("rotlib")
        claimed = meta.get("set") if isinstance(meta, dict) else None
        role = announced_role(_first_line(cell)) if cell.get("cell_type") == "code" else None
        for name, ids, parts in exercise.marks:
            votes[name] += ((claimed == name) + (cell.get("id") in ids)
                            + bool(role and role[1] in parts))
    best = max(votes, key=lambda n: (votes[n], n == exercise.name))
    return exercise.name if votes[exercise.name] and best == exercise.name else (
        best if votes[best] else "")


