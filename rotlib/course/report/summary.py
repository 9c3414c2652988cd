"""What a class's results say, part by part: the numbers behind ``report.md`` and ``report.html``.

:func:`summarize` takes the per-student results the grader stores (the gradebook) and returns
plain data; the renderers (:mod:`.classreport`) only format it. A row whose status
starts with ``grader error`` is not a grade: it is listed, never averaged.
"""
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from statistics import mean

MISTAKE_LABELS = {
    "not_answered": "not answered",
    "not_evaluated": "answer not evaluated (its cell or an earlier one failed or stopped)",
    "wrong_shape": "answer of the wrong shape",
    "not_finite": "NaN or infinity in the answer",
    "not_a_rotation": "not a rotation matrix",
    "pre_post_swapped": "pre- and post-multiplication confused (fixed vs current frame)",
    "transpose": "R where R^T was asked (or the reverse)",
    "degrees_for_radians": "degrees where radians were asked",
    "radians_for_degrees": "radians where degrees were asked",
    "atan2_swapped": "the text's Atan2(x, y) typed as arctan2(x, y)",
    "other_branch": "the other Euler branch",
    "singular_unhandled": "the singular case not handled",
    "roll_yaw_swapped": "roll and yaw swapped",
    "phi_psi_swapped": "phi and psi swapped",
    "axis_not_unit": "axis not a unit vector",
    "axis_not_normalized": "axis not normalised before use",
    "not_nearest": "a rotation, but not the nearest one",
    "det_not_checked": "reflections accepted (det not checked)",
    "orthonormality_not_checked": "non-orthonormal matrices accepted",
    "too_strict": "rounding errors rejected (no tolerance)",
    "nan_unhandled": "NaN input not handled",
    "forbidden": "a forbidden library function used",
    "raised": "the function raised on some inputs",
    "timeout": "the function hung",
    "too_slow": "the function too slow",
    "rounded": "a value rounded from a printout",
    "unverifiable": "code that hides what it calls",
    "checker_error": "the check could not be judged",
    "wrong": "wrong, no classic mistake recognised",
    # rigid motions (the transforms set)
    "minus_d": "inverse translation -d instead of -R^T d",
    "translation_missing": "point rotated but not translated",
    "translation_on_vector": "translation applied to a free vector",
    "bottom_row": "bottom row of H not [0, 0, 0, 1]",
}
"""Teacher-facing names of the mistake codes of :data:`rotlib.course.checks.MISTAKES`."""


def mistake_label(code):
    """The teacher's name of a mistake code (the code itself, readable, if unknown)."""
    return MISTAKE_LABELS.get(code, str(code).replace("_", " "))


def is_grader_error(result):
    """Is this row a failure of the grader or the machine rather than a grade?"""
    return str(result.get("status", "")).startswith("grader error")


@dataclass
class PartSummary:
    """One part across the class."""
    id: str
    max: float
    mean: float
    full: int                     # students with full points
    graded: int                   # students counted
    mistakes: list = field(default_factory=list)  # [(code, label, [students])], most common first


@dataclass
class WrittenSummary:
    """One written part across the class: what is marked and what waits for the teacher."""
    id: str
    max: float
    answered: int
    marked: int
    mean: float                   # over the marked answers (0 if none)

    @property
    def pending(self):
        return self.answered - self.marked


NO_SUBMISSION = "no submission"


@dataclass
class ClassSummary:
    """A class's results: parts, totals, statuses, the slowest, integrity notes."""
    set_name: str
    students: int
    max: float
    totals: dict                  # student -> total (grader errors left out)
    parts: list                   # [PartSummary]
    statuses: list                # [(status, [students])], most common first
    slowest: list                 # [(student, seconds, status)]
    integrity: list               # [(student, note)]
    grader_errors: list           # [(student, status)]
    late: list = field(default_factory=list)   # [(student, hours late)], latest first
    submitted: int = 0            # rows with a submission (not "no submission")
    written: list = field(default_factory=list)      # [WrittenSummary]
    adjustments: list = field(default_factory=list)  # [(student, part, from, to, reason)]
    gradebook: tuple = ()         # (sets, rows) across the class's sets, if several

    @property
    def mean_total(self):
        """Mean total over the graded students (0 if none)."""
        return mean(self.totals.values()) if self.totals else 0.0


