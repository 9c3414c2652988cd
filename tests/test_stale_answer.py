"""The self-check does not judge a value left over from an earlier run of a failing cell."""
import copy
from pathlib import Path

import nbformat
from nbclient import NotebookClient

RELEASE = Path(__file__).resolve().parents[1] / "exercises" / "release" / "composition.ipynb"
GOOD = ("# ANSWER compose_fixed\nR_fixed = rl.rotx(a3, degrees=True) @ rl.roty(a2, degrees=True)"
        " @ rl.rotz(a1, degrees=True)")


def test_a_failing_answer_cell_is_named_not_its_old_value():
    nb = nbformat.read(RELEASE, as_version=4)
    i = next(k for k, c in enumerate(nb.cells) if c.source.startswith("# ANSWER compose_fixed"))
    check = nb.cells[i + 1]
    runs = [nbformat.v4.new_code_cell(GOOD), copy.deepcopy(check),
            nbformat.v4.new_code_cell(GOOD.replace(" @ rl.rotz", " @@ rl.rotz")),  # syntax error
            copy.deepcopy(check),
            nbformat.v4.new_code_cell(GOOD.replace("rl.rotx(", "rl.rotq(")),        # AttributeError
            copy.deepcopy(check),
            nbformat.v4.new_code_cell(GOOD), copy.deepcopy(check)]
    nb.cells[i:] = runs
    NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=True).execute(
        cwd=str(RELEASE.parent))
    said = ["".join(o.get("text", "") for o in c.outputs) for c in nb.cells[i:][1::2]]
    assert said[0].startswith("✔") and said[3].startswith("✔"), said
    for line in said[1:3]:
        assert "Your answer cell (# ANSWER compose_fixed) raised an error when you last ran it" \
            in line, line
