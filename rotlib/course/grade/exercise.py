"""The instructor's side of a set, as the grader needs it: parts, checks, hidden inputs."""
import hashlib
from pathlib import Path

from ..execute.notebook import Part
from .options import UsageError


class ExerciseSet:
    """The instructor's side of a set, as the grader needs it."""

    def __init__(self, name, parts, source_bytes):
        self.name, self.parts = name, parts
        self.digest = hashlib.sha256(source_bytes).hexdigest()

    @property
    def max_points(self):
        """The points of all parts."""
        return sum(p.points for p in self.parts)


def load_set(name, source=None):
    """The parts of set `name` (from `source`, or ``exercises/source/NAME.ipynb``)."""
    from ..author import format as fmt
    from ..checks import plan_check
    from ..release.write import ROOT, release_cell_id
    path = Path(source) if source else ROOT / "source" / f"{name}.ipynb"
    if not path.is_file():
        raise UsageError(f"unknown exercise set {name!r} (no {path})")
    try:
        exercise = fmt.load_source(path)
        plans = [plan_check(p.check_source) for p in exercise.parts]
    except ValueError as exc:
        raise UsageError(f"exercise set {name!r} is malformed: {exc}") from None
    cells = exercise.notebook.cells

    def as_released(cell):  # the id and source this cell has in the student's notebook
        index = next(i for i, c in enumerate(cells) if c is cell)
        return {"id": release_cell_id(exercise.name, index, cell), "source": cell.source}

    parts = [Part(p.id, p.points, as_released(p.answer_cell), as_released(p.check_cell),
                            p.hidden_source, plan) for p, plan in zip(exercise.parts, plans)]
    return ExerciseSet(name, parts, path.read_bytes())


