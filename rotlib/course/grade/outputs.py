"""What a run writes beside ``grades.csv``, the same for ``grade`` and ``merge``, all from
the gradebook: the teacher's marks and overrides, late work, gradebook files for an LMS, a
spreadsheet copy, the feedback."""
import copy
import hashlib
import sys
from dataclasses import dataclass, field

from ..report import write_class_outputs
from ..report.feedback import feedback_text
from ..report.gradebook_view import gradebook_table
from ..report.lms import FORMATS, write_excel_copy, write_lms_files
from .adjust import apply_adjustments, check_adjustments, read_adjustments
from .late import apply_lateness, parse_deadline
from .manual import apply_manual, current_marks, import_marks, read_manual, write_written_csv
from .options import UsageError
from .submissions import NO_SUBMISSION, read_roster


def add_output_arguments(parser):
    """The options shared by ``grade`` and ``merge``."""
    parser.add_argument("--manual", metavar="CSV",
                        help="written.csv with the teacher's points and comments filled in")
    parser.add_argument("--overwrite", action="store_true",
                        help="with --manual: also change or erase marks already stored")
    parser.add_argument("--adjust", metavar="CSV",
                        help="overrides applied last: columns student, part, points, reason")
    parser.add_argument("--format", action="append", choices=FORMATS, default=[],
                        help="also write that LMS's gradebook import file (canvas.csv, "
                             "moodle.csv); repeat for both")
    parser.add_argument("--assignment", help="the assignment's name in the LMS files "
                                             "(default: the set's name)")
    parser.add_argument("--deadline", help="submissions uploaded after it are flagged late "
                                           "(ISO 8601, e.g. 2027-03-01T23:59; a roster "
                                           "'deadline' column overrides it per student)")
    parser.add_argument("--late-penalty", type=float, default=None, metavar="F",
                        help="with a deadline: the fraction of the points lost per started "
                             "day late (e.g. 0.1; default 0: flagged only)")
    parser.add_argument("--excel", action="store_true",
                        help="also write grades-excel.csv (UTF-8 with a byte-order mark)")


LATE_SETTINGS = ("deadline", "late_penalty", "grace_hours", "late_cap", "extensions")
"""The recorded settings that decide late work (a merge applies them as graded)."""
OUTPUT_SETTINGS = ("formats", "assignment", "excel")


@dataclass
class OutputOptions:
    """The parsed output options of a run."""
    adjustments: list = field(default_factory=list)
    manual: dict = field(default_factory=dict)    # (student, part) -> (answer, points, comment)
    formats: tuple = ()
    assignment: str | None = None
    excel: bool = False
    roster: dict = field(default_factory=dict)   # student -> row of the roster CSV
    deadline: object = None                      # an aware datetime, or None
    late_penalty: float = 0.0
    grace_hours: float = 0.0
    late_cap: float = 1.0
    extensions: dict = field(default_factory=dict)   # student -> ISO deadline
    overwrite: bool = False
    given: set = field(default_factory=set)       # the settings given for this run
    adjust_given: bool = False                    # an --adjust file replaces the stored ones
    sharded: bool = False                         # a share of the class: others are elsewhere

    @classmethod
    def from_args(cls, args, klass=None, set_name=None):
        """From ``grade``'s or ``merge``'s arguments, over the class folder `klass`
        (:class:`~.classdir.ClassFolder`, or None); UsageError on a bad file."""
        rows = read_adjustments(args.adjust) if getattr(args, "adjust", None) else []
        manual = read_manual(args.manual) if getattr(args, "manual", None) else {}
        roster_file = getattr(args, "roster", None) or (klass.roster if klass else None)
        roster = read_roster(roster_file) if roster_file else {}
        given = set()
        deadline = getattr(args, "deadline", None)
        if deadline:
            deadline = parse_deadline(deadline)
            given.add("deadline")
        elif klass is not None and set_name:
            deadline = klass.deadline(set_name)
            given.add("deadline")
        penalty = getattr(args, "late_penalty", None)
        if penalty is not None or klass is not None:
            given.add("late_penalty")
        if penalty is None:
            penalty = klass.late.penalty_per_day if klass else 0.0
        penalty = float(penalty)
        if not 0 <= penalty <= 1:
            raise UsageError(f"--late-penalty is a fraction per day, 0 to 1, not {penalty:g}")
        late = klass.late if klass else None
        formats = list(getattr(args, "format", []) or [])
        if klass is not None and klass.lms != "none" and not formats:
            formats = [klass.lms]
        if late is not None:
            given |= {"grace_hours", "late_cap", "extensions"}
        given |= {name for name, given_here in (
            ("formats", bool(formats)), ("assignment", bool(getattr(args, "assignment", None))),
            ("excel", bool(getattr(args, "excel", False)))) if given_here}
        return cls(rows, manual, tuple(dict.fromkeys(formats)),
                   getattr(args, "assignment", None), bool(getattr(args, "excel", False)),
                   roster, deadline or None, penalty,
                   late.grace_hours if late else 0.0, late.cap if late else 1.0,
                   dict(late.extensions) if late else {},
                   bool(getattr(args, "overwrite", False)), given,
                   bool(getattr(args, "adjust", None)))

    def late_settings(self):
        """The late policy as recorded with the results."""
        return {"deadline": self.deadline.isoformat() if self.deadline else None,
                "late_penalty": self.late_penalty, "grace_hours": self.grace_hours,
                "late_cap": self.late_cap, "extensions": dict(sorted(self.extensions.items()))}

    def output_settings(self):
        """What is written beside the table (recorded, so a merge writes it too)."""
        return {"formats": list(self.formats), "assignment": self.assignment,
                "excel": self.excel}

    def with_recorded(self, recorded):
        """These options with the recorded settings (late policy, the files written beside
        the table) for what this run was not told."""
        out = copy.copy(self)
        for name, value in ((recorded or {}).get("outputs") or {}).items():
            if name not in self.given and name in OUTPUT_SETTINGS:
                setattr(out, name, tuple(value) if name == "formats" else value)
        for name in LATE_SETTINGS:
            if name in self.given or name not in (recorded or {}):
                continue
            value = recorded[name]
            if name == "deadline":
                value = parse_deadline(value) if value else None
            setattr(out, name, value)
        return out


