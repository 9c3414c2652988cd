"""``grades.csv``: the grade table.

The contract's columns come first (``student``, one per part, ``total``, ``max``,
``status``); in a run with a deadline, then the late work's own columns, to sort by:
``submitted`` (the upload time), ``late_hours``, ``penalty`` (points deducted for lateness)
and ``final`` (the points that count, equal to ``total``).
"""
import csv
import os

from .escape import cell
from .feedback import num

LATE_COLUMNS = ("submitted", "late_hours", "penalty", "final")


def write_csv(path, ids, results, late=False):
    """``grades.csv``: student, one column per part (`ids`, in order), total, max, status,
    and with `late` then submitted, late_hours, penalty, final."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["student", *ids, "total", "max", "status",
                      *(LATE_COLUMNS if late else ())])
        for r in sorted(results, key=lambda r: r["student"]):
            out.writerow([cell(r["student"]),
                          *(num(r["parts"][i]["points"]) for i in ids), num(r["total"]),
                          num(r["max"]), cell(r["status"], limit=200),
                          *(_late_cells(r) if late else ())])
    os.replace(tmp, path)


def _late_cells(r):
    return [cell(r.get("submitted") or ""),
            "" if r.get("late_hours") is None else num(r["late_hours"]),
            num(r.get("penalty") or 0), num(r["total"])]
