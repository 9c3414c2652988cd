"""Gradescope's ``results.json`` for one graded submission.

Gradescope reads ``/autograder/results/results.json``: a top-level ``score``,
``execution_time``, ``output``, ``visibility`` and one test per graded part (``name``,
``score``, ``max_score``, ``status``, ``output``, ``visibility``).
"""
from .escape import escape
from .feedback import num, sentence

VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")


def results_json(result, seconds, visibility="visible", graded_file=None):
    """Gradescope's results dict for one graded submission (a result of :mod:`..grade`).

    `visibility` applies to every part test (the teacher's choice, e.g. ``after_due_date``);
    the overall score and status stay visible. `graded_file` names the notebook graded
    when several were submitted."""
    tests = [{"name": f"{pid} ({num(p['max'])} pt)", "score": p["points"],
              "max_score": p["max"], "status": "passed" if p["points"] >= p["max"] else "failed",
              "output": "\n".join(escape(t, markdown=False) for t in [p["message"], *p["notes"]]),
              "visibility": visibility}
             for pid, p in result["parts"].items()]
    output = f"Status: {escape(result['status'], markdown=False)}."
    if graded_file:
        output += f"\nGraded notebook: {escape(graded_file, markdown=False)}."
    if result["problems"]:
        output += "\n" + "\n".join(sentence(x, markdown=False) for x in result["problems"])
    return {"score": result["total"], "execution_time": round(seconds, 2), "output": output,
            "visibility": "visible", "tests": tests}
