"""Lesson 07 as shipped: its animation is stored as an animated PNG that needs no script,
small enough to keep the notebook light; its your-turn checks are stored unanswered, and the
check names each classmate's mistake (that message is the task's hint)."""
import base64
import contextlib
import io
import pathlib
import re

import nbformat
import numpy as np
from PIL import Image

import rotlib as rl
from rotlib.course.checks import MISTAKES, check_quaternion, check_slerp

ROOT = pathlib.Path(__file__).resolve().parents[1]
LESSON = ROOT / "notebooks" / "07_quaternions_and_exponential_coordinates.ipynb"


def pngs(nb):
    return [base64.b64decode(o["data"]["image/png"]) for c in nb.cells if c.cell_type == "code"
            for o in c.outputs if "image/png" in o.get("data", {})]


def test_the_slerp_animation_is_a_stored_apng():
    nb = nbformat.read(LESSON, 4)
    animated = [p for p in pngs(nb) if Image.open(io.BytesIO(p)).n_frames > 1]
    assert len(animated) == 1
    movie = Image.open(io.BytesIO(animated[0]))
    assert movie.format == "PNG" and movie.n_frames >= 10 and movie.info.get("loop") == 0
    assert len(animated[0]) < 200_000, len(animated[0])
    text = LESSON.read_text()
    assert "<script" not in text and "application/javascript" not in text
    assert len(text) < 700_000, len(text)


def test_your_turn_checks_are_stored_unanswered():
    nb = nbformat.read(LESSON, 4)
    answers = [i for i, c in enumerate(nb.cells) if "your-turn" in c.metadata.get("tags", [])]
    assert len(answers) >= 3
    for i in answers:
        check = nb.cells[i + 1]
        assert check.source.startswith("check_"), check.source
        assert "".join(o.get("text", "") for o in check.outputs).startswith("✘ Not answered yet.")


def test_each_classmate_answer_is_named_for_its_mistake():
    # the find-the-error tasks: the check's message on the classmate's answer is the hint
    expected = {"classmate_T1": "half_angle", "classmate_T3": "long_arc"}
    nb = nbformat.read(LESSON, 4)
    found = {}
    for i, cell in enumerate(nb.cells):
        name = re.search(r"^classmate_T\d+", cell.source, re.M)
        if "your-turn" in cell.metadata.get("tags", []) and name:
            ns = {"np": np, "rl": rl, "check_quaternion": check_quaternion,
                  "check_slerp": check_slerp}
            exec(cell.source, ns)
            check = nb.cells[i + 1].source
            call = re.sub(r"^(check_\w+\()\w+", rf"\g<1>{name.group(0)}", check)
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(call, ns)
            found[name.group(0)] = out.getvalue()
    assert set(found) == set(expected)
    for name, code in expected.items():
        assert found[name].startswith("✘ " + MISTAKES[code][0].split("{")[0]), found[name]
