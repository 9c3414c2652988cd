"""``mark``: written answers marked in the browser, with the keyboard, saved as you go.

The gradebook is filled as ``grade`` leaves it (no kernel runs); the page is served by
:mod:`rotlib.course.grade.mark` in a thread and driven by Playwright on Debian's Chromium,
as tests/test_browser.py does.
"""
import csv
import threading

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from rotlib.course.grade.gradebook import Gradebook
from rotlib.course.grade.mark import Marking, serve
from rotlib.course.grade.outputs import OutputOptions
from test_browser import CHROMIUM, CHROMIUM_FLAGS, _require_browser

QUESTION = "Why does a fixed-axis step pre-multiply?"
MODEL = "A fixed axis belongs to frame 0, so its rotation acts first: R = R_new R."
ANSWERS = {"ana": "Because frame 0 is fixed.", "ben": "No idea.",
           "cy": "Because frame 0 is fixed.", "dee": "It acts in the base frame."}


def source(tmp_path):
    cells = [new_markdown_cell("# Tiny"),
             new_code_cell("# ANSWER fixed\nR = None\n### BEGIN SOLUTION\nR = 1\n"
                           "### END SOLUTION"),
             new_code_cell("# CHECK fixed 2\ncheck_matrix(R, steps=[])"),
             new_markdown_cell(QUESTION),
             new_markdown_cell("<!-- WRITTEN why 3 -->\n*Your answer:*\n### BEGIN SOLUTION\n"
                               + MODEL + "\n### END SOLUTION")]
    path = tmp_path / "tiny.ipynb"
    nbformat.write(new_notebook(cells=cells), path)
    return path


def result(student, text):
    return {"student": student, "set": "tiny", "total": 2.0, "max": 2.0, "status": "ok",
            "problems": [], "parts": {"fixed": {"points": 2.0, "max": 2.0, "message": "Right.",
                                                "mistake": None, "notes": []}},
            "written": {"why": {"text": text, "max": 3.0}}}


@pytest.fixture
def marking(tmp_path):
    out = tmp_path / "out"
    book = Gradebook(out / "gradebook.sqlite")
    for student, text in ANSWERS.items():
        book.save("tiny", student, f"k-{student}", result(student, text))
    book.record_settings("tiny", {"source_path": str(source(tmp_path))})
    return Marking(book, "tiny", out, OutputOptions(), str(tmp_path / "tiny.ipynb"))


def test_cards_group_identical_answers_and_show_the_model(marking):
    cards = marking.cards()
    assert [c["students"] for c in cards] == [["ana", "cy"], ["ben"], ["dee"]]
    assert cards[0]["question"] == QUESTION and cards[0]["model"] == MODEL
    assert "BEGIN SOLUTION" not in cards[0]["answer"]


def test_a_release_keeps_the_model_answer_out(tmp_path):
    from rotlib.course.release import release_notebook
    text = release_notebook(source(tmp_path))
    assert MODEL not in text and "WRITTEN why 3" in text


def test_marking_three_answers_with_the_keyboard(marking):
    _require_browser()
    from playwright.sync_api import sync_playwright
    server, address = serve(marking)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
            page = browser.new_page()
            page.goto(address)
            page.wait_for_selector("#answer:has-text('frame 0 is fixed')")
            assert MODEL in page.inner_text("#model")
            assert "2 identical answers: ana, cy" in page.inner_text("#students")
            page.keyboard.press("2")
            page.keyboard.press("Enter")                          # ana and cy: 2, next
            page.wait_for_selector("#answer:has-text('No idea.')")
            page.keyboard.press("0")
            page.keyboard.press("c")
            page.keyboard.type("Say which frame the axis belongs to.")
            page.keyboard.press("Control+Enter")                  # ben: 0 and a comment
            page.wait_for_selector("#answer:has-text('base frame')")
            page.keyboard.press("3")
            page.keyboard.press(".")
            page.keyboard.press("Backspace")
            page.keyboard.press("Enter")                          # dee: 3
            page.wait_for_selector("#where:has-text('3 marked')")
            page.keyboard.press("p")
            page.wait_for_selector("#answer:has-text('No idea.')")
            assert page.input_value("#points") == "0"
            browser.close()
    finally:
        server.shutdown()
        server.server_close()
    with open(marking.out / "grades.csv", newline="", encoding="utf-8") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert {s: rows[s]["why"] for s in ANSWERS} == {"ana": "2", "ben": "0", "cy": "2",
                                                   "dee": "3"}
    assert rows["dee"]["total"] == "5"
    feedback = (marking.out / "feedback" / "ben.md").read_text()
    assert "Say which frame the axis belongs to." in feedback
    assert marking.book.written("tiny")[("ben", "why")][1:] == (
        0.0, "Say which frame the axis belongs to.")


def test_a_mark_out_of_range_is_refused(marking):
    from rotlib.course.grade.options import UsageError
    with pytest.raises(UsageError, match="outside 0 to 3"):
        marking.save("why", ["ana"], 4.0, "")


def test_points_are_read_as_a_teacher_types_them():
    from rotlib.course.grade.manual import parse_points
    assert parse_points("1,5") == parse_points(" 1.5 ") == 1.5   # the page and the CSV alike
    assert parse_points("") is None
    with pytest.raises(ValueError, match=r"'1\.5\.2' is not a number"):
        parse_points("1.5.2")
