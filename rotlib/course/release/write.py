"""Write the student notebooks exercises/release/NAME.ipynb from the instructor sources.

For every ``exercises/source/NAME.ipynb``, its student copy
(:func:`rotlib.course.author.student_copy.release_notebook`): a function of the source alone,
so a rerun writes byte-identical files.

Each set is validated first (:mod:`rotlib.course.author.validate`, and its source graded by
the grader itself, :mod:`rotlib.course.grade.trust`): a set that fails is refused, one line
per error naming the set, the part and the reason, and nothing is written for it; the other
sets are still written.
"""
import sys
from pathlib import Path

from ..author import variants
from ..author.format import EXERCISES
from ..author.student_copy import release_notebook

ROOT = EXERCISES
class Refused(Exception):
    """Some sets failed validation: ``errors`` (one line each) and ``stale`` (the others)."""

    def __init__(self, errors, stale):
        super().__init__("\n".join(errors))
        self.errors, self.stale = errors, stale


def release_all(root=ROOT, check=False, validate=True):
    """Write (or with ``check``, only compare) every release; return the stale names.

    Raises
    ------
    Refused
        After writing the valid sets, if some sets fail validation (nothing of theirs is
        written).
    """
    stale = []
    (root / "release").mkdir(exist_ok=True)
    sources = sorted((root / "source").glob("*.ipynb"))
    errors = validation_errors(sources) if validate else {}
    for source in sources:
        if errors.get(source.stem):
            continue
        target = root / "release" / source.name
        text = release_notebook(source)
        if not target.exists() or target.read_text(encoding="utf-8") != text:
            stale.append(source.stem)
            if not check:
                target.write_text(text, encoding="utf-8")
    lines = [line for name in sorted(errors) for line in errors[name]]
    if lines:
        raise Refused(lines, stale)
    return stale


def validation_errors(sources):
    """``{set name: [error lines]}`` of the sources: authoring errors first; the sets free of
    them are then graded (their sources, by the grader, in one batch) for full marks."""
    from ..author.validate import source_errors, static_errors
    errors = {path.stem: static_errors(path) for path in sources}
    clean = [path for path in sources if not errors[path.stem]]
    if clean:
        from ..grade.exercise import load_set
        from ..grade.options import Options
        from ..grade.trust import source_marks
        marks = source_marks([(load_set(p.stem, p), p) for p in clean], Options())
        for path in clean:
            errors[path.stem] = source_errors(path.stem, path, marks[path.stem])
    return errors


def release_students(root, roster, secret, refused=()):
    """Write ``release/NAME/<student>.ipynb`` for every set with a VARIANT cell (but the
    `refused` ones) and every student of `roster` (ids); return ``{set: count}``."""
    import nbformat
    written = {}
    for source in sorted((root / "source").glob("*.ipynb")):
        if source.stem in refused or \
                variants.variant_source(nbformat.read(source, as_version=4)) is None:
            continue
        folder = root / "release" / source.stem
        folder.mkdir(parents=True, exist_ok=True)
        for student in roster:
            (folder / f"{student}.ipynb").write_text(
                release_notebook(source, student, secret), encoding="utf-8")
        written[source.stem] = len(roster)
    return written


def _run(args):
    if bool(args.roster) != bool(args.secret):
        print("release: --roster and --secret go together", file=sys.stderr)
        return 2
    if args.roster:
        from ..tables import read_roster
        try:
            secret = variants.read_secret(args.secret, project=ROOT.parent)
            roster = list(read_roster(args.roster))
        except ValueError as exc:
            print(f"release: {exc}", file=sys.stderr)
            return 2
    verb = "out of date" if args.check else "written"
    try:
        stale, errors = release_all(Path(args.root), check=args.check), []
    except Refused as exc:
        stale, errors = exc.stale, exc.errors
    for line in errors:
        print(f"release: refused: {line}", file=sys.stderr)
    print(f"{len(stale)} release notebook(s) {verb}" + (f": {', '.join(stale)}" if stale else ""))
    refused = sorted({line.split(":", 1)[0] for line in errors})
    if errors:
        print(f"release: {len(refused)} set(s) refused, nothing written for them: "
              f"{', '.join(refused)}", file=sys.stderr)
    if args.roster and not args.check:
        for name, count in release_students(Path(args.root), roster, secret, refused).items():
            print(f"{count} student notebook(s) written in release/{name}/")
    return 1 if errors or (args.check and stale) else 0


def add_arguments(parser):
    """Options of ``python -m rotlib.course release``."""
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if exercises/release is out of date")
    parser.add_argument("--root", default=str(ROOT),
                        help="the exercises folder (with source/ and release/)")
    parser.add_argument("--roster", help="with --secret: also write release/NAME/<student>"
                                         ".ipynb with each student's numbers (sets with a "
                                         "# VARIANT cell); a CSV with a student column")
    parser.add_argument("--secret", help="the class secret (a file outside the repository)")
    parser.set_defaults(func=_run)
