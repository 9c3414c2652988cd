"""Gradescope's autograder: grade ``/autograder/submission/*.ipynb``, write results.json.

Gradescope runs ``run_autograder`` (see ``exercises/gradescope/``) with the student's files
in ``/autograder/submission``; the results file is written by :mod:`..report.gradescope`.
"""
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from ..report.gradescope import results_json
from .classroom import grade_all
from .options import Options
from .submissions import submissions_in


def pick_submission(folder, set_name=""):
    """``(notebook, how many were submitted)`` in `folder`: the one named like the set, else
    the largest (``(None, 0)`` if none)."""
    found = [p for p in Path(folder).rglob("*") if p.suffix.lower() == ".ipynb"
             and ".ipynb_checkpoints" not in p.parts and p.is_file()]
    found.sort(key=lambda p: (p.stem.lower() != set_name.lower(), -p.stat().st_size, str(p)))
    return (found[0], len(found)) if found else (None, 0)


def run(args, exercise):
    """``grade NAME --gradescope``: grade one submission, write ``args.results``."""
    start = time.monotonic()
    path, count = pick_submission(args.submission_dir, exercise.name)
    with tempfile.TemporaryDirectory(prefix="rotlib-gradescope-") as tmp:
        subs, out = Path(tmp) / "submissions", Path(tmp) / "out"
        subs.mkdir()
        if path is None:
            (subs / "submission.ipynb").write_bytes(b"")
        else:
            shutil.copyfile(path, subs / "submission.ipynb")
        options = Options(args.cell_timeout, args.timeout)
        grade_all(exercise, submissions_in(subs), out, options, 1)
        saved = json.loads((out / ".grades" / "submission.json").read_text(encoding="utf-8"))
    result = saved["result"]
    if path is None:
        result["status"] = "no notebook submitted"
    results = Path(args.results)
    results.parent.mkdir(parents=True, exist_ok=True)
    graded_file = path.relative_to(args.submission_dir).as_posix() if count > 1 else None
    data = results_json(result, time.monotonic() - start, args.visibility, graded_file)
    results.write_text(json.dumps(data, indent=2), encoding="utf-8")
    print(f"grade: {result['total']:g} / {result['max']:g} ({result['status']}); "
          f"wrote {results}", file=sys.stderr)
    return 0
