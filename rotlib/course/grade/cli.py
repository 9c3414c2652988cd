"""Grade a folder of submitted notebooks: grades.csv and one feedback file per student.

``python -m rotlib.course grade NAME SUBMISSIONS --out OUTDIR`` grades every
``SUBMISSIONS/<student>.ipynb`` against the instructor's source of set NAME. Each submission
runs with nbclient in its own scratch folder (:mod:`rotlib.course.execute`: what runs, and the
containment); the kernel only prints the student's values, and every point is decided in the
grader's process by the part's checker (:mod:`rotlib.course.grade.verdict`).

Results are stored in the gradebook (``OUTDIR/gradebook.sqlite``, or the class folder's with
``--class CLASSDIR``, whose ``class.toml`` gives the roster, secret, deadline and late policy:
:mod:`.classdir`) as each student finishes, keyed by the submission's content, the set's
source and the options: an interrupted run, rerun, grades only what is missing (``--regrade
ID ...`` or ``--force`` grade again). A failure of the grader or the
machine is not a grade: its row says ``grader error: ...``, it is not saved, and the command
exits 3. ``--gradescope`` grades one submission the way Gradescope's ``run_autograder`` does
and writes its ``results.json``.

Before grading, the set is checked (:mod:`rotlib.course.grade.trust`): a set whose release is
out of date, or whose own source does not earn full marks, is refused (``--force``: graded
anyway, with a warning).
"""
import os
import sys
from pathlib import Path

from ..execute import isolation
from ..report.gradescope import VISIBILITIES
from .adjust import check_adjustments
from .classroom import grade_all
from .exercise import load_set
from . import classdir
from .gradebook import Gradebook
from .options import CELL_TIMEOUT, GRADER_VERSION, NOTEBOOK_TIMEOUT, Options, UsageError
from .outputs import OutputOptions, add_output_arguments
from .submissions import apply_roster, shard, submissions_folder, submissions_in
from .verdict import is_grader_error

EXIT_REFUSED, EXIT_USAGE, EXIT_GRADER_ERROR, EXIT_INTERRUPTED = 1, 2, 3, 130


