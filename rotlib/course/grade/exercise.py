"""The instructor's side of a set, as the grader needs it: parts, checks, hidden inputs.

A set with a ``# VARIANT`` cell (:mod:`..author.variants`) is graded per student:
:meth:`ExerciseSet.for_student` gives the parts with that student's numbers, drawn again
from the id and the class secret; without a secret every student has the public numbers.
"""
import dataclasses
import hashlib
from pathlib import Path

from ..author import variants
from ..author.written import written_parts
from ..execute.notebook import Part
from .options import UsageError


class ExerciseSet:
    """The instructor's side of a set, as the grader needs it."""

    def __init__(self, name, parts, source_bytes, variant_source=None, secret=None,
                 written=()):
        self.name, self.parts, self.written = name, parts, list(written)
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

    def params(self, student):
        """The numbers of `student` (the public ones without a secret)."""
        who = student if self.secret is not None else variants.GENERIC
        return variants.draw(self.variant_source, self.name, who, self.secret)

    def for_student(self, student):
        """This set as `student` is graded on it (itself when the set has no variants)."""
        if not self.has_variants:
            return self
        return self.with_params(self.params(student))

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
    from ..release.write import ROOT, release_cell_id
    path = Path(source) if source else ROOT / "source" / f"{name}.ipynb"
    if not path.is_file():
        raise UsageError(f"unknown exercise set {name!r} (no {path})")
    try:
        exercise = fmt.load_source(path)
        variant = variants.variant_source(exercise.notebook)
        public = variants.draw(variant, name)
        plans = [plan_check(p.check_source, public) for p in exercise.parts]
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
    return ExerciseSet(name, parts, path.read_bytes(), variant, secret, written)
