"""Written parts in the grades: marks in the gradebook, ``written.csv`` for a spreadsheet.

Each result of a set with WRITTEN parts carries ``result["written"] = {part: {"text",
"max"}}`` (collected from the submission when it was graded). The teacher's points and
comments live in the gradebook (``mark`` in the browser writes them there), each with the
answer it was given for: a resubmission with a new answer is pending again. At the end of
every run:

- ``OUTDIR/written.csv`` (``student, part, answer, points, comment``) is written from the
  gradebook; a copy filled in by a spreadsheet comes back with ``--manual FILE`` (or edited
  in place). It may be UTF-8, with or without a byte-order mark, or Windows' cp1252. An
  import fills what is not marked yet; it never changes or erases a stored point or comment
  silently: such rows are listed and applied only with ``--overwrite``;
- each written part gets its points and the comment as its feedback; without points the part
  is "awaiting your teacher's grade" (0).
"""
import copy
import csv
import io
import os
import sys
import unicodedata

from ..report.escape import cell
from .options import UsageError

COLUMNS = ("student", "part", "answer", "points", "comment")
AWAITING = "Awaiting your teacher's grade."
MAX_CELL = 12_000   # a written answer is at most 10,000 characters (author.written)
ENCODINGS = ("utf-8-sig", "cp1252")
"""What a spreadsheet saves a CSV as: UTF-8 (Excel adds a byte-order mark), or cp1252."""


def parse_points(text):
    """Points as a teacher types them: ``1.5`` or ``1,5`` (a decimal comma); None if blank."""
    text = str(text).strip()
    if not text:
        return None
    try:
        return float(text.replace(",", "."))
    except ValueError:
        raise ValueError(f"points {text!r} is not a number (e.g. 1.5 or 1,5)") from None


def decode_csv(path):
    """The text of the CSV at `path`, in the first of :data:`ENCODINGS` that reads it."""
    try:
        data = open(path, "rb").read()
    except OSError as exc:
        raise UsageError(f"cannot read {path}: {exc.strerror}") from None
    for encoding in ENCODINGS:
        try:
            return data.decode(encoding)
        except UnicodeDecodeError:
            continue
    raise UsageError(f"{path} is neither UTF-8 nor cp1252: save it as 'CSV UTF-8'")


def read_manual(path):
    """``{(student, part): (answer, points or None, comment)}`` of a filled-in written.csv."""
    text = decode_csv(path)
    try:   # a European spreadsheet saves with semicolons, some with tabs
        dialect = csv.Sniffer().sniff(text.split("\n", 1)[0], delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    reader = csv.DictReader(io.StringIO(text, newline=""), dialect=dialect)
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise UsageError(f"{path}: missing column(s) {', '.join(missing)} "
                         f"(needed: {', '.join(COLUMNS)})")
    rows = {}
    for line, row in enumerate(reader, start=2):
        row = {k: (v or "").strip() for k, v in row.items() if k}
        try:
            points = parse_points(row["points"])
        except ValueError as exc:
            raise UsageError(f"{path}, line {line}: {exc}") from None
        rows[(row["student"], row["part"])] = (row["answer"], points, row["comment"])
    return rows


def same_answer(a, b):
    """Are `a` and `b` the same answer, as a spreadsheet round trip leaves text (one line,
    the formula guard, Unicode normalisation)?"""
    def norm(text):
        text = cell(unicodedata.normalize("NFC", text or ""), MAX_CELL)
        return text[1:] if text.startswith("'") else text

    def as_cp1252(text):   # what a spreadsheet saving as cp1252 leaves of θ or −: "?"
        return text.encode("cp1252", "replace").decode("cp1252")
    return norm(a) in (norm(b), as_cp1252(norm(b)))


def import_marks(book, set_name, results, rows, overwrite=False, where="written.csv"):
    """Store the points and comments of `rows` (:func:`read_manual`'s form) for the current
    answers of `results`; return the lines of what was not applied (needs `overwrite`)."""
    stored = book.written(set_name)
    held, skipped, applied = [], [], 0
    for (student, part), (answer, points, comment) in sorted(rows.items()):
        current = ((results.get(student) or {}).get("written") or {}).get(part)
        if current is None or not same_answer(answer, current["text"]):
            if points is not None or comment:   # not this submission's answer: never applied
                skipped.append(f"{student}, {part}")
            continue
        old_answer, old_points, old_comment = stored.get((student, part), (None, None, ""))
        if old_answer is None or not same_answer(old_answer, current["text"]):
            old_points, old_comment = None, ""
        if (points, comment) == (old_points, old_comment or ""):
            continue
        erases = (old_points is not None and points != old_points) or \
            (old_comment and comment != old_comment)
        if erases and not overwrite:
            held.append(f"{student}, {part}: {_mark(old_points, old_comment)} -> "
                        f"{_mark(points, comment)}")
            continue
        book.mark(set_name, student, part, current["text"], points, comment)
        applied += 1
    if applied or skipped:
        print(f"grade: {where}: {applied} mark(s) applied", file=sys.stderr)
    if skipped:
        print(f"grade: {where}: {len(skipped)} mark(s) not applied: the answer in the file is "
              "not the student's current answer (an old copy, a resubmission, or the answer "
              "column edited or emptied):", file=sys.stderr)
        for line in skipped:
            print(f"  {line}", file=sys.stderr)
    if held:
        print(f"grade: {where}: {len(held)} stored mark(s) not changed (give --overwrite to "
              "apply them):", file=sys.stderr)
        for line in held:
            print(f"  {line}", file=sys.stderr)
    return held


def _mark(points, comment):
    shown = "no points" if points is None else f"{points:g} points"
    return shown + (f", comment {comment[:40]!r}" if comment else "")


def current_marks(book, set_name, results):
    """The stored marks that are for each student's current answer (the others are old)."""
    out = {}
    for (student, part), (answer, points, comment) in book.written(set_name).items():
        current = ((results.get(student) or {}).get("written") or {}).get(part)
        if current is not None and same_answer(answer, current["text"]):
            out[(student, part)] = (answer, points, comment)
    return out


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
                                    "notes": [], "written": True,
                                    "pending": points is None and not empty}
        result["total"] = round(sum(p["points"] for p in result["parts"].values()), 4)
        result["max"] = round(sum(p["max"] for p in result["parts"].values()), 4)
    return out


def write_written_csv(outdir, results, marks):
    """``written.csv``: one row per student and written part, with the marks of `marks`
    (:func:`current_marks`' form); nothing is written for a set without written parts."""
    path = outdir / "written.csv"
    rows = []
    for student in sorted(results):
        for pid, w in (results[student].get("written") or {}).items():
            _, points, comment = marks.get((student, pid), (None, None, ""))
            rows.append([student, pid, w["text"], "" if points is None else f"{points:g}",
                         comment or ""])
    if not rows:
        return
    tmp = outdir / ".written.csv.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows([[cell(v, limit=MAX_CELL) for v in row] for row in rows])
    os.replace(tmp, path)
