"""The student's feedback file, and the few words shared by every report.

Every text that may come from the kernel or the student's files (messages, notes, statuses,
the student id) goes through :func:`~.escape.escape`: one line, cut, no Markdown of its own.
"""
from .escape import escape

GRADER_ERROR_NOTE = ("This is a failure of the grading machine, not of your notebook: "
                     "nothing was held against you, and it will be graded again.")


def feedback_text(result):
    """The student's feedback (Markdown): points and the checker's sentence per part."""
    lines = [f"# {escape(result['set'])}: feedback for {escape(result['student'])}", "",
             f"**Total: {num(result['total'])} / {num(result['max'])} points**", ""]
    if result["status"] != "ok":
        lines += [f"Status: {escape(result['status'])}.", ""]
    if result["status"].startswith("grader error"):
        lines += [GRADER_ERROR_NOTE, ""]
    lines += [escape(n) for n in result.get("submission_notes") or []]
    lines += [""] if result.get("submission_notes") else []
    for pid, p in result["parts"].items():
        lines += [f"## {escape(pid)}: {num(p['points'])} / {num(p['max'])}", "",
                  escape(p["message"])]
        lines += [""] + [f"- {escape(n)}" for n in p["notes"]] if p["notes"] else []
        lines.append("")
    if result["problems"]:
        lines += ["## What did not run", ""]
        if result.get("first_error"):
            lines += [f"The first error: {escape(result['first_error'])}. Later errors may "
                      "only be its consequences: fix this one first.", ""]
        lines += [f"- {sentence(x)}" for x in result["problems"]]
        lines.append("")
    mode = result.get("isolation")
    if mode == "landlock":
        lines += ["_(Graded with the Landlock sandbox only: bubblewrap's namespaces are not "
                  "available on the grading machine.)_", ""]
    elif mode == "none" or (mode is None and result.get("unsandboxed")):
        lines += ["_(Graded without the Landlock sandbox: it is not available here.)_", ""]
    return "\n".join(lines)


def sentence(problem, markdown=True):
    """A problem of a result (``timed out in cell 5``) as an escaped sentence."""
    text = escape(problem, markdown=markdown)
    return text[:1].upper() + text[1:] + "."


def num(x):
    return f"{x:g}"
