"""`python -m rotlib.course release`: up to date, deterministic, and free of answers."""
import json
import shutil
import subprocess
import sys

import nbformat
import pytest

from rotlib.course.__main__ import main
from rotlib.course.author.format import (PLACEHOLDER, cell_role, load_source, parse_role,
                                  solution_lines, strip_solution)
from rotlib.course.release.write import release_all, release_notebook

from test_checks import EXERCISES, SETS


def test_release_folder_is_what_the_command_generates():
    assert release_all(EXERCISES, check=True) == []
    for name in SETS:
        text = (EXERCISES / "release" / f"{name}.ipynb").read_text(encoding="utf-8")
        assert text == release_notebook(EXERCISES / "source" / f"{name}.ipynb")


def test_command_is_deterministic_and_check_mode_works(tmp_path):
    shutil.copytree(EXERCISES / "source", tmp_path / "source")
    args = ["release", "--root", str(tmp_path)]
    assert main(args + ["--check"]) == 1                       # nothing released yet
    cli = subprocess.run([sys.executable, "-m", "rotlib.course", *args], capture_output=True)
    assert cli.returncode == 0
    first = {p.name: p.read_bytes() for p in (tmp_path / "release").glob("*.ipynb")}
    assert main(args) == 0 and main(args + ["--check"]) == 0
    assert first == {p.name: p.read_bytes() for p in (tmp_path / "release").glob("*.ipynb")}
    assert sorted(first) == sorted(f"{n}.ipynb" for n in SETS)


def _solution_only_lines(source_nb):
    """Solution lines of the source that appear nowhere else in it (so must not leak)."""
    solutions, others = set(), set()
    for cell in source_nb.cells:
        sol = {ln.strip() for ln in solution_lines(cell.source) if ln.strip()}
        solutions |= sol
        others |= {ln.strip() for ln in strip_solution(cell.source).splitlines()}
    return {ln for ln in solutions - others if len(ln) > 8}


@pytest.mark.parametrize("name", SETS)
def test_release_holds_no_answer(name):
    source = load_source(EXERCISES / "source" / f"{name}.ipynb")
    text = (EXERCISES / "release" / f"{name}.ipynb").read_text(encoding="utf-8")
    release = nbformat.reads(text, as_version=4)
    for line in _solution_only_lines(source.notebook):
        assert line not in text, line
    for cell in source.notebook.cells:
        for out in cell.get("outputs", []):
            shown = out.get("text") or out.get("data", {}).get("text/plain", "")
            for line in shown.splitlines():
                if len(line.strip()) > 8:
                    assert line.strip() not in text, line
        if cell_role(cell) and cell_role(cell).role == "HIDDEN":
            assert cell.source.split("\n", 1)[1].strip() not in text
    assert "BEGIN SOLUTION" not in text and "# HIDDEN" not in text
    for cell in release.cells:
        assert cell.get("outputs", []) == [] and cell.get("execution_count") is None
    nbformat.validate(release)


@pytest.mark.parametrize("name", SETS)
def test_release_cells_carry_ids_and_roles(name):
    source = load_source(EXERCISES / "source" / f"{name}.ipynb")
    release = nbformat.read(EXERCISES / "release" / f"{name}.ipynb", as_version=4)
    source_ids = {c["id"] for c in source.notebook.cells}
    for cell in release.cells:
        assert cell["id"] in source_ids
        role = cell_role(cell)
        if role:
            assert cell.metadata["rotlib"] == {"set": name, "role": role.role, "part": role.part}
        else:
            assert "rotlib" not in cell.metadata
    parts = {c.metadata["rotlib"]["part"] for c in release.cells if "rotlib" in c.metadata}
    assert parts == {p.id for p in source.parts}
    assert set(json.loads(json.dumps(release.metadata))) == {"kernelspec", "language_info"}


def test_strip_solution_puts_a_placeholder_in_an_emptied_body():
    src = ('# ANSWER f\ndef f(R):\n    """Doc."""\n    ### BEGIN SOLUTION\n    return R\n'
           '    ### END SOLUTION\n\nx = None  # keep\n### BEGIN SOLUTION\nx = f(1)\n### END SOLUTION')
    out = strip_solution(src)
    assert "return R" not in out and "x = f(1)" not in out
    assert f"    {PLACEHOLDER}" in out and "x = None  # keep" in out
    compile(out, "cell", "exec")


@pytest.mark.parametrize("line, role", [
    ("# ANSWER a1", ("ANSWER", "a1", None)), ("#CHECK b_2 3", ("CHECK", "b_2", 3.0)),
    ("# HIDDEN c", ("HIDDEN", "c", None)), ("import numpy as np", None), ("# a comment", None)])
def test_role_lines(line, role):
    parsed = parse_role(line)
    assert (parsed and (parsed.role, parsed.part, parsed.points)) == role


@pytest.mark.parametrize("line", ["# CHECK a", "# ANSWER a 2", "# ANSWER A-1", "# HIDDEN"])
def test_malformed_role_lines_are_refused(line):
    with pytest.raises(ValueError):
        parse_role(line)


def _write(tmp_path, cells):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    path = tmp_path / "bad.ipynb"
    nbformat.write(nb, path)
    return path


@pytest.mark.parametrize("cells", [
    ["# CHECK a 1\ncheck_matrix(x)", "# ANSWER a\nx = None"],     # check before answer
    ["# ANSWER a\nx = None"],                                      # no check
    ["# ANSWER a\nx = None", "# ANSWER a\nx = 1", "# CHECK a 1\ncheck_matrix(x)"],
])
def test_invalid_sources_are_refused(tmp_path, cells):
    with pytest.raises(ValueError):
        load_source(_write(tmp_path, cells))