def add_arguments(parser):
    """The ``grade`` subcommand's arguments."""
    parser.add_argument("name", help="exercise set (exercises/source/NAME.ipynb)")
    parser.add_argument("submissions", nargs="?",
                        help="folder of <student>.ipynb files or <student>/ folders, or an "
                             "LMS bulk-download .zip")
    parser.add_argument("--out", help="output folder (created): grades.csv, feedback/")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="submissions graded in parallel (default: the number of cores)")
    parser.add_argument("--sandbox", choices=["bwrap", "container"], default="bwrap",
                        help="isolation of the kernels: bubblewrap (default), or 'container' "
                             "when each submission runs in a container of its own")
    parser.add_argument("--unsafe", action="store_true",
                        help="run the kernels without a sandbox (notebooks you trust only)")
    parser.add_argument("--cell-timeout", type=float, default=CELL_TIMEOUT,
                        help=f"CPU seconds a cell may use (default {CELL_TIMEOUT:g})")
    parser.add_argument("--timeout", type=float, default=NOTEBOOK_TIMEOUT,
                        help=f"CPU seconds a whole notebook may use (default {NOTEBOOK_TIMEOUT:g})")
    parser.add_argument("--source", help="instructor notebook to use instead of the set's")
    parser.add_argument("--roster", metavar="FILE",
                        help="CSV with a 'student' column: a row 'no submission' for each "
                             "student on it without one")
    parser.add_argument("--regrade", nargs="+", metavar="ID", default=[],
                        help="grade these students again even if their result is saved")
    parser.add_argument("--force", action="store_true",
                        help="grade everyone again, and grade even a set that fails its "
                             "checks (out-of-date release, source without full marks)")
    parser.add_argument("--id-pattern", metavar="REGEX",
                        help="student id from each file or folder name: a regular expression "
                             "with a named group (?P<id>...) (default: the file stem, or the "
                             "Canvas/Moodle rule)")
    parser.add_argument("--secret", help="the class secret (a file outside the repository) "
                                         "that per-student numbers are drawn with")
    parser.add_argument("--gradescope", action="store_true",
                        help="grade the one notebook in --submission-dir, write --results")
    parser.add_argument("--shard", metavar="K/N",
                        help="grade only the K-th of N shares of the class (split by a hash "
                             "of the student id), e.g. on machine 2 of 4: --shard 2/4")
    parser.add_argument("--submission-dir", default="/autograder/submission",
                        help="with --gradescope: where the submission is")
    parser.add_argument("--results", default="/autograder/results/results.json",
                        help="with --gradescope: the results.json to write")
    parser.add_argument("--visibility", default="visible", choices=VISIBILITIES,
                        help="with --gradescope: when students see the part tests")
    add_output_arguments(parser)
    classdir.add_class_argument(parser)
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``grade``: 0 when the run completed, 3 if some rows are grader errors."""
    from . import gradescope  # the one-submission mode of Gradescope's autograder
    from .trust import set_problems
    try:
        isolation.choose(getattr(args, "sandbox", None), getattr(args, "unsafe", False))
    except isolation.Unavailable as exc:
        print(f"grade: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        klass = classdir.load(args.classdir) if args.classdir else None
        secret_path = args.secret or (klass.secret if klass else None)
        exercise = load_set(args.name, args.source, _secret(secret_path))
        options = Options(args.cell_timeout, args.timeout)
        if args.gradescope:
            return gradescope.run(args, exercise)
        submissions = args.submissions or (klass.submissions(args.name) if klass else None)
        out = args.out or (klass.out(args.name) if klass else None)
        if klass and not submissions:
            raise UsageError(f"{klass.folder / classdir.CLASS_FILE} has no [sets.{args.name}] "
                             "with its submissions: add one (as the file's example shows), or "
                             f"start a class with `init FOLDER --set {args.name}`")
        if not submissions or not out:
            raise UsageError("give SUBMISSIONS and --out (or --class CLASSDIR, or "
                             "--gradescope)")
        if not Path(submissions).exists():
            raise UsageError(f"no such folder: {submissions}")
        problems = set_problems(exercise, args.name, args.source, options)
        if problems and not args.force:
            for line in problems:
                print(f"grade: refused: {line}", file=sys.stderr)
            print("grade: fix the set (then `python -m rotlib.course release`), or grade "
                  "anyway with --force", file=sys.stderr)
            return EXIT_REFUSED
        for line in problems:
            print(f"grade: warning (--force): {line}", file=sys.stderr)
        outputs = OutputOptions.from_args(args, klass, args.name)
        outputs.sharded = bool(args.shard)
        # a shard keeps its results in its own OUT/gradebook.sqlite, which merge reads; the
        # class's gradebook gets them from merge (shards may run on other machines)
        book = Gradebook(klass.gradebook) if klass and not args.shard else None
        settings = run_settings(exercise, options, outputs, args.source, secret_path)
        with submissions_folder(submissions) as (folder, extracted):
            found = _discover(folder, exercise, args, extracted, outputs.roster)
            check_adjustments(outputs.adjustments, found.students | set(found.refused),
                              {p.id: p.points for p in exercise.parts + exercise.written})
            found = shard(found, args.shard)
            results = grade_all(exercise, found, Path(out), options, args.jobs,
                                regrade=True if args.force else set(args.regrade),
                                outputs=outputs, book=book, settings=settings)
        if book is not None and len(book.set_names()) > 1 and results is not None:
            from ..report.gradebook_view import write_gradebook_view
            print(f"grade: wrote {write_gradebook_view(klass.folder, book)} (every set)",
                  file=sys.stderr)
    except UsageError as exc:
        print(f"grade: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if results is None:
        return EXIT_INTERRUPTED
    return EXIT_GRADER_ERROR if any(is_grader_error(r) for r in results.values()) else 0


def run_settings(exercise, options, outputs, source=None, secret=None):
    """What a run's results depend on, recorded with them in the gradebook (``merge``
    compares them; the paths say where to find the set and the secret again)."""
    from ..author.format import source_path
    return {"grader": GRADER_VERSION, "set_digest": exercise.digest, "options": options.key(),
            **outputs.late_settings(), "outputs": outputs.output_settings(),
            "source_path": str(source_path(exercise.name, source).resolve()),
            "secret_path": str(Path(secret).expanduser().resolve()) if secret else None}


def _discover(folder, exercise, args, extracted, roster):
    """The submissions to grade, with roster rows; what is left out is named."""
    found = submissions_in(folder, exercise.name, args.id_pattern, extracted.failed,
                           extracted.times)
    found.skipped[:0] = extracted.skipped
    if roster:
        extra = apply_roster(found, roster)
        if extra:
            print(f"grade: not on the roster (graded anyway): {', '.join(extra)}",
                  file=sys.stderr)
    unknown = sorted(set(args.regrade) - found.students)
    if unknown:
        print(f"grade: --regrade: no submission of {', '.join(unknown)}", file=sys.stderr)
    for line in found.skipped:
        print(f"grade: skipped {line}", file=sys.stderr)
    for student, status in sorted(found.refused.items()):
        print(f"grade: {student}: {status}", file=sys.stderr)
    return found


def _secret(path):
    """The class secret of ``--secret`` (None without it)."""
    if path is None:
        return None
    from ..author.variants import read_secret
    from ..author.format import EXERCISES
    try:
        return read_secret(path, project=EXERCISES.parent)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
