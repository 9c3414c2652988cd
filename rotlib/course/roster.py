"""The class list: a CSV with a ``student`` column (the ids submissions are named by) and
optional columns (``name``, ``email``, ``section``, LMS ids...), read by release and grade."""
import csv


def read_roster(path):
    """``{student: row}`` of the roster CSV at `path`, in file order.

    Raises
    ------
    ValueError
        If the file cannot be read or has no ``student`` column.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f)
            if "student" not in (reader.fieldnames or []):
                raise ValueError(f"{path}: a roster needs a 'student' column")
            return {row["student"].strip(): {k: (v or "").strip() for k, v in row.items() if k}
                    for row in reader if (row.get("student") or "").strip()}
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror}") from None