def summarize(set_name, part_ids, results, slowest=5):
    """The :class:`ClassSummary` of `results` (dicts as saved by the grader).

    Parameters
    ----------
    set_name : str
    part_ids : list of str
        The set's parts, in their order.
    results : iterable of dict
        One result per student (``student``, ``parts``, ``total``, ``max``, ``status``, and
        optionally ``seconds`` and ``integrity``).
    slowest : int
        How many of the slowest submissions to name.
    """
    results = sorted(results, key=lambda r: r["student"])
    submitted = [r for r in results if r["status"] != NO_SUBMISSION]
    counted = [r for r in submitted if not is_grader_error(r)]   # a roster's absentee: no grade
    maxima = {pid: next((r["parts"][pid]["max"] for r in results if pid in r["parts"]), 0.0)
              for pid in part_ids}
    parts = [_part(pid, maxima[pid], counted) for pid in part_ids]
    statuses = defaultdict(list)
    for r in results:
        statuses[str(r["status"])].append(r["student"])
    timed = [(r["student"], float(r["seconds"]), str(r["status"]))
             for r in results if r.get("seconds") is not None]
    integrity = [(r["student"], str(note)) for r in results for note in r.get("integrity", [])]
    return ClassSummary(
        set_name=set_name, students=len(results),
        max=next((float(r["max"]) for r in results), sum(maxima.values())),
        totals={r["student"]: float(r["total"]) for r in counted}, parts=parts,
        statuses=sorted(statuses.items(), key=lambda kv: (-len(kv[1]), kv[0])),
        slowest=sorted(timed, key=lambda t: -t[1])[:slowest], integrity=integrity,
        grader_errors=[(r["student"], str(r["status"])) for r in results if is_grader_error(r)],
        late=sorted(((r["student"], float(r["late_hours"])) for r in results
                     if r.get("late_hours") is not None), key=lambda t: -t[1]),
        submitted=len(submitted), written=_written(part_ids, counted),
        adjustments=[(r["student"], a["part"], a["from"], a["to"], a.get("reason", ""))
                     for r in results for a in r.get("adjustments", [])])


def _written(part_ids, results):
    """The :class:`WrittenSummary` of each written part (results after the marks)."""
    out = []
    for pid in part_ids:
        parts = [r["parts"][pid] for r in results if r["parts"].get(pid, {}).get("written")]
        if not parts:
            continue
        answered = [p for p in parts if p.get("mistake") != "not_answered"]
        marked = [p for p in answered if not p.get("pending")]
        out.append(WrittenSummary(pid, float(parts[0]["max"]), len(answered), len(marked),
                                  mean(p["points"] for p in marked) if marked else 0.0))
    return out


def _part(pid, maximum, results):
    scores = [(r["student"], r["parts"].get(pid, {})) for r in results]
    points = [float(p.get("points", 0.0)) for _, p in scores]
    by_mistake = Counter()
    who = defaultdict(list)
    for student, p in scores:
        code = p.get("mistake")
        if code and float(p.get("points", 0.0)) < maximum:
            by_mistake[code] += 1
            who[code].append(student)
    mistakes = [(code, mistake_label(code), who[code])
                for code, _ in sorted(by_mistake.items(), key=lambda kv: (-kv[1], kv[0]))]
    return PartSummary(pid, float(maximum), mean(points) if points else 0.0,
                       sum(1 for x in points if x >= maximum - 1e-9), len(points), mistakes)


def histogram(totals, maximum, bins=None):
    """Counts of `totals` in `bins` equal bins over [0, maximum] (the last bin closed).

    By default one bin per point up to 20 points (a total of 4.5 counts under 4), else 10.
    """
    if bins is None:
        bins = int(maximum) if 1 <= maximum <= 20 and float(maximum).is_integer() else 10
    counts = [0] * bins
    for t in totals:
        k = int(bins * t / maximum) if maximum > 0 else 0
        counts[min(max(k, 0), bins - 1)] += 1
    edges = [maximum * i / bins for i in range(bins + 1)]
    return counts, edges
