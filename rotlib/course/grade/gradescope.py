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


def pick_submission(folder):
    """The submitted notebook in `folder`: the only ``.ipynb``, or the largest of several."""
    found = sorted(Path(folder).rglob("*.ipynb"), key=lambda p: (-p.stat().st_size, str(p)))
    found = [p for p in found if ".ipynb_checkpoints" not in p.parts]
    return found[0] if found else None


def run(args, exercise):
    """``grade NAME --gradescope``: grade one submission, write ``args.results``."""
    start = time.monotonic()
    path = pick_submission(args.submission_dir)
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
    results.write_text(json.dumps(results_json(result, time.monotonic() - start), indent=2),
                       encoding="utf-8")
    print(f"grade: {result['total']:g} / {result['max']:g} ({result['status']}); "
          f"wrote {results}", file=sys.stderr)
    return 0
