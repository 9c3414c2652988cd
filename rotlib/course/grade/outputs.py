"""What a run writes beside ``grades.csv``, the same for ``grade`` and ``merge``: the
teacher's overrides, gradebook files for an LMS, a spreadsheet copy."""
from dataclasses import dataclass, field

from ..report import write_class_outputs
from ..report.lms import FORMATS, write_excel_copy, write_lms_files
from .adjust import apply_adjustments, read_adjustments
from .late import apply_lateness, parse_deadline
from .manual import apply_manual, read_manual, write_written_csv
from .options import UsageError
from .submissions import read_roster


def add_output_arguments(parser):
    """The options shared by ``grade`` and ``merge``."""
    parser.add_argument("--manual", metavar="CSV",
                        help="written.csv with the teacher's points and comments filled in")
    parser.add_argument("--adjust", metavar="CSV",
                        help="overrides applied last: columns student, part, points, reason")
    parser.add_argument("--format", action="append", choices=FORMATS, default=[],
                        help="also write that LMS's gradebook import file (canvas.csv, "
                             "moodle.csv); repeat for both")
    parser.add_argument("--assignment", help="the assignment's name in the LMS files "
                                             "(default: the set's name)")
    parser.add_argument("--deadline", help="submissions modified after it are flagged late "
                                           "(ISO 8601, e.g. 2027-03-01T23:59; a roster "
                                           "'deadline' column overrides it per student)")
    parser.add_argument("--late-penalty", type=float, default=0.0, metavar="F",
                        help="with a deadline: the fraction of the points lost per started "
                             "day late (e.g. 0.1; default 0: flagged only)")
    parser.add_argument("--excel", action="store_true",
                        help="also write grades-excel.csv (UTF-8 with a byte-order mark)")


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

    @classmethod
    def from_args(cls, args):
        """From ``grade``'s or ``merge``'s arguments (UsageError on a bad adjust file)."""
        rows = read_adjustments(args.adjust) if getattr(args, "adjust", None) else []
        manual = read_manual(args.manual) if getattr(args, "manual", None) else {}
        roster = read_roster(args.roster) if getattr(args, "roster", None) else {}
        deadline = getattr(args, "deadline", None)
        penalty = float(getattr(args, "late_penalty", 0.0) or 0.0)
        if not 0 <= penalty <= 1:
            raise UsageError(f"--late-penalty is a fraction per day, 0 to 1, not {penalty:g}")
        return cls(rows, manual, tuple(dict.fromkeys(getattr(args, "format", []) or [])),
                   getattr(args, "assignment", None), bool(getattr(args, "excel", False)),
                   roster, parse_deadline(deadline) if deadline else None, penalty)


def finish(outdir, set_name, part_ids, results, outputs=None):
    """Write everything a completed run writes beside the feedback; return ``(final,
    summary)``: the results as the teacher's files show them, and the class summary.

    `results` is ``{student: result}`` as graded (and saved); written answers, late work and
    overrides are applied here, to copies (the saved results stay as graded).
    """
    outputs = outputs or OutputOptions()
    hand = write_written_csv(outdir, results, outputs.manual)
    final = apply_manual(results, hand)
    final = apply_lateness(final, outputs.deadline, outputs.roster, outputs.late_penalty)
    final = apply_adjustments(final, outputs.adjustments)
    part_ids = list(part_ids) + [pid for pid in _written_ids(results) if pid not in part_ids]
    summary = write_class_outputs(outdir, set_name, part_ids, final.values())
    write_lms_files(outdir, list(final.values()), outputs.formats,
                    outputs.assignment or set_name, outputs.roster)
    if outputs.excel:
        write_excel_copy(outdir)
    return final, summary


def _written_ids(results):
    """The written parts' ids, in the order of the first result that has them."""
    return list(next((r["written"] for r in results.values() if r.get("written")), {}))

