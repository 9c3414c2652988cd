"""The lessons as shipped: the standard kernelspec, no timings or scripts in the stored
outputs, and "your turn" tasks that are unanswered as stored and whose solutions pass.

A task is four cells: the task (Markdown), the answer cell (tagged ``your-turn``, holding a
placeholder), the check cell (one call of a course checker), and the solution (Markdown, a
``<details>`` block with one ```python fence). A "find the error" task also defines the wrong
answer it asks about as ``classmate_Tn``: the check must reject it.
"""
import pathlib
import re

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
LESSONS = sorted(ROOT.glob("notebooks/0*.ipynb"))
KERNELSPEC = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}
FENCE = re.compile(r"```python\n(.*?)```", re.S)


def tasks(nb):
    """(answer index, check index, solution code) for every your-turn task of ``nb``."""
    found = []
    for i, cell in enumerate(nb.cells):
        if "your-turn" in cell.metadata.get("tags", []):
            check, solution = nb.cells[i + 1], nb.cells[i + 2]
            assert check.cell_type == "code" and "check_" in check.source, check.source
            assert solution.cell_type == "markdown" and "<details><summary>Solution" in solution.source
            found.append((i, i + 1, FENCE.search(solution.source).group(1)))
    return found


def classmate_check(nb, answer, check):
    """A copy of the check cell judging the classmate's answer, if the task has one."""
    name = re.search(r"^classmate_T\d+\b", nb.cells[answer].source, re.M)
    if not name:
        return None
    call = nb.cells[check].source
    first_arg = re.match(r"check_\w+\((\w+)", call).group(1)
    return nbformat.v4.new_code_cell(call.replace(first_arg, name.group(0), 1))


def stream_text(cell):
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.name)
def test_metadata_is_standard_and_outputs_are_static(path):
    nb = nbformat.read(path, 4)
    assert nb.metadata["kernelspec"] == KERNELSPEC      # JupyterLab would rewrite anything else
    for cell in nb.cells:
        assert "execution" not in cell.metadata, cell.get("id")
    text = path.read_text()
    assert "<script" not in text and "application/javascript" not in text
    for cell in nb.cells:                   # a widget shows its picture where it cannot run
        for out in cell.get("outputs", []):
            if "application/vnd.jupyter.widget-view+json" in out.get("data", {}):
                assert "image/png" in out["data"], cell.get("id")


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.name)
def test_tasks_are_stored_unanswered(path):
    nb = nbformat.read(path, 4)
    found = tasks(nb)
    assert len(found) >= 3, f"{path.name}: {len(found)} your-turn tasks"
    for answer, check, _ in found:
        assert "None" in nb.cells[answer].source
        assert stream_text(nb.cells[check]).startswith("✘ Not answered yet."), nb.cells[check].source


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.name)
def test_solutions_pass_and_classmates_fail(path):
    nb = nbformat.read(path, 4)
    found = tasks(nb)
    classmates = {check: classmate_check(nb, answer, check) for answer, check, _ in found}
    for answer, _, solution in found:   # the task's own definitions, then the solution
        nb.cells[answer].source += "\n" + solution
    for check in sorted((c for c in classmates if classmates[c]), reverse=True):
        nb.cells.insert(check + 1, classmates[check])
    NotebookClient(nb, timeout=60, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    checks = [c for c in nb.cells if c.cell_type == "code" and re.search(r"^check_", c.source, re.M)]
    for cell in checks:
        verdict = stream_text(cell)
        if "classmate_T" in cell.source:
            assert verdict.startswith("✘") and "Not answered" not in verdict, (cell.source, verdict)
        else:
            assert verdict.startswith("✔ Correct."), (cell.source, verdict)
    assert len(checks) == len(found) + sum(map(bool, classmates.values()))
