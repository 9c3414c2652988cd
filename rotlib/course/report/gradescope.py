"""Gradescope's ``results.json`` for one graded submission.

Gradescope reads ``/autograder/results/results.json``: a top-level ``score``,
``execution_time``, ``output``, ``visibility`` and one test per graded part (``name``,
``score``, ``max_score``, ``status``, ``output``, ``visibility``).
"""
from .escape import escape
from .feedback import num, sentence


def results_json(result, seconds):
    """Gradescope's results dict for one graded submission (a result of :mod:`..grade`)."""
    tests = [{"name": f"{pid} ({num(p['max'])} pt)", "score": p["points"],
              "max_score": p["max"], "status": "passed" if p["points"] >= p["max"] else "failed",
              "output": "\n".join(escape(t, markdown=False) for t in [p["message"], *p["notes"]]),
              "visibility": "visible"}
             for pid, p in result["parts"].items()]
    output = f"Status: {escape(result['status'], markdown=False)}."
    if result["problems"]:
        output += "\n" + "\n".join(sentence(x, markdown=False) for x in result["problems"])
    return {"score": result["total"], "execution_time": round(seconds, 2), "output": output,
            "visibility": "visible", "tests": tests}
