"""One submission graded: run it, then judge what its probes printed, here in the grader."""
import ast
import json
import re
import secrets
import sys
from pathlib import Path

from ..author.written import collect_answers
from ..checks._core import raised_name
from ..checks.verify import UNVERIFIABLE_NOTE
from ..execute import strip
from ..execute.run import execute
from ..execute.sandbox import scratch_folder
from . import graded as graded_nb
from .exercise import set_of

GRADER_ERROR = "grader error"

MAX_KEPT_EMITTED = 64 << 10
"""Characters of a part's emitted values kept in the result (for copy detection)."""


def grade_file(exercise, student, path, options, worker):
    """Grade one submitted file; return its result (a JSON-able dict)."""
    exercise = exercise.for_student(student)   # the student's own numbers, if the set has any
    data = Path(path).read_bytes()
    try:
        nb = graded_nb.read_submission(data)
    except graded_nb.Unreadable as exc:
        return _with_written(_result(exercise, student, {}, str(exc), [], {}),
                             exercise, None)
    belongs = set_of(nb, exercise)
    if belongs != exercise.name:
        seems = f" (it looks like the {belongs} set)" if belongs else ""
        return not_graded(exercise, student, f"not the {exercise.name} set",
                          f"Not graded: this notebook is not the {exercise.name} set{seems}.")
    result = _run_all(exercise, student, nb, options, worker)
    if exercise.has_variants and exercise.secret is not None and _generic_copy(nb):
        result["problems"].append(GENERIC_COPY)
        result["status"] = GENERIC_COPY if result["status"] == "ok" else result["status"]
    return _with_written(result, exercise, nb)


def _run_and_judge(exercise, student, nb, options, worker, overlays=()):
    """Run the graded notebook once (in a fresh scratch folder, with a new marker) and judge
    every part from what its probe printed; also, if a cell reached a removed function
    (:data:`..execute.strip.ERROR` raised or printed, or :data:`..execute.strip.TOUCHED`
    seen), the parts whose probe ran at or after the first such cell (None if none did)."""
    marker = "@@rotlib-" + secrets.token_hex(16) + "@@"
    graded = graded_nb.build(nb, exercise.parts, marker)
    with scratch_folder() as root:
        records, reply = execute(graded, root, options, worker, overlays)
    touches = [r["at"] for r in records if r.get("event") == "touched"]
    touches += [r["cell"] for r in records if r.get("cell") is not None
                and (r.get("ename") == strip.ERROR or strip.ERROR in (r.get("stdout") or ""))]
    after = {p for index, p in graded.probes.items() if index >= min(touches)} if touches \
        else None
    return _judge(exercise, student, graded, marker, records, reply, options), after


def _run_all(exercise, student, nb, options, worker):
    """The notebook run and judged, every part with ``forbid=`` where its forbidden functions
    do not exist (:mod:`..execute.strip`).

    A set without such parts runs once. Otherwise the first run is without the union of all
    their forbid lists. A part stands on that run if nothing up to its probe reached a removed
    function (no cell met :data:`..execute.strip.ERROR`, none printed
    :data:`..execute.strip.TOUCHED`): up to there, its code ran exactly as with the whole
    library. When no cell reached one, that is the only run. Otherwise the notebook runs again
    as is, which judges the parts without ``forbid=`` and gives the result its errors and
    notes, and once more per forbid list of the parts that did not stand (but the union's), so
    that a function allowed in one part is never missing there."""
    if not any(part.plan.forbid for part in exercise.parts):
        return _run_and_judge(exercise, student, nb, options, worker)[0]
    union = tuple(sorted({f for part in exercise.parts for f in part.plan.forbid}))
    first, after_touch = _run_and_judge(exercise, student, nb, options, worker,
                                        strip.overlays(union))
    if is_grader_error(first) or after_touch is None:
        first["forbid_runs"] = 1
        return first
    result, _ = _run_and_judge(exercise, student, nb, options, worker)
    if is_grader_error(result):
        return result
    groups = {}
    for part in exercise.parts:
        forbid = tuple(sorted(part.plan.forbid))
        if forbid and (part.id not in after_touch or forbid == union):
            result["parts"][part.id] = first["parts"][part.id]
        elif forbid:
            groups.setdefault(forbid, []).append(part.id)
    for forbid, part_ids in groups.items():
        again, _ = _run_and_judge(exercise, student, nb, options, worker,
                                  strip.overlays(forbid))
        if is_grader_error(again):
            return again
        result["parts"].update({p: again["parts"][p] for p in part_ids})
    result["total"] = round(sum(p["points"] for p in result["parts"].values()), 4)
    result["integrity"] = [f"{p}: {UNVERIFIABLE_NOTE}" for p, v in result["parts"].items()
                           if v["mistake"] == "unverifiable"]
    result["forbid_runs"] = 2 + len(groups)
    return result


