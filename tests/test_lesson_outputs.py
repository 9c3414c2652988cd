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


SOLUTION = re.compile(r"<details><summary>Solution</summary>.*?```python\n(.*?)```.*?</details>",
                      re.S)


def tasks(nb):
    """(answer cell index, check cell index, solution source) of each "your turn" task:
    a Markdown cell with a solution, then the answer cell, then the check cell."""
    found = []
    for n, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown" and "Your turn" in cell.source:
            match = SOLUTION.search(cell.source)
            assert match, f"cell {n}: a task without a <details> solution"
            found.append((n + 1, n + 2, match.group(1)))
    return found


@pytest.mark.parametrize("name", LESSONS_WITH_TASKS)
def test_every_lesson_has_three_tasks_stored_unanswered(name):
    nb = lesson(name)
    found = tasks(nb)
    assert len(found) >= 3
    for answer, check, _ in found:
        assert "None" in nb.cells[answer].source, f"cell {answer}: not stored unanswered"
        assert "check_" in nb.cells[check].source, f"cell {check}: not a check"
        text = "".join(o.get("text", "") for o in nb.cells[check].outputs)
        assert text.startswith("✘ Not answered yet."), f"cell {check}: stored {text!r}"


@pytest.mark.parametrize("name", LESSONS_WITH_TASKS)
def test_the_solutions_pass_their_checks(name):
    from nbclient import NotebookClient

    nb = lesson(name)
    found = tasks(nb)
    for answer, _, solution in found:
        # the solution replaces the placeholder line ("... = None  # your answer")
        lines = nb.cells[answer].source.splitlines()
        (blank,) = [i for i, line in enumerate(lines) if re.match(r"\w+ = None\b", line)]
        nb.cells[answer].source = "\n".join(lines[:blank] + [solution] + lines[blank + 1:])
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    for _, check, _ in found:
        text = "".join(o.get("text", "") for o in nb.cells[check].outputs)
        assert text.startswith("✔ Correct."), f"cell {check}: {text!r}"