def finish(outdir, set_name, book, outputs=None, unsaved=None):
    """Write everything a completed run writes, from the gradebook `book`; return
    ``(final, summary)``: the results as the teacher's files show them, and the summary.

    `unsaved` are this run's rows that are not stored (grader errors). Written marks, late
    work and overrides are applied here, to copies (the stored results stay as graded).
    """
    outputs = outputs or OutputOptions()
    outdir.mkdir(parents=True, exist_ok=True)
    if outputs.roster:
        book.set_roster(outputs.roster)
    roster = book.roster()
    results = book.results(set_name)
    results.update(unsaved or {})
    if not results:
        raise UsageError(f"the gradebook holds no results of {set_name}")
    results = _in_notebook_order(results)
    template = next(iter(results.values()))
    for student in roster:
        if student not in results:
            results[student] = _no_submission(template, student)
    integrity = book.integrity(set_name)
    for student, notes in integrity.items():
        if student in results:
            r = results[student] = copy.deepcopy(results[student])
            r["integrity"] = list(r.get("integrity") or []) + \
                [n for n in notes if n not in (r.get("integrity") or [])]
    in_place, written_key = outdir / "written.csv", f"written.csv:{outdir.resolve()}:{set_name}"
    if in_place.is_file() and _digest(in_place) != book.get_meta(written_key):   # edited
        import_marks(book, set_name, results, read_manual(in_place), outputs.overwrite,
                     str(in_place))
    if outputs.manual:
        import_marks(book, set_name, results, outputs.manual, outputs.overwrite, "--manual")
    marks = current_marks(book, set_name, results)
    write_written_csv(outdir, results, marks)
    if in_place.is_file():   # as written from the gradebook: not an edit to import next time
        book.set_meta(written_key, _digest(in_place))
    final = apply_manual(results, marks)
    final = apply_lateness(final, outputs.deadline, roster, outputs.late_penalty,
                           outputs.grace_hours, outputs.late_cap, outputs.extensions)
    if outputs.adjust_given:
        part_max = {pid: p["max"] for pid, p in next(iter(final.values()))["parts"].items()}
        students = set(final) | ({r[0] for r in outputs.adjustments} if outputs.sharded
                                 else set())
        check_adjustments(outputs.adjustments, students, part_max)
        book.set_adjustments(set_name, outputs.adjustments)
    stored = book.adjustments(set_name)
    unknown = sorted({s for s, *_ in stored if s not in final})
    if unknown:
        print(f"grade: adjustments kept for students without a row here: "
              f"{', '.join(unknown)}", file=sys.stderr)
    final = apply_adjustments(final, [a for a in stored if a[0] in final])
    book.set_grades(set_name, final)
    part_ids = list(template["parts"])
    part_ids += [pid for pid in _written_ids(results) if pid not in part_ids]
    late = outputs.deadline is not None or bool(outputs.extensions) or any(
        r.get("late_hours") is not None for r in final.values())
    grades = book.grades()
    for name in book.set_names():   # a set not written yet: its points as graded
        grades.setdefault(name, {s: (r.get("total"), r.get("max"), r.get("status"))
                                 for s, r in book.results(name).items()})
    across = gradebook_table(grades, roster) if len(grades) > 1 else ()
    summary = write_class_outputs(outdir, set_name, part_ids, final.values(), late, across)
    write_lms_files(outdir, list(final.values()), outputs.formats,
                    outputs.assignment or set_name, roster)
    if outputs.excel:
        write_excel_copy(outdir)
    feedback = outdir / "feedback"
    feedback.mkdir(parents=True, exist_ok=True)
    for student, result in final.items():
        text = feedback_text({**result, "submission_notes": result.get("submission_notes")
                              or []})
        (feedback / f"{student}.md").write_text(text, encoding="utf-8")
    return final, summary


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _no_submission(template, student):
    """A roster student's row without a submission, shaped like `template`."""
    parts = {pid: {"points": 0.0, "max": p["max"], "message": f"Not graded: {NO_SUBMISSION}.",
                   "mistake": None, "notes": []} for pid, p in template["parts"].items()}
    return {"student": student, "set": template["set"], "parts": parts, "total": 0.0,
            "max": template["max"], "status": NO_SUBMISSION, "problems": []}


def _in_notebook_order(results):
    """`results` with each one's parts in the set's order (its ``order``; the gradebook
    stores keys sorted), so columns, feedback and report follow the notebook."""
    order = next((r["order"] for r in results.values() if r.get("order")), None)
    if not order:
        return results
    rank = {pid: k for k, pid in enumerate(order)}
    out = {}
    for student, r in results.items():
        r = out[student] = dict(r)
        r["parts"] = dict(sorted(r["parts"].items(), key=lambda kv: rank.get(kv[0], len(rank))))
    return out


def _written_ids(results):
    """The written parts' ids, in the order of the first result that has them."""
    return list(next((r["written"] for r in results.values() if r.get("written")), {}))