GENERIC_COPY = ("the generic self-study copy, whose numbers are not the student's own: graded "
                "on the student's numbers")


def _generic_copy(nb):
    """Does the notebook hold the generic copy's numbers cell (not a personal copy's)?"""
    from ..author.variants import params_cell_source
    mark = params_cell_source({}).split("\n", 1)[0]
    return any(c.get("cell_type") == "code" and str(c.get("source", "")).startswith(mark)
               for c in nb.cells)


def _with_written(result, exercise, nb):
    """`result` with the student's written answers (text for a person to grade)."""
    if exercise.written:
        texts = collect_answers(nb, exercise.written) if nb is not None else {}
        result["written"] = {w.id: {"text": texts.get(w.id, ""), "max": w.points}
                             for w in exercise.written}
    return result


def _emitted(stdout, marker):
    """The JSON the probe printed after `marker` (the cell's first such line: whatever a
    student's hook printed after the probe does not count), or None."""
    lines = [ln for ln in (stdout or "").splitlines() if ln.startswith(marker)]
    return lines[0][len(marker):] if lines else None


def _judge(exercise, student, graded, marker, records, reply, options):
    """Points, status and feedback notes from the grading client's records."""
    cells = {r["cell"]: r for r in records if "cell" in r and r.get("cell") is not None}
    final = next((r for r in records if r.get("final")), None)
    started = any(r.get("event") == "kernel started" for r in records)
    if not started:  # for the teacher: no student code ran; not the student's grade
        if reply.get("kernel_error"):
            print(f"grade: {student}: the kernel did not start:\n{reply['kernel_error']}",
                  file=sys.stderr)
        return grader_error(exercise, student, "the kernel did not start")
    problems = _problems(graded, records, cells, final, reply, options)
    failed = _failures(graded, cells)
    verdicts, notes, emitted = {}, {p: list(v) for p, v in graded.notes.items()}, {}
    for index, part_id in graded.probes.items():
        part = next(p for p in exercise.parts if p.id == part_id)
        record = cells.get(index)
        if record is None or record["outcome"] in ("timeout", "kernel died"):
            stops = [p for p in problems if p.startswith(("timed out", "kernel"))]
            reason = (stops or problems or ["it did not run"])[0]
            verdicts[part_id] = (0.0, f"Not graded: your notebook stopped before this part "
                                      f"could be checked ({reason}).", None)
        else:
            emitted[part_id] = _emitted(record.get("stdout"), marker)
            verdicts[part_id] = (_consequence(emitted[part_id], index, failed,
                                              graded.answers.get(part_id))
                                 or _verdict(part, emitted[part_id], graded, index))
    result = _result(exercise, student, verdicts, "; ".join(problems[:2]) or "ok",
                     problems, notes)
    result["first_error"] = None
    if failed:  # "SyntaxError in cell 4, line 2"
        _, where, what, line = failed[0]
        result["first_error"] = f"{what[:1].upper()}{what[1:]} in {where}{_at(line)}"
    result["integrity"] = [f"{p}: {UNVERIFIABLE_NOTE}" for p, v in verdicts.items()
                           if v[2] == "unverifiable"]   # for the teacher
    result["cpu"] = reply.get("cpu")  # seconds of CPU of the grading child (nbclient)
    result["kernel_cpu"] = reply.get("kernel_cpu")  # and of the student's kernel
    if exercise.has_variants:  # kept to compare with the other students' numbers
        result["emitted"] = {pid: e[:MAX_KEPT_EMITTED] for pid, e in emitted.items() if e}
    return result


def _failures(graded, cells):
    """``[(code cell index, where, what, line), ...]`` of the student's cells that failed, in
    order (``(7, "cell 4", "SyntaxError", 2)``, line None if unknown): the first is the real
    error, later ones may only be its consequences."""
    out = []
    for index in sorted(cells):
        r = cells[index]
        if index in graded.probes or r["outcome"] == "passed":
            continue
        what = {"timeout": "timed out", "kernel died": "the kernel died"}.get(
            r["outcome"], r.get("ename") or "an error")
        line = _syntax_line(graded.notebook.cells[index].source) if r.get("ename") in SYNTAX \
            else None
        out.append((index, _where(graded, index), what, line))
    return out


SYNTAX = ("SyntaxError", "IndentationError", "TabError")


def _syntax_line(source):
    """The line of the first syntax error in a cell's `source` (IPython syntax), or None.
    Compiled here, never run."""
    from IPython.core.inputtransformer2 import TransformerManager
    try:
        ast.parse(TransformerManager().transform_cell(source))
    except SyntaxError as exc:
        return exc.lineno
    except Exception:  # noqa: BLE001 -- a transformer's failure: no line to tell
        return None
    return None


