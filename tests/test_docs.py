"""The README and docs/ as a reader meets them: their code is Python that parses, their
examples run, their links resolve, and they cite nothing a reader does not have.

Convention: a ```python block is parsed (``ast.parse``); a ```pycon block is a doctest session
(``>>>`` lines with their output) and is run, with the output compared.
"""
import ast
import doctest
import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
        ROOT / "exercises" / "FORMAT.md", ROOT / "bench" / "README.md"]
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.S | re.M)


def blocks(kind):
    for path in DOCS:
        for match in FENCE.finditer(path.read_text(encoding="utf-8")):
            if match.group(1) == kind:
                line = path.read_text(encoding="utf-8")[:match.start()].count("\n") + 2
                yield pytest.param(match.group(2), id=f"{path.relative_to(ROOT)}:{line}")


@pytest.mark.parametrize("code", list(blocks("python")))
def test_python_blocks_parse(code):
    ast.parse(code)


@pytest.mark.parametrize("session", list(blocks("pycon")))
def test_pycon_blocks_run(session):
    test = doctest.DocTestParser().get_doctest(session, {}, "docs", None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} of {runner.tries} examples differ"


def test_there_are_runnable_examples():
    assert len(list(blocks("pycon"))) >= 2


def test_every_doc_is_reachable_from_the_readme_and_links_resolve():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for path in sorted((ROOT / "docs").glob("*.md")):
        assert f"docs/{path.name}" in readme, f"the README does not link docs/{path.name}"
    link = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
    for path in DOCS:
        for target in link.findall(path.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (path.parent / target).exists(), f"{path.relative_to(ROOT)} -> {target}"


def test_the_readme_is_read_in_five_minutes():
    words = len((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert words <= 1000, f"README.md has {words} words"


def test_nothing_cites_a_document_or_an_issue_the_reader_does_not_have():
    found = subprocess.run(["git", "grep", "-n", "-I", "-E", r"DESIGN\.md|[Ii]ssue [0-9]", "--",
                            ".", ":!tests/test_docs.py"],
                           cwd=ROOT, capture_output=True, text=True).stdout
    assert found == "", found
