"""The student's feedback file, and the few words shared by every report.

Every text that may come from the kernel or the student's files (messages, notes, statuses,
the student id) goes through :func:`~.escape.escape`: one line, cut, no Markdown of its own.
"""
from .escape import escape

MESSAGE_LIMIT = 1200
"""Characters of a part's message or note kept (a checker's sentence and hint fit whole)."""

GRADER_ERROR_NOTE = ("This is a failure of the grading machine, not of your notebook: "
                     "nothing was held against you, and it will be graded again.")


def feedback_text(result):
    """The student's feedback (Markdown): points and the checker's sentence per part."""
    lines = [f"# {escape(result['set'])}: feedback for {escape(result['student'])}", "",
             f"**Total: {num(result['total'])} / {num(result['max'])} points**", ""]
    if result["status"] != "ok":
        lines += [f"Status: {escape(student_status(result['status']))}.", ""]
    if result["status"].startswith("grader error"):
        lines += [GRADER_ERROR_NOTE, ""]
    lines += [escape(n) for n in result.get("submission_notes") or []]
    lines += [""] if result.get("submission_notes") else []
    for pid, p in result["parts"].items():
        lines += [f"## {escape(pid)}: {num(p['points'])} / {num(p['max'])}", "",
                  escape(p["message"], limit=MESSAGE_LIMIT)]
        lines += [""] + [f"- {escape(n, limit=MESSAGE_LIMIT)}" for n in p["notes"]] \
            if p["notes"] else []
        lines.append("")
    if result["problems"]:
        lines += ["## What did not run", ""]
        if result.get("first_error"):
            lines += [f"The first error: {escape(result['first_error'])}. Later errors may "
                      "be its consequences: fix this one first.", ""]
        lines += [f"- {sentence(student_status(x))}" for x in result["problems"]]
        lines.append("")
    if result.get("isolation") == "none":
        lines += ["_(Graded without a sandbox, as a trusted notebook: `--unsafe`.)_", ""]
    return "\n".join(lines)


def student_status(status):
    """The status as the student reads it: an exception named by the student's own code
    (``MyError_0_1234 in cell 7``) is "an exception of your own", so no class name made up
    from the hidden inputs (or anything else the kernel saw) reaches the student; the teacher's
    grades.csv keeps the name."""
    import re

    from ..checks._core import raised_name

    def one(piece):
        m = re.match(r"([\w.]+) in (cell \d+|the check of part \w+)(.*)$", piece)
        if not m:   # "syntax error in cell 4", "timed out ...": the grader's own words
            return piece
        return f"{raised_name(m.group(1))} in {m.group(2)}{m.group(3)}"
    return "; ".join(one(piece) for piece in str(status).split("; "))


def sentence(problem, markdown=True):
    """A problem of a result (``timed out in cell 5``) as an escaped sentence."""
    text = escape(problem, markdown=markdown)
    return text[:1].upper() + text[1:] + "."


def num(x):
    return f"{x:g}"
