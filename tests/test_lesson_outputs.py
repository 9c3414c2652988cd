"""What a learner sees on first open, and the lessons' "your turn" tasks.

A fresh clone's notebooks are untrusted in JupyterLab (stored scripts do not run) and a
static render (nbconvert HTML, GitHub) runs nothing: a stored output that needs JavaScript is
a broken picture there. The "your turn" tasks are stored unanswered, and their solutions
(one click away, in a <details> block) must pass their own checks.
"""
import io
import json
import pathlib
import re

import nbformat
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted([*ROOT.glob("notebooks/*.ipynb"), *ROOT.glob("exercises/*/*.ipynb")])
#: lessons whose "your turn" tasks are tested here (the others are on their way)
LESSONS_WITH_TASKS = ["01_fixed_vs_current_frame", "02_parameterizations", "03_zyz_euler_angles"]
STANDARD_KERNELSPEC = {"name": "python3", "display_name": "Python 3 (ipykernel)",
                       "language": "python"}


def outputs(nb):
    for n, cell in enumerate(nb["cells"]):
        for out in cell.get("outputs", []):
            yield n, out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_stored_output_needs_javascript(path):
    nb = json.loads(path.read_text())
    for n, out in outputs(nb):
        data = out.get("data", {})
        html = "".join(data.get("text/html", ""))
        assert "application/javascript" not in data, f"cell {n}: a JavaScript output"
        assert "<script" not in html.lower(), f"cell {n}: HTML with a <script>"


def lesson(name):
    return nbformat.read(ROOT / "notebooks" / f"{name}.ipynb", as_version=4)


@pytest.mark.parametrize("name", LESSONS_WITH_TASKS)
def test_lessons_store_the_standard_kernelspec_and_no_widget_state(name):
    # JupyterLab rewrites any other spec on open, and the notebook shows as modified
    nb = lesson(name)
    assert dict(nb.metadata.kernelspec) == STANDARD_KERNELSPEC
    assert "widgets" not in nb.metadata


def test_lesson_01_stores_an_animated_image():
    from PIL import Image
    import base64

    animated = []
    for _, out in outputs(lesson("01_fixed_vs_current_frame")):
        png = out.get("data", {}).get("image/png")
        if png:
            with Image.open(io.BytesIO(base64.b64decode(png))) as image:
                if getattr(image, "is_animated", False):
                    animated.append(image.n_frames)
    assert animated and animated[0] > 10, "no animated PNG among lesson 01's outputs"


def test_widget_outputs_carry_a_picture():
    # where widgets cannot be shown (untrusted, static) the picture is shown instead
    for path in sorted(ROOT.glob("notebooks/*.ipynb")):
        for n, out in outputs(json.loads(path.read_text())):
            data = out.get("data", {})
            if "application/vnd.jupyter.widget-view+json" in data:
                assert "image/png" in data, f"{path.name} cell {n}: a widget without a picture"


FENCE = re.compile(r"```python\n(.*?)```", re.S)


def tasks(nb):
    """(answer index, check index, solution code) of each "your turn" task: the answer cell
    (tagged ``your-turn``, a placeholder ``= None``), the check cell (one call of a course
    checker), then the solution (Markdown, a <details> block with one ```python fence). A
    "find the error" task also defines the wrong answer it asks about as ``classmate_Tn``.
    (The convention of tests/test_lessons_b.py, for lessons 04-06.)"""
    found = []
    for n, cell in enumerate(nb.cells):
        if "your-turn" in cell.metadata.get("tags", []):
            check, solution = nb.cells[n + 1], nb.cells[n + 2]
            assert check.cell_type == "code" and check.source.startswith("check_"), check.source
            assert solution.source.startswith("<details><summary>Solution</summary>"), n + 2
            found.append((n, n + 1, FENCE.search(solution.source).group(1)))
    return found


def stream_text(cell):
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


@pytest.mark.parametrize("name", LESSONS_WITH_TASKS)
def test_every_lesson_has_three_tasks_stored_unanswered(name):
    nb = lesson(name)
    found = tasks(nb)
    assert len(found) >= 3
    for answer, check, _ in found:
        assert re.search(r"^\w+ = None\b", nb.cells[answer].source, re.M), nb.cells[answer].source
        text = stream_text(nb.cells[check])
        assert text.startswith("✘ Not answered yet."), f"cell {check}: stored {text!r}"


@pytest.mark.parametrize("name", LESSONS_WITH_TASKS)
def test_solutions_pass_and_the_classmates_answers_fail(name):
    from nbclient import NotebookClient

    nb = lesson(name)
    found = tasks(nb)
    judged = []                                   # (check cell, its answer is right)
    for answer, check, solution in reversed(found):
        nb.cells[answer].source += "\n" + solution   # the task's own lines, then the solution
        judged.append((nb.cells[check], True))
        classmate = re.search(r"^classmate_T\d+\b", nb.cells[answer].source, re.M)
        if classmate:                             # the same check, on the wrong answer
            call = nb.cells[check].source
            first = re.match(r"check_\w+\((\w+)", call).group(1)
            wrong = nbformat.v4.new_code_cell(call.replace(first, classmate.group(0), 1))
            nb.cells.insert(check + 1, wrong)
            judged.append((wrong, False))
    assert sum(not right for _, right in judged) >= 1      # at least one "find the error"
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    for cell, right in judged:
        verdict = stream_text(cell)
        if right:
            assert verdict.startswith("✔ Correct."), (cell.source, verdict)
        else:
            assert verdict.startswith("✘") and "Not answered" not in verdict, (cell.source, verdict)
