"""``report`` and ``export``: a class's files written again from its gradebook, no grading.

``python -m rotlib.course report --class CLASSDIR [SET ...]`` rewrites, for each set, the
table, the report and the feedback from ``gradebook.sqlite`` (after marking written answers,
say, or editing ``class.toml``'s late policy); ``export`` does the same and also writes the
LMS files (``--format``, default the class's ``lms``) and ``written.csv``. Without
``--class``, ``--out OUTDIR`` names one grade output folder (its own gradebook).
"""
import sys
from pathlib import Path

from . import classdir
from .gradebook import Gradebook
from .options import UsageError
from .outputs import OutputOptions, add_output_arguments, finish


def add_arguments(parser):
    """The arguments of ``report`` and ``export``."""
    parser.add_argument("sets", nargs="*", metavar="SET",
                        help="the sets to write (default: every set in the gradebook)")
    parser.add_argument("--out", help="without --class: a grade output folder")
    parser.add_argument("--roster", help="roster CSV (overrides the class's)")
    add_output_arguments(parser)
    classdir.add_class_argument(parser)
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``report`` and ``export``: 0 when written, 2 when it cannot run."""
    command = getattr(args, "command", "report")
    try:
        klass, book = open_class(args)
        names = args.sets or book.set_names()
        if not names:
            raise UsageError(f"{book.path} holds no results yet: grade first")
        for set_name in names:
            out = Path(args.out) if args.out else klass.out(set_name)
            outputs = OutputOptions.from_args(args, klass, set_name)
            recorded = book.settings(set_name) or {}
            _, summary = finish(out, set_name, book, outputs.with_recorded(recorded))
            print(f"{command}: {set_name}: {summary.students} students; wrote "
                  f"{out / 'grades.csv'} and {out / 'report.html'}", file=sys.stderr)
        if len(names) > 1 or (klass and len(book.set_names()) > 1):
            from ..report.gradebook_view import write_gradebook_view
            path = write_gradebook_view(klass.folder if klass else Path(args.out), book)
            print(f"{command}: wrote {path} (every set, one row per student)", file=sys.stderr)
    except UsageError as exc:
        print(f"{command}: {exc}", file=sys.stderr)
        return 2
    return 0


def open_class(args):
    """``(ClassFolder or None, Gradebook)`` of ``--class`` or ``--out``."""
    if args.classdir:
        klass = classdir.load(args.classdir)
        if not klass.gradebook.is_file():
            raise UsageError(f"no {klass.gradebook}: grade a set first")
        return klass, Gradebook(klass.gradebook)
    if not args.out:
        raise UsageError("give --class CLASSDIR (or --out OUTDIR)")
    path = Path(args.out) / classdir.GRADEBOOK
    if not path.is_file():
        raise UsageError(f"no {path}: is {args.out} a grade output?")
    return None, Gradebook(path)
