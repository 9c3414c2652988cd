"""`release` validates each set before writing it, and `grade` refuses a set that fails.

Each broken variant of the tiny set of tests/test_grade.py (a keyword typo, a wrong
convention, a non-rotation HIDDEN input, an incomplete solution region, a missing or extra
HIDDEN cell, a notebook variable in a check) is released next to a valid set: exit 1, one
line naming set, part and reason, no traceback, nothing written for the broken set, the
valid one written.
"""
import shutil

import nbformat
import pytest

from rotlib.course.__main__ import main
from rotlib.course.author.validate import region_errors, static_errors
from rotlib.course.release.write import ROOT
from test_grade import CELL_TIMEOUT, CHECK_FIXED, CHECK_ZYZ, HIDDEN_ZYZ, answer_fixed, \
    solved, source_notebook, with_cells


def variant(**changes):
    """The tiny source with cells replaced by index ({"c3": source, "c6": None deletes})."""
    return with_cells(source_notebook(), **changes)


BROKEN = {
    "typo": (variant(c3=CHECK_FIXED.replace("steps=", "stepz=")), "fixed", "'stepz'"),
    "convention": (variant(c5=CHECK_ZYZ.replace('"zyz"', '"zxz"')), "zyz",
                   "rejects its problem data (KeyError: 'zxz')"),
    "wrong_data": (variant(c3=CHECK_FIXED.replace('("z", 90', '("z", 45')), "fixed",
                   "earns 0 / 2, not full marks"),
    "bad_hidden": (variant(c6=HIDDEN_ZYZ + "\nHIDDEN += [2 * np.eye(3)]"), "zyz",
                   "HIDDEN input 6 (counting from 0) is not a rotation matrix"),
    "no_region": (variant(c2="# ANSWER fixed\nR_fixed = rl.rotx(1)"), "fixed",
                  "no solution region"),
    "no_end": (variant(c2=answer_fixed().replace("### END SOLUTION", "x = 1")), "fixed",
               "has no ### END SOLUTION"),
    "no_hidden": (variant(c6=None), "zyz", "needs a '# HIDDEN zyz' cell"),
    "hidden_on_value": (variant(c6=HIDDEN_ZYZ.replace("HIDDEN zyz", "HIDDEN fixed")), "fixed",
                        "a HIDDEN cell is for function parts only"),
    "notebook_variable": (variant(c3="# CHECK fixed 2\ncheck_matrix(R_fixed, steps=STEPS)"),
                          "fixed", "only literals, np, rl and pi"),
    "bad_data": (variant(c3="# CHECK fixed 2\ncheck_matrix(R_fixed, steps=rl.no_such(1))"),
                 "fixed", "does not evaluate"),
}


@pytest.fixture(scope="module")
def released(tmp_path_factory):
    """All broken variants and the valid tiny set in one exercises folder, released once."""
    root = tmp_path_factory.mktemp("exercises")
    (root / "source").mkdir()
    nbformat.write(source_notebook(), root / "source" / "tiny.ipynb")
    for name, (nb, _, _) in BROKEN.items():
        nbformat.write(nb, root / "source" / f"{name}.ipynb")
    return root


def run_release(root, capsys, *extra):
    code = main(["release", "--root", str(root), *extra])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


@pytest.fixture(scope="module")
def outcome(released):
    import io
    import contextlib
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["release", "--root", str(released)])
    return code, err.getvalue()


def test_a_broken_set_is_refused_and_the_others_written(released, outcome):
    code, err = outcome
    assert code == 1
    assert "Traceback" not in err
    assert (released / "release" / "tiny.ipynb").is_file()
    for name in BROKEN:
        assert not (released / "release" / f"{name}.ipynb").exists(), name


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_each_error_names_set_part_and_reason(outcome, name):
    _, part, reason = BROKEN[name]
    lines = [ln for ln in outcome[1].splitlines() if ln.startswith(f"release: refused: {name}:")]
    assert lines, outcome[1]
    assert any(f"part {part}" in ln and reason in ln for ln in lines), lines


