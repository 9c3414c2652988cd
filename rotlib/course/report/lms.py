"""Gradebook import files for learning-management systems, and a spreadsheet-ready table.

- ``canvas.csv``: the layout of Canvas's gradebook export, which its import reads back:
  ``Student, ID, SIS User ID, SIS Login ID, Section`` then one column per assignment, and a
  ``Points Possible`` row first. Canvas needs one of Student / ID / SIS User ID, plus SIS Login
  ID and Section (Canvas guides, "How do I import grades in the Gradebook?").
- ``moodle.csv``: Moodle's CSV grade import maps one identifier column to a user field
  ("Identify user by": email address, username or ID number) and one column to the grade
  item, a second one to its feedback (Moodle docs, "Grade import").
- ``grades-excel.csv``: ``grades.csv`` in UTF-8 with a byte-order mark, which Excel needs to
  show "José" rather than "JosÃ©".

Optional roster columns fill the identities: ``name``, ``email``, ``canvas_id``,
``sis_user_id``, ``sis_login_id``, ``section``. Canvas's user id from a bulk download's file
names (``smithjohn_12345_...``) fills ``ID`` when the roster has none; without either, the
student id stands in as ``SIS Login ID``.
"""
import csv
import os

from .escape import cell
from .feedback import num

FORMATS = ("canvas", "moodle")


def _write(path, rows, encoding="utf-8"):
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="", encoding=encoding) as f:
        csv.writer(f).writerows([[cell(v) for v in row] for row in rows])
    os.replace(tmp, path)


def _points_line(result):
    """``part points/max`` per part and the status: the one-line feedback an LMS shows."""
    parts = "; ".join(f"{pid} {num(p['points'])}/{num(p['max'])}"
                      for pid, p in result["parts"].items())
    status = str(result["status"]).replace("\n", " ")
    return parts + ("" if status == "ok" else f" ({status})")


def canvas_rows(results, assignment, roster=None):
    """The rows of ``canvas.csv``."""
    roster = roster or {}
    maximum = next((r["max"] for r in results), 0)
    rows = [["Student", "ID", "SIS User ID", "SIS Login ID", "Section", assignment],
            ["Points Possible", "", "", "", "", num(maximum)]]
    for r in sorted(results, key=lambda r: r["student"]):
        who = roster.get(r["student"], {})
        canvas_id = who.get("canvas_id") or r.get("lms_id") or ""
        login = who.get("sis_login_id") or ("" if canvas_id else r["student"])
        rows.append([who.get("name") or r["student"], canvas_id, who.get("sis_user_id", ""),
                     login, who.get("section", ""), num(r["total"])])
    return rows


def moodle_rows(results, assignment, roster=None):
    """The rows of ``moodle.csv``."""
    roster = roster or {}
    rows = [["ID number", "Email address", assignment, f"{assignment} feedback"]]
    for r in sorted(results, key=lambda r: r["student"]):
        who = roster.get(r["student"], {})
        rows.append([who.get("id_number") or r["student"], who.get("email", ""),
                     num(r["total"]), _points_line(r)])
    return rows


def write_lms_files(outdir, results, formats, assignment, roster=None):
    """Write the gradebook file of each of `formats` (``canvas``, ``moodle``) in `outdir`."""
    builders = {"canvas": canvas_rows, "moodle": moodle_rows}
    for name in formats:
        _write(outdir / f"{name}.csv", builders[name](results, assignment, roster))


def write_excel_copy(outdir):
    """``grades-excel.csv``: ``grades.csv`` with a UTF-8 byte-order mark."""
    tmp = outdir / ".grades-excel.csv.tmp"
    tmp.write_bytes(b"\xef\xbb\xbf" + (outdir / "grades.csv").read_bytes())
    os.replace(tmp, outdir / "grades-excel.csv")
