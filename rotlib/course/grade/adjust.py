"""A teacher's overrides (``--adjust adjust.csv``), applied to the results last.

``adjust.csv`` has the columns ``student``, ``part``, ``points`` and ``reason``: the part's
points are replaced (0 to the part's maximum), the total follows, and the student's feedback
says what changed and why. Adjustments are applied on every run and never saved with the
graded results, so editing the file and running ``grade`` (or ``merge``) again regrades
nothing and applies the new file.
"""
import copy

from ..tables import read_rows
from .options import UsageError

COLUMNS = ("student", "part", "points", "reason")


def read_adjustments(path):
    """The rows of `path` as ``[(student, part, points, reason)]``, validated for form."""
    try:
        table = read_rows(path, COLUMNS)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows = []
    for line, row in table:
        try:
            points = float(row["points"])
        except ValueError:
            raise UsageError(f"{path}, line {line}: points {row['points']!r} "
                             "is not a number") from None
        rows.append((row["student"], row["part"], points, row["reason"]))
    return rows


def check_adjustments(rows, students, part_max):
    """Refuse rows naming an unknown student or part, or points outside [0, the maximum].

    Parameters
    ----------
    rows : list of (student, part, points, reason)
    students : collection of str
        The students with a result (or about to be graded).
    part_max : dict
        ``{part id: maximum points}``.

    Raises
    ------
    UsageError
        Naming the first bad row.
    """
    for student, part, points, _ in rows:
        if student not in students:
            raise UsageError(f"adjust: no submission of student {student!r}")
        if part not in part_max:
            raise UsageError(f"adjust: {student}: no part {part!r} (parts: {', '.join(part_max)})")
        if not 0 <= points <= part_max[part]:
            raise UsageError(f"adjust: {student}, {part}: {points:g} points is outside "
                             f"0 to {part_max[part]:g}")


def apply_adjustments(results, rows):
    """`results` ({student: result}) with `rows` applied, as new dicts (the saved ones stay).

    Raises
    ------
    UsageError
        From :func:`check_adjustments`.
    """
    if results:
        some = next(iter(results.values()))
        check_adjustments(rows, results, {pid: p["max"] for pid, p in some["parts"].items()})
    adjusted = dict(results)
    for student, part, points, reason in rows:
        result = adjusted[student] = copy.deepcopy(adjusted[student])
        p = result["parts"][part]
        before = p["points"]
        p["points"] = points
        p.setdefault("notes", []).append(
            f"Adjusted by your teacher from {before:g} to {points:g} points"
            + (f": {reason}" if reason else "") + ".")
        result.setdefault("adjustments", []).append(
            {"part": part, "from": before, "to": points, "reason": reason})
        result["total"] = round(sum(q["points"] for q in result["parts"].values()), 4)
    return adjusted
