"""Late work: a submission's time against its deadline, flagged and optionally penalised.

The deadline is ``--deadline`` for everyone, or a roster's ``deadline`` column per student
(ISO 8601, e.g. ``2027-03-01T23:59`` in the grading machine's time zone, or with an offset,
``2027-03-01T23:59+01:00``). The submission's time is the file's modification time as the
collection left it (an LMS download keeps its upload time in a zip's entries), saved with the
student's result when it is graded. A late submission's status says by how much
(``ok; late by 26.0 h``) and the report counts them; with ``--late-penalty F`` every part loses
the fraction F of its points per started day late (at most all of them).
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


def apply_lateness(results, deadline=None, roster=None, penalty=0.0):
    """`results` with late submissions flagged (and penalised by `penalty` per started day)."""
    roster = roster or {}
    out = dict(results)
    for student, result in results.items():
        text = roster.get(student, {}).get("deadline")
        due = parse_deadline(text, f"roster deadline of {student}") if text else deadline
        when = result.get("submitted")
        if due is None or not when:
            continue
        hours = (datetime.fromisoformat(when) - due).total_seconds() / 3600
        if hours <= 0:
            continue
        r = out[student] = copy.deepcopy(result)
        r["late_hours"] = round(hours, 2)
        r["status"] = f"{r['status']}; late by {hours:.1f} h"
        if penalty > 0:
            keep = max(0.0, 1.0 - penalty * math.ceil(hours / 24))
            for p in r["parts"].values():
                p["points"] = round(p["points"] * keep, 4)
            r["total"] = round(sum(p["points"] for p in r["parts"].values()), 4)
            r.setdefault("problems", []).append(
                f"submitted {hours:.1f} h after the deadline: "
                f"{100 * (1 - keep):.0f} % of the points deducted")
    return out
