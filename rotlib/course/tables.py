"""The teacher's CSV files: the roster, overrides, hand-graded written answers.

One reader for all of them: UTF-8 (a byte-order mark from Excel is fine), a header row with
the required columns, values stripped of surrounding spaces.
"""
import csv


def read_rows(path, required):
    """The rows of the CSV at `path` as dicts, with their line numbers: ``[(line, row)]``.

    Raises
    ------
    ValueError
        If the file cannot be read or lacks one of the `required` columns.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f)
            missing = [c for c in required if c not in (reader.fieldnames or [])]
            if missing:
                raise ValueError(f"{path}: missing column(s) {', '.join(missing)} "
                                 f"(needed: {', '.join(required)})")
            return [(line, {k: (v or "").strip() for k, v in row.items() if k})
                    for line, row in enumerate(reader, start=2)]
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror}") from None


def read_roster(path):
    """``{student: row}`` of a roster (a ``student`` column, other columns optional)."""
    return {row["student"]: row for _, row in read_rows(path, ("student",)) if row["student"]}
