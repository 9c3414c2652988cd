"""Every assertion of every lesson can fail: a change that breaks its claim makes it fail.

A lesson's proof is its assertions (nbval fails the lesson when one fails). For each one,
tests/notebook_mutations.py tries small changes of the claim (a sign swapped, a number
perturbed, two compared things made equal) in the asserted expression and in the computation
before it in the same cell; at least one must make the assertion false. Lessons added later
(``notebooks/*.ipynb``) are covered without a change here.
"""
import pathlib

import pytest

from notebook_mutations import mutation_report

ROOT = pathlib.Path(__file__).resolve().parents[1]
LESSONS = sorted(ROOT.glob("notebooks/*.ipynb"))


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_every_assertion_can_fail(path):
    report = mutation_report(path)
    assert report, f"{path.name} asserts nothing"
    survivors = [a.label for a in report if not a.killed_by]
    assert not survivors, (f"{len(survivors)} of {len(report)} assertions hold under every change "
                           "of their claim:\n" + "\n".join(survivors))


def test_a_tautology_is_caught(tmp_path):
    # the harness itself: an assertion that cannot fail survives, one that can is killed
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import numpy as np\nG = np.ones((3, 3))\nassert (G == G.T).all()"),
                nbformat.v4.new_code_cell("x = 0.5\nassert abs(np.sin(x) ** 2 + np.cos(x) ** 2 - 1) < 1e-15"),
                nbformat.v4.new_code_cell("try:\n    1 / 1\nexcept ZeroDivisionError:\n    assert True")]
    path = tmp_path / "t.ipynb"
    nbformat.write(nb, path)
    report = mutation_report(path)
    assert [bool(a.killed_by) for a in report] == [False, True, False]
