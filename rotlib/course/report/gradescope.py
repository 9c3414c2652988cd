"""Gradescope's ``results.json`` for one graded submission.

Gradescope reads ``/autograder/results/results.json``: a top-level ``score``,
``execution_time``, ``output``, ``visibility`` and one test per graded part (``name``,
``score``, ``max_score``, ``status``, ``output``, ``visibility``).

A WRITTEN part is graded by hand in Gradescope: give it a question of its own in the
assignment's outline, worth the part's points, beside the autograder's. Its test here counts
nothing (``max_score`` 0: the autograder's score is the autograded parts' alone, so nothing
is counted twice) and says that its points are pending manual grading, as does ``output``.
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
             for pid, p in result["parts"].items() if not p.get("written")]
    written = pending_written(result)
    tests += [{"name": f"{pid} ({num(points)} pt, graded by hand)", "score": 0.0,
               "max_score": 0.0, "output": f"{num(points)} points pending manual grading: "
                                           "your teacher grades this answer in Gradescope.",
               "visibility": visibility} for pid, points in written]
    output = f"Status: {escape(result['status'], markdown=False)}."
    if written:
        output += ("\nPending manual grading: " + ", ".join(f"{pid} ({num(points)} pt)"
                                                           for pid, points in written) + ".")
    if graded_file:
        output += f"\nGraded notebook: {escape(graded_file, markdown=False)}."
    if result["problems"]:
        output += "\n" + "\n".join(sentence(x, markdown=False) for x in result["problems"])
    return {"score": result["total"], "execution_time": round(seconds, 2), "output": output,
            "visibility": "visible", "tests": tests}


def pending_written(result):
    """``[(part, points)]`` of the result's written parts (graded by hand, not here)."""
    return [(pid, float(w["max"])) for pid, w in (result.get("written") or {}).items()]