def test_region_errors():
    assert region_errors("x\n### BEGIN SOLUTION\ny\n### END SOLUTION") == []
    assert "no ### END" in region_errors("### BEGIN SOLUTION\ny")[0]
    assert "without a ### BEGIN" in region_errors("### END SOLUTION\n")[0]
    assert "inside the region" in region_errors(
        "### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION")[0]
    assert "no solution region" in region_errors("x = 1")[0]


def test_markers_outside_an_answer_cell(tmp_path):
    nb = variant(c1="import numpy as np\n### BEGIN SOLUTION\nsecret = 1\n### END SOLUTION\n"
                    + source_notebook().cells[1].source)
    nbformat.write(nb, tmp_path / "leaky.ipynb")
    assert any("cell 2 has solution markers" in e for e in static_errors(tmp_path / "leaky.ipynb"))


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "source").glob("*.ipynb")))
def test_the_real_sets_are_valid(name):
    assert static_errors(ROOT / "source" / f"{name}.ipynb") == []


def test_check_mode_validates_too(released, capsys):
    code, text = run_release(released, capsys, "--check")
    assert code == 1 and "refused: typo: part fixed" in text


# -- grade refuses a set that is not fit to grade ----------------------------------------------

def test_grade_refuses_an_out_of_date_release_unless_forced(tmp_path, capsys):
    root = tmp_path / "exercises"
    (root / "source").mkdir(parents=True)
    nbformat.write(source_notebook(), root / "source" / "tiny.ipynb")
    assert run_release(root, capsys)[0] == 0
    nb = source_notebook()
    nb.cells[0].source += "\n\nA new sentence in the prompt."
    nbformat.write(nb, root / "source" / "tiny.ipynb")
    subs = tmp_path / "subs"
    subs.mkdir()
    nbformat.write(solved(), subs / "alice.ipynb")
    args = ["grade", "tiny", str(subs), "--out", str(tmp_path / "out"), "--source",
            str(root / "source" / "tiny.ipynb"), "--cell-timeout", str(CELL_TIMEOUT)]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "refused" in err and "out of date" in err and "--force" in err
    assert not (tmp_path / "out").exists()
    assert main(args + ["--force"]) == 0
    assert "warning (--force)" in capsys.readouterr().err
    shutil.rmtree(tmp_path / "out")
    assert run_release(root, capsys)[0] == 0
    assert main(args) == 0


def test_grade_refuses_a_source_without_full_marks(tmp_path, capsys):
    source = tmp_path / "tiny.ipynb"
    nbformat.write(BROKEN["wrong_data"][0], source)
    subs = tmp_path / "subs"
    subs.mkdir()
    nbformat.write(solved(), subs / "alice.ipynb")
    args = ["grade", "tiny", str(subs), "--out", str(tmp_path / "out"), "--source", str(source)]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "part fixed" in err and "not full marks" in err
    assert main(args + ["--force"]) == 0


@pytest.mark.parametrize("line, reason", [
    ("<!-- WRITTEN why_lock -->", "malformed WRITTEN line '<!-- WRITTEN why_lock -->'"),
    ("<!-- WRITEN why_lock 2 -->", "unknown role word 'WRITEN'"),
    ("# CHEKC fixed 2", "did you mean CHECK?"),
])
def test_malformed_role_lines_are_refused_one_line_each(tmp_path, capsys, line, reason):
    """A WRITTEN line without points once crashed release; a misspelt role word released
    with exit 0 and the part silently gone. Each is one line naming set, part and reason."""
    root = tmp_path / "exercises"
    (root / "source").mkdir(parents=True)
    nb = source_notebook()
    nb.cells.append(nbformat.v4.new_markdown_cell(line + "\n*Your answer:*"))
    nb.cells.append(nbformat.v4.new_markdown_cell("<!-- WRITTEN other -->"))
    nbformat.write(nb, root / "source" / "roles.ipynb")
    code, text = run_release(root, capsys)
    lines = [ln for ln in text.splitlines() if ln.startswith("release: refused: roles:")]
    assert code == 1 and "Traceback" not in text
    assert any(reason in ln and "part " in ln for ln in lines), lines
    assert any("part other" in ln for ln in lines), lines          # every bad line is named
    assert not (root / "release" / "roles.ipynb").exists()
