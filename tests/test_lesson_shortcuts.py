"""A lesson task rejects the wrong method it is about, not only the wrong number.

Each case runs, in a kernel, the cells a task needs (the lesson's imports, what defines its
data, the answer cell with a wrong answer appended, the check cell) and expects the check to
say ✘ (and, where given, to name the mistake):

* lesson 07, your turn 4: a scalar-first quaternion reversed, ``q[::-1]``, is not the reorder
  to ROS's (x, y, z, w); on an axis with x = z the two agree, so the task's axis has x != z;
* lesson 03, your turn 3 (theta = pi): the text's general formulas typed literally give
  psi = Atan2(-r31, r32) = Atan2(-0.0, 0) = pi on a matrix with exact zeros, a wrong answer;
* lesson 01, your turn 4 and lesson 03, your turn 1 name a forbidden shortcut (``rl.compose``,
  ``rl.matrix_to_zyz``), and the check names it when it is used.
"""
import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"

CASES = {
    "07 q[::-1] is not the reorder": (
        "07_quaternions_and_exponential_coordinates.ipynb", ["l07-01"], "l07-t4-answer",
        "q_T4 = np.array([0.0, 0.5, 0.5, np.sqrt(0.5)])\n"
        "q_first = q_T4[[3, 0, 1, 2]]            # the right quaternion, scalar first\n"
        "q_T4 = q_first[::-1]                     # reversed, not reordered", "l07-t4-check", ""),
    "03 the text's formulas at theta = pi": (
        "03_zyz_euler_angles.ipynb", ["l03-01"], "t03-3a",
        "angles_3 = [np.arctan2(R_flip[1, 2], R_flip[0, 2]),\n"
        "            np.arctan2(np.sqrt(1 - R_flip[2, 2]**2), R_flip[2, 2]),\n"
        "            np.arctan2(R_flip[2, 1], -R_flip[2, 0])]", "t03-3c", ""),
    "03 rl.matrix_to_zyz where the text's formulas are asked": (
        "03_zyz_euler_angles.ipynb", ["l03-01"], "t03-1a",
        "angles_1 = rl.matrix_to_zyz(R_task)", "t03-1c", "matrix_to_zyz"),
    "03 the lesson's own naive function where the text's formulas are asked": (
        "03_zyz_euler_angles.ipynb", ["l03-01"], "t03-1a",
        "from rotlib.plot.accuracy import naive_matrix_to_zyz as text_formulas\n"
        "angles_1 = text_formulas(R_task)", "t03-1c", "rotlib.plot.accuracy"),
    "01 rl.compose where basic rotations are asked": (
        "01_fixed_vs_current_frame.ipynb", ["c01", "c25"], "c29",
        "R_d = rl.compose(numeric_steps, degrees=True)", "c29c", "compose"),
}


def cell(nb, cell_id):
    return next(c for c in nb.cells if c.get("id") == cell_id)


def verdict(notebook, setup, answer, wrong, check):
    nb = nbformat.read(NOTEBOOKS / notebook, 4)
    cells = [nbformat.v4.new_code_cell(cell(nb, i).source) for i in setup]
    cells.append(nbformat.v4.new_code_cell(cell(nb, answer).source + "\n" + wrong))
    cells.append(nbformat.v4.new_code_cell(cell(nb, check).source))
    mini = nbformat.v4.new_notebook(cells=cells, metadata=nb.metadata)
    NotebookClient(mini, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    return "".join(o.get("text", "") for o in mini.cells[-1].outputs if o.output_type == "stream")


@pytest.mark.parametrize("case", CASES)
def test_the_wrong_method_is_rejected(case):
    notebook, setup, answer, wrong, check, named = CASES[case]
    text = verdict(notebook, setup, answer, wrong, check)
    assert text.startswith("✘") and "Not answered" not in text, text
    assert named in text, text
