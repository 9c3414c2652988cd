"""The student's feedback file, and the few words shared by every report."""


def feedback_text(result):
    """The student's feedback (Markdown): points and the checker's sentence per part."""
    lines = [f"# {result['set']}: feedback for {result['student']}", "",
             f"**Total: {num(result['total'])} / {num(result['max'])} points**", ""]
    if result["status"] != "ok":
        lines += [f"Status: {result['status']}.", ""]
    for pid, p in result["parts"].items():
        lines += [f"## {pid}: {num(p['points'])} / {num(p['max'])}", "", p["message"]]
        lines += [""] + [f"- {n}" for n in p["notes"]] if p["notes"] else []
        lines.append("")
    if result["problems"]:
        lines += ["## What did not run", ""] + [f"- {sentence(x)}" for x in result["problems"]]
        lines.append("")
    if result.get("unsandboxed"):
        lines += ["_(Graded without the Landlock sandbox: it is not available here.)_", ""]
    return "\n".join(lines)


def sentence(problem):
    return problem[0].upper() + problem[1:] + "."


def num(x):
    return f"{x:g}"


