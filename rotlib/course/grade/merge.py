"""``python -m rotlib.course merge OUT1 OUT2 ... --out OUT``: shard outputs as one class.

Each ``grade --shard K/N`` run stores its results in its gradebook (``OUTk/gradebook.sqlite``,
or the class folder's), with the settings they were graded with: deadline, late policy,
timeouts, the set's and the secret's digests, the roster, written marks and adjustments.
Merging copies them into one gradebook (``OUT/gradebook.sqlite``, or ``--class``'s) and
writes ``grades.csv``, the report and the feedback from it: the same files a single run over
the whole class writes, with no option to give again. Shards graded with different settings
are refused, naming the difference; an option given here (``--deadline``...) overrides the
recorded one. A later ``grade`` into ``OUT`` regrades nothing that was merged.
"""
import sys
from pathlib import Path

from ..report.classreport import terminal_lines
from ..report.gradebook_view import write_gradebook_view
from . import classdir
from .gradebook import Gradebook
from .options import UsageError
from .outputs import OutputOptions, add_output_arguments, finish

COMPARED = ("grader", "set_digest", "options", "deadline", "late_penalty", "grace_hours",
            "late_cap", "extensions")
"""The recorded settings that must agree between shards (paths may differ by machine)."""


def add_arguments(parser):
    """The ``merge`` subcommand's arguments."""
    parser.add_argument("outputs", nargs="+", help="output folders of grade runs (shards), or "
                                                   "class folders")
    parser.add_argument("--out", help="the merged output folder (created; default with "
                                      "--class: CLASSDIR/SET)")
    parser.add_argument("--roster", help="roster CSV (a student column; name, email... "
                                         "fill the LMS files)")
    add_output_arguments(parser)
    classdir.add_class_argument(parser)
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``merge``: 0 when merged, 2 when the command cannot run."""
    try:
        klass = classdir.load(args.classdir) if args.classdir else None
        shards = [book for p in args.outputs for book in open_results(Path(p))]
        names = sorted({n for book in shards for n in book.set_names()})
        if not names:
            raise UsageError("no saved results to merge")
        if len(names) > 1 and args.out:
            raise UsageError(f"the folders hold results of several sets: {', '.join(names)}")
        if not args.out and klass is None:
            raise UsageError("give --out (or --class CLASSDIR)")
        recorded = {name: compare_settings(shards, name) for name in names}  # before writing
        for set_name in names:
            out = Path(args.out) if args.out else klass.out(set_name)
            book = Gradebook(klass.gradebook if klass else out / "gradebook.sqlite")
            outputs = OutputOptions.from_args(args, klass, set_name)
            summary, students = merge(shards, set_name, out, book, outputs,
                                      recorded[set_name])
            for line in terminal_lines(summary):
                print(f"merge: {line}", file=sys.stderr)
            print(f"merge: {students} students from {len(args.outputs)} folders; wrote "
                  f"{out / 'grades.csv'} and {out / 'report.html'}", file=sys.stderr)
        if klass is not None and len(Gradebook(klass.gradebook).set_names()) > 1:
            view = write_gradebook_view(klass.folder, Gradebook(klass.gradebook))
            print(f"merge: wrote {view} (every set)", file=sys.stderr)
    except UsageError as exc:
        print(f"merge: {exc}", file=sys.stderr)
        return 2
    return 0


def open_results(folder):
    """The gradebooks of a grade output (one; an older output's ``.grades/`` folder read into
    one in memory) or of a class folder: the shards' own, ``CLASSDIR/SET/gradebook.sqlite``
    (``grade --class --shard`` keeps them there), else the class's."""
    if (folder / classdir.CLASS_FILE).is_file():
        shards = sorted(folder.glob(f"*/{classdir.GRADEBOOK}"))
        if shards:
            return [Gradebook(path) for path in shards]
    path = folder / classdir.GRADEBOOK
    if path.is_file():
        return [Gradebook(path)]
    if not (folder / ".grades").is_dir():
        raise UsageError(f"{folder} holds no saved results (no {path}): is it a grade output?")
    book = Gradebook(":memory:")
    book.import_legacy(folder / ".grades")
    return [book]


def compare_settings(shards, set_name):
    """The settings the shards recorded for `set_name` (UsageError naming a difference)."""
    seen = [(book, book.settings(set_name)) for book in shards
            if set_name in book.set_names()]
    recorded = [(book, s) for book, s in seen if s is not None]
    for name in COMPARED:
        values = {repr(s.get(name)) for _, s in recorded}
        if len(values) > 1:
            shown = "; ".join(f"{b.path}: {s.get(name)!r}" for b, s in recorded)
            raise UsageError(f"the shards of {set_name} were graded with different settings: "
                             f"{name} ({shown})")
    return recorded[0][1] if recorded else {}


def merge(shards, set_name, out, book, outputs, recorded):
    """Merge the `shards`' rows of `set_name` into `book`; write `out`'s files from it, with
    the `recorded` settings (:func:`compare_settings`). Returns ``(summary, students)``."""
    for shard in shards:
        if shard.path.resolve() != book.path.resolve():
            book.absorb(shard, set_name)
        for student, notes in shard.integrity(set_name).items():
            known = book.integrity(set_name)
            known[student] = list(dict.fromkeys(known.get(student, []) + notes))
            book.set_integrity(set_name, known)
    if recorded:
        book.record_settings(set_name, recorded)
    _copy_notes(book, set_name, recorded)
    out.mkdir(parents=True, exist_ok=True)
    final, summary = finish(out, set_name, book, outputs.with_recorded(recorded))
    return summary, len(final)


def _copy_notes(book, set_name, recorded):
    """Copy notes across the whole class (each shard saw only its share): the set is loaded
    again with the recorded source and secret, if they are here and still the same."""
    from .copies import copy_notes
    from .exercise import load_set
    source, secret_path = recorded.get("source_path"), recorded.get("secret_path")
    if not source or not secret_path or not Path(source).is_file():
        return
    from ..author.variants import read_secret
    try:
        exercise = load_set(set_name, source, read_secret(secret_path))
    except (UsageError, ValueError) as exc:
        print(f"merge: copy notes as the shards found them ({exc})", file=sys.stderr)
        return
    if exercise.digest != recorded.get("set_digest"):
        print("merge: the set or the secret changed since grading: copy notes as the "
              "shards found them", file=sys.stderr)
        return
    notes = book.integrity(set_name)
    for student, extra in copy_notes(exercise, book.results(set_name)).items():
        notes[student] = list(dict.fromkeys(notes.get(student, []) + extra))
    book.set_integrity(set_name, notes)
