"""Written parts in the grades: ``written.csv`` for the teacher, ``--manual`` merged back.

Each result of a set with WRITTEN parts carries ``result["written"] = {part: {"text",
"max"}}`` (collected from the submission when it was graded). At the end of every run:

- ``OUTDIR/written.csv`` (``student, part, answer, points, comment``) is written for the
  teacher to fill in, in place or as a copy given with ``--manual FILE``; the points and
  comments in it (and in the ``--manual`` file, which wins) are kept for every answer that did
  not change (a resubmission with a new answer gets an empty row again), so they count in
  every later run, with ``--manual`` or without;
- each written part gets its points and the comment as its feedback; without points the part
  is "awaiting your teacher's grade" (0).
"""
import copy
import csv
import os

from ..report.escape import cell
from ..tables import read_rows
from .options import UsageError

COLUMNS = ("student", "part", "answer", "points", "comment")
AWAITING = "Awaiting your teacher's grade."
MAX_CELL = 12_000   # a written answer is at most 10,000 characters (author.written)


def read_manual(path):
    """``{(student, part): (answer, points or None, comment)}`` of a filled-in written.csv."""
    try:
        table = read_rows(path, COLUMNS)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows = {}
    for line, row in table:
        try:
            points = float(row["points"]) if row["points"] else None
        except ValueError:
            raise UsageError(f"{path}, line {line}: points {row['points']!r} "
                             "is not a number") from None
        rows[(row["student"], row["part"])] = (row["answer"], points, row["comment"])
    return rows


def apply_manual(results, manual):
    """`results` with their written parts as parts (new dicts), points from `manual`."""
    known = next((r["written"] for r in results.values() if r.get("written")), {})
    blank = {pid: {"text": "", "max": w["max"]} for pid, w in known.items()}
    out = {}
    for student, result in results.items():
        written = result.get("written") or blank   # an unreadable or ungraded notebook
        if not written:
            out[student] = result
            continue
        result = out[student] = copy.deepcopy(result)
        for pid, w in written.items():
            _, points, comment = manual.get((student, pid), (None, None, ""))
            if points is not None and not 0 <= points <= w["max"]:
                raise UsageError(f"manual: {student}, {pid}: {points:g} points is outside "
                                 f"0 to {w['max']:g}")
            empty = not w["text"].strip()   # (not `blank`: that is every later row's default)
            message = comment or ("Not answered." if empty else AWAITING)
            if points is not None and not comment:
                message = "Graded by your teacher."
            result["parts"][pid] = {"points": points or 0.0, "max": w["max"], "message": message,
                                    "mistake": "not_answered" if empty and points is None else None,
                                    "notes": [], "written": True}
        result["total"] = round(sum(p["points"] for p in result["parts"].values()), 4)
        result["max"] = round(sum(p["max"] for p in result["parts"].values()), 4)
    return out


def write_written_csv(outdir, results, given=None):
    """``written.csv``: one row per student and written part, keeping the teacher's points
    and comments for answers that did not change: those already in it, and those of `given`
    (a ``--manual`` file, which wins). Returns what the file now holds (:func:`read_manual`'s
    form), the hand grades of this run."""
    path = outdir / "written.csv"
    kept = read_manual(path) if path.is_file() else {}
    kept.update(given or {})
    rows = []
    for student in sorted(results):
        for pid, w in (results[student].get("written") or {}).items():
            answer, points, comment = kept.get((student, pid), (None, None, ""))
            same = answer is not None and cell(answer, MAX_CELL) == cell(w["text"], MAX_CELL)
            rows.append([student, pid, w["text"], "" if not same or points is None
                         else f"{points:g}", comment if same else ""])
    if not rows:
        return {}
    tmp = outdir / ".written.csv.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows([[cell(v, limit=MAX_CELL) for v in row] for row in rows])
    os.replace(tmp, path)
    return {(s, pid): (answer, float(points) if points else None, comment)
            for s, pid, answer, points, comment in rows}
