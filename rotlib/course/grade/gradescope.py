"""Gradescope's autograder: grade ``/autograder/submission/*.ipynb``, write results.json.

Gradescope runs ``run_autograder`` (see ``exercises/gradescope/``) with the student's files
in ``/autograder/submission``; the results file is written by :mod:`..report.gradescope`.
The set's own checks (:mod:`.trust`) are left to ``release`` and to the class run: in a fresh
container each submission would pay for grading the source again.
"""
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from ..report.gradescope import pending_written, results_json
from .classroom import grade_all
from .options import Options
from .submissions import SYMLINK, Found, pick_in_folder
from .verdict import grader_error, is_grader_error, not_graded

NO_SID = ("no student id (sid) in submission_metadata.json, and this set draws per-student "
          "numbers: fill in each student's Student ID in Gradescope's roster (the ids of the "
          "release roster), then regrade")


def run(args, exercise):
    """``grade NAME --gradescope``: grade one submission, write ``args.results``; exit 3 on a
    grader error. The submission is picked as in a student's folder (the notebook named like
    the set, else the largest); a symbolic link is not followed."""
    start = time.monotonic()
    skipped = []
    folder = Path(args.submission_dir)
    path, _, status = pick_in_folder(folder, exercise.name, skipped) if folder.is_dir() and \
        not folder.is_symlink() else (None, None, SYMLINK if folder.is_symlink() else None)
    for line in skipped:
        print(f"grade: skipped {line}", file=sys.stderr)
    student, missing = _student_id(folder, exercise)
    if missing:
        result = grader_error(exercise, "submission", missing)
    elif path is None:
        result = not_graded(exercise, student,
                            status if status == SYMLINK else "no notebook submitted")
    else:
        with tempfile.TemporaryDirectory(prefix="rotlib-gradescope-") as tmp:
            subs, out = Path(tmp) / "submissions", Path(tmp) / "out"
            subs.mkdir()
            shutil.copyfile(path, subs / "submission.ipynb")
            found = Found(files={student: subs / "submission.ipynb"})
            options = Options(args.cell_timeout, args.timeout)
            results = grade_all(exercise, found, out, options, 1) or {}
        result = results.get(student) or not_graded(exercise, student, "interrupted")
    results_path = Path(args.results)
    results_path.parent.mkdir(parents=True, exist_ok=True)
    graded_file = path.relative_to(folder).as_posix() if path is not None and skipped else None
    data = results_json(result, time.monotonic() - start, args.visibility, graded_file)
    results_path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    pending = sum(points for _, points in pending_written(result))
    print(f"grade: {result['total']:g} / {result['max']:g} ({result['status']})"
          + (f", and {pending:g} points of written parts pending manual grading" if pending
             else "") + f"; wrote {results_path}", file=sys.stderr)
    return 3 if is_grader_error(result) else 0


def _student_id(submission_dir, exercise):
    """``(id, problem)``: the id a set with per-student numbers draws them from, Gradescope's
    ``submission_metadata.json`` (beside the submission folder) ``sid``, the student id the
    course roster gives Gradescope. A blank or missing ``sid`` is a problem (a grader error:
    numbers drawn for another id, such as the e-mail's name, were never released). Without
    per-student numbers the id does not matter: "submission"."""
    if not (exercise.has_variants and exercise.secret is not None):
        return "submission", None
    meta = Path(submission_dir).parent / "submission_metadata.json"
    try:
        sid = str(json.loads(meta.read_text(encoding="utf-8"))["users"][0].get("sid")
                  or "").strip()
    except (OSError, ValueError, KeyError, IndexError, TypeError, AttributeError):
        sid = ""
    if not sid:
        print(f"grade: {NO_SID}", file=sys.stderr)
        return "submission", NO_SID
    print(f"grade: student {sid!r} (from {meta.name}): graded on their own numbers",
          file=sys.stderr)
    return sid, None
