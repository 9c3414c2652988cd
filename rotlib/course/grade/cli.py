"""Grade a folder of submitted notebooks: grades.csv and one feedback file per student.

``python -m rotlib.course grade NAME SUBMISSIONS --out OUTDIR`` grades every
``SUBMISSIONS/<student>.ipynb`` against the instructor's source of set NAME. Each submission
runs under nbval in its own scratch folder (:mod:`rotlib.course.execute`: what runs, and the
containment); the kernel only prints the student's values, and every point is decided in the
grader's process by the part's checker (:mod:`rotlib.course.grade.verdict`).

Results are saved in ``OUTDIR/.grades/`` as each student finishes, keyed by the submission's
content, the set's source and the options: an interrupted run, rerun, grades only what is
missing. ``--gradescope`` grades one submission the way Gradescope's ``run_autograder`` does
and writes its ``results.json``.
"""
import os
import sys
from pathlib import Path

from .classroom import grade_all
from .exercise import load_set
from .options import CELL_TIMEOUT, NOTEBOOK_TIMEOUT, Options, UsageError
from .submissions import shard, submissions_in


def add_arguments(parser):
    """The ``grade`` subcommand's arguments."""
    parser.add_argument("name", help="exercise set (exercises/source/NAME.ipynb)")
    parser.add_argument("submissions", nargs="?", help="folder of <student>.ipynb files")
    parser.add_argument("--out", help="output folder (created): grades.csv, feedback/")
    parser.add_argument("--jobs", type=int, default=2 * (os.cpu_count() or 1),
                        help="submissions graded in parallel (default: twice the number of "
                             "cores: a submission spends most of its time waiting)")
    parser.add_argument("--cell-timeout", type=float, default=CELL_TIMEOUT,
                        help=f"seconds a cell may run (default {CELL_TIMEOUT:g})")
    parser.add_argument("--timeout", type=float, default=NOTEBOOK_TIMEOUT,
                        help=f"seconds a whole notebook may run (default {NOTEBOOK_TIMEOUT:g})")
    parser.add_argument("--source", help="instructor notebook to use instead of the set's")
    parser.add_argument("--gradescope", action="store_true",
                        help="grade the one notebook in --submission-dir, write --results")
    parser.add_argument("--shard", metavar="K/N",
                        help="grade only the K-th of N shares of the class (split by a hash "
                             "of the student id), e.g. on machine 2 of 4: --shard 2/4")
    parser.add_argument("--submission-dir", default="/autograder/submission",
                        help="with --gradescope: where the submission is")
    parser.add_argument("--results", default="/autograder/results/results.json",
                        help="with --gradescope: the results.json to write")
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``grade``: exit status 0 when the run completed."""
    from . import gradescope  # the one-submission mode of Gradescope's autograder
    try:
        exercise = load_set(args.name, args.source)
        if args.gradescope:
            return gradescope.run(args, exercise)
        if not args.submissions or not args.out:
            raise UsageError("give SUBMISSIONS and --out (or --gradescope)")
        files = shard(submissions_in(args.submissions), args.shard)
    except UsageError as exc:
        print(f"grade: {exc}", file=sys.stderr)
        return 2
    options = Options(args.cell_timeout, args.timeout)
    return 0 if grade_all(exercise, files, Path(args.out), options, args.jobs) else 130


