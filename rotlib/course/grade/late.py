"""Late work: a submission's upload time against its deadline, flagged and penalised.

The deadline is the set's (``--deadline``, or ``deadline`` in the class's ``class.toml``),
a roster's ``deadline`` column per student, or a per-student extension of ``class.toml``
(ISO 8601, e.g. ``2027-03-01T23:59`` in the grading machine's time zone, or with an offset,
``2027-03-01T23:59+01:00``). The submission's time is its upload time: the zip entry's time
of an LMS download (kept when the member is extracted), else the file's modification time as
the collection left it. Canvas's ``LATE`` in a file name counts as one day late only where
there is no upload time or no deadline to compare (Canvas sets it against its own due date,
which knows neither the class's extensions nor its grace period). Lateness is its
own columns of ``grades.csv`` (``late_hours``, ``penalty``), not status text; with a penalty
F every part loses the fraction F of its points per started day after the grace period, at
most the cap.
"""
import copy
import math
from datetime import datetime, timezone

from .options import UsageError


def parse_deadline(text, where="--deadline"):
    """The deadline `text` (ISO 8601) as an aware datetime (local time if no offset)."""
    try:
        moment = datetime.fromisoformat(text.strip())
    except ValueError:
        raise UsageError(f"{where}: {text!r} is not a date and time like 2027-03-01T23:59") from None
    return moment if moment.tzinfo else moment.astimezone()


def submitted_at(path):
    """The modification time of `path`, as ISO 8601 in UTC (None if it cannot be read)."""
    try:
        return datetime.fromtimestamp(path.lstat().st_mtime, timezone.utc).isoformat()
    except (OSError, ValueError):
        return None


def apply_lateness(results, deadline=None, roster=None, penalty=0.0, grace_hours=0.0, cap=1.0,
                   extensions=None):
    """`results` with late submissions flagged (and penalised by `penalty` per started day).

    A student's deadline is their entry in `extensions`, else the roster's ``deadline``
    column, else `deadline`. A submission is late when its upload time is more than
    `grace_hours` after it, or, with no upload time or no deadline, when the LMS marked it
    late (Canvas's ``LATE`` in the file name: one started day). At most the fraction `cap` of the points is lost.
    The lateness is its own fields (``late_hours``, ``penalty``: points deducted), not status.
    """
    roster, extensions = roster or {}, extensions or {}
    out = dict(results)
    for student, result in results.items():
        text = extensions.get(student) or roster.get(student, {}).get("deadline")
        due = parse_deadline(text, f"deadline of {student}") if text else deadline
        when = result.get("submitted")
        hours = (datetime.fromisoformat(when) - due).total_seconds() / 3600 \
            if due is not None and when else None
        # the upload time against this student's deadline decides (it knows the extension
        # and the grace); the LMS's marker, set against the LMS's own due date, only when
        # there is no upload time or no deadline to compare it with
        marked = hours is None and bool(result.get("late_marker"))
        if not marked and (hours is None or hours <= grace_hours):
            continue
        hours = max(hours or 0.0, 0.0)
        r = out[student] = copy.deepcopy(result)
        r["late_hours"] = round(hours, 2)
        days = max(math.ceil(max(hours - grace_hours, 0.0) / 24), 1)
        keep = 1.0 - min(penalty * days, cap) if penalty > 0 else 1.0
        before = r["total"]
        for p in r["parts"].values():
            p["points"] = round(p["points"] * keep, 4)
        r["total"] = round(sum(p["points"] for p in r["parts"].values()), 4)
        r["penalty"] = round(before - r["total"], 4)
        told = f"{hours:.1f} h after the deadline" if hours > 0 else "late (the LMS says so)"
        r.setdefault("problems", []).append(
            f"submitted {told}: {100 * (1 - keep):.0f} % of the points deducted"
            if keep < 1 else f"submitted {told}")
    return out
