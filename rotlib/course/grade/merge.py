"""``python -m rotlib.course merge OUT1 OUT2 ... --out OUT``: shard outputs as one class.

Each ``grade --shard K/N`` run saves one result per student in ``OUTk/.grades/`` (with the
key of the notebook, the set and the options it was graded with) and the student's feedback
in ``OUTk/feedback/``. Merging copies them into ``OUT`` and writes ``grades.csv`` and the
report from all of them: the same files a single run over the whole class writes, and a later
``grade`` into ``OUT`` regrades nothing that was merged.
"""
import json
import shutil
import sys
from pathlib import Path

from ..report.classreport import terminal_lines
from ..report.feedback import feedback_text
from .options import UsageError
from .outputs import OutputOptions, add_output_arguments, finish


def add_arguments(parser):
    """The ``merge`` subcommand's arguments."""
    parser.add_argument("outputs", nargs="+", help="output folders of grade runs (shards)")
    parser.add_argument("--out", required=True, help="the merged output folder (created)")
    parser.add_argument("--roster", help="roster CSV (a student column; name, email... "
                                         "fill the LMS files)")
    add_output_arguments(parser)
    parser.set_defaults(func=run)


def run(args):
    """Entry point of ``merge``: 0 when merged, 2 when the command cannot run."""
    try:
        outputs = OutputOptions.from_args(args)
        saved = _saved_results([Path(p) for p in args.outputs])
        merged = merge(saved, Path(args.out), outputs)
    except UsageError as exc:
        print(f"merge: {exc}", file=sys.stderr)
        return 2
    for line in terminal_lines(merged):
        print(f"merge: {line}", file=sys.stderr)
    print(f"merge: {merged.students} students from {len(args.outputs)} folders; wrote "
          f"{Path(args.out) / 'grades.csv'} and {Path(args.out) / 'report.html'}", file=sys.stderr)
    return 0


def _saved_results(outputs):
    """``{student: (saved dict, its file, the feedback file)}`` over every output folder.

    A student saved in two folders keeps the result saved last (and is named on stderr).
    """
    found = {}
    for out in outputs:
        store = out / ".grades"
        if not store.is_dir():
            raise UsageError(f"{out} holds no saved results (no {store}): is it a grade output?")
        for path in sorted(store.glob("*.json")):
            try:
                saved = json.loads(path.read_text(encoding="utf-8"))
                student = saved["result"]["student"]
            except (OSError, ValueError, KeyError, TypeError):
                print(f"merge: skipped {path}: not a saved result", file=sys.stderr)
                continue
            feedback = out / "feedback" / f"{path.stem}.md"
            if student in found:
                older = found[student]
                if older[0].get("key") != saved.get("key"):
                    print(f"merge: {student} is in two folders with different submissions; "
                          f"keeping the one saved last", file=sys.stderr)
                if path.stat().st_mtime < older[1].stat().st_mtime:
                    continue
            found[student] = (saved, path, feedback)
    return found


def merge(saved, out, outputs=None):
    """Copy the saved results and feedback into `out`; write the table and the report."""
    sets = {s["result"]["set"] for s, _, _ in saved.values()}
    if len(sets) > 1:
        raise UsageError(f"the folders hold results of several sets: {', '.join(sorted(sets))}")
    if not saved:
        raise UsageError("no saved results to merge")
    (out / ".grades").mkdir(parents=True, exist_ok=True)
    (out / "feedback").mkdir(exist_ok=True)
    for saved_result, path, feedback in saved.values():
        target = out / ".grades" / path.name
        if path.resolve() != target.resolve():
            shutil.copyfile(path, target)
        if feedback.is_file() and feedback.resolve() != (out / "feedback" / feedback.name).resolve():
            shutil.copyfile(feedback, out / "feedback" / feedback.name)
    results = {student: s["result"] for student, (s, _, _) in saved.items()}
    part_ids = list(next(iter(results.values()))["parts"])
    final, summary = finish(out, sets.pop(), part_ids, results, outputs)
    for student, result in final.items():   # overrides, hand grades, late work: rewritten
        if result is not results[student]:
            (out / "feedback" / f"{student}.md").write_text(feedback_text(result),
                                                           encoding="utf-8")
    return summary