def _consequence(emitted, probe_index, failed, answer_index=None):
    """The verdict on a part whose answer is undefined because a cell failed: the part's
    own answer cell if it failed (a syntax error there is no consequence of anything), else
    the first earlier failure; not the NameError it caused (None if not so)."""
    earlier = [f for f in failed if f[0] < probe_index]
    if not earlier or "NameError" not in _raised(emitted):
        return None
    own = [f for f in earlier if f[0] == answer_index]
    _, where, what, line = (own or earlier)[0]
    return (0.0, f"Not graded: {where} failed ({what}{_at(line)}), so this answer was never "
                 "defined; fix that cell first.", "not_evaluated")


def _at(line):
    return f", line {line}" if line else ""


def _raised(emitted):
    """The exception text the probe reported for the answer itself ("" if none)."""
    try:
        value = json.loads(emitted or "null").get("value")
    except (ValueError, AttributeError):
        return ""
    return str(value.get("error", "")) if isinstance(value, dict) else ""


def grader_error(exercise, student, reason):
    """The row of a submission the grader or the machine failed on: not a grade."""
    return not_graded(exercise, student, f"{GRADER_ERROR}: {reason}",
                      "Not graded yet: the grading machine failed on this part (not your "
                      "notebook's fault); it will be graded again.")


def is_grader_error(result):
    return result["status"].startswith(GRADER_ERROR)


def not_graded(exercise, student, status, message=None):
    """A row with 0 points and `status` for a submission that was not run."""
    message = message or f"Not graded: {status}."
    return _result(exercise, student, {p.id: (0.0, message, None) for p in exercise.parts},
                   status, [], {})


def _verdict(part, emitted, graded, index):
    """(score in points, message, mistake) from the part's checker, run here; the checker
    also scans the student's cells that ran before the probe (cell `index`) for the part's
    forbidden functions, in the scope of the part's answer only."""
    python = graded.translated   # translated in a limited child of the worker
    before = [(graded.origin[i], python.get(graded.origin[i], ""))
              for i in sorted(graded.origin) if i < index]
    try:
        v = part.plan.judge(emitted, part.hidden, before)
        score = min(max(float(v.score), 0.0), 1.0)
        return round(score * part.points, 4), _cell_lines(str(v.message), graded), v.mistake
    except Exception as exc:  # a checker bug must not cost the other parts
        return 0.0, f"Your answer could not be checked ({type(exc).__name__}).", None


def _cell_lines(message, graded):
    """`message` with "(line N)" of the joined source told as "(cell K, line M)"."""
    def where(match):
        cell, line = graded.cell_of_line(int(match.group(1)))
        return f"(cell {cell}, line {line})" if cell else match.group(0)
    return re.sub(r"\(line (\d+)\)", where, message)


def _problems(graded, records, cells, final, reply, options):
    """What went wrong, in a few words each, in the order it happened; a NameError after an
    earlier failure is taken as its consequence and left out."""
    problems = []
    for index in sorted(cells):
        r = cells[index]
        where = _where(graded, index)
        if r["outcome"] == "error" and r.get("ename") == "NameError" and problems:
            continue
        if r["outcome"] == "error":
            what = "syntax error" if r.get("ename") in SYNTAX else f"{r['ename']}"
            problems.append(f"{what} in {where}")
        elif r["outcome"] in ("timeout", "kernel died"):
            problems.append(("timed out" if r["outcome"] == "timeout" else "kernel died")
                            + f" in {where}")
    if final is not None and final.get("cell") is None:
        problems.append("kernel died")
    if reply.get("timed_out"):
        problems.append(f"timed out (notebook over {options.timeout:g} s)")
    elif final is None and not any(r.get("event") == "finished" for r in records):
        begun = [r["begin"] for r in records if "begin" in r and r["begin"] not in cells]
        where = _where(graded, begun[0]) if begun else "the notebook"
        problems.append(f"grading stopped in {where}")  # e.g. the child out of memory
    return problems


def _where(graded, index):
    if index in graded.probes:
        return f"the check of part {graded.probes[index]}"
    return f"cell {graded.origin.get(index, '?')}"


def _result(exercise, student, verdicts, status, problems, notes):
    parts = {}
    for part in exercise.parts:
        points, message, mistake = verdicts.get(part.id, (0.0, "Not graded: " + status, None))
        parts[part.id] = {"points": points, "max": part.points, "message": message,
                          "mistake": mistake, "notes": notes.get(part.id, [])}
    total = round(sum(p["points"] for p in parts.values()), 4)
    return {"student": student, "set": exercise.name, "parts": parts, "total": total,
            "max": exercise.max_points, "status": status, "problems": problems,
            "order": [part.id for part in exercise.parts]}   # the gradebook sorts keys


