"""Lesson 07 as shipped: its animation is stored as an animated PNG that needs no script,
small enough to keep the notebook light, and its your-turn checks are stored unanswered."""
import base64
import io
import pathlib

import nbformat
from PIL import Image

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
