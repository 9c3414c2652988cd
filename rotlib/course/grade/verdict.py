"""One submission graded: run it, then judge what its probes printed, here in the grader."""
import re
import secrets
import sys
from pathlib import Path

from ..execute import notebook as graded_nb
from ..execute.run import execute
from ..execute.sandbox import scratch_folder


def grade_file(exercise, student, path, options, worker):
    """Grade one submitted file; return its result (a JSON-able dict)."""
    data = Path(path).read_bytes()
    try:
        nb = graded_nb.read_submission(data)
    except graded_nb.Unreadable as exc:
        return _result(exercise, student, {}, str(exc), [], {})
    marker = "@@rotlib-" + secrets.token_hex(16) + "@@"
    graded = graded_nb.build(nb, exercise.parts, marker)
    with scratch_folder() as root:  # removed even if the kernel made it hard (chattr +i, 000)
        records, reply = execute(graded, root, options, worker)
    return _judge(exercise, student, graded, marker, records, reply, options)



def _emitted(stdout, marker):
    """The JSON the probe printed after `marker` (the cell's first such line: whatever a
    student's hook printed after the probe does not count), or None."""
    lines = [ln for ln in (stdout or "").splitlines() if ln.startswith(marker)]
    return lines[0][len(marker):] if lines else None


def _judge(exercise, student, graded, marker, records, reply, options):
    """Points, status and feedback notes from the capture plugin's records."""
    cells = {r["cell"]: r for r in records if "cell" in r and r.get("cell") is not None}
    final = next((r for r in records if r.get("final")), None)
    started = any(r.get("event") == "kernel started" for r in records)
    problems = _problems(graded, records, cells, final, started, reply, options)
    verdicts, notes = {}, {p: list(v) for p, v in graded.notes.items()}
    for index, part_id in graded.probes.items():
        part = next(p for p in exercise.parts if p.id == part_id)
        record = cells.get(index)
        if record is None or record["outcome"] in ("timeout", "kernel died"):
            stops = [p for p in problems if p.startswith(("timed out", "kernel"))]
            reason = (stops or problems or ["it did not run"])[0]
            verdicts[part_id] = (0.0, f"Not graded: your notebook stopped before this part "
                                      f"could be checked ({reason}).", None)
        else:
            verdicts[part_id] = _verdict(part, _emitted(record.get("stdout"), marker), graded)
    result = _result(exercise, student, verdicts, "; ".join(problems[:2]) or "ok",
                     problems, notes)
    result["cpu"] = reply.get("cpu")  # seconds of CPU: pytest, nbval and the kernel
    if not started and reply.get("kernel_error"):  # for the teacher: no student code ran
        print(f"grade: {student}: the kernel did not start:\n{reply['kernel_error']}",
              file=sys.stderr)
    return result


def _verdict(part, emitted, graded):
    """(score in points, message, mistake) from the part's checker, run here; the checker
    also scans the student's cells for the part's forbidden functions."""
    try:
        v = part.plan.judge(emitted, part.hidden, graded.python_source)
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


def _problems(graded, records, cells, final, started, reply, options):
    """What went wrong, in a few words each, in the order it happened."""
    if not started:
        return ["kernel did not start"]
    problems = []
    for index in sorted(cells):
        r = cells[index]
        where = _where(graded, index)
        if r["outcome"] == "error":
            what = "syntax error" if r.get("ename") in ("SyntaxError", "IndentationError",
                                                        "TabError") else f"{r['ename']}"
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
        problems.append(f"grading stopped in {where}")  # e.g. pytest out of memory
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
            "max": exercise.max_points, "status": status, "problems": problems}


