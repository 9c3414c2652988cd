"""What a learner sees on first open, beyond tests/test_lessons_b.py (kernelspec, no script
in a lesson, widgets with a picture, "your turn" tasks).

A fresh clone's notebooks are untrusted in JupyterLab (stored scripts do not run) and a
static render (nbconvert HTML, GitHub) runs nothing: a stored output that needs JavaScript is
a broken picture there, in the exercise sets too, and lesson 01's animation is stored as an
animated PNG, which plays everywhere.
"""
import base64
import io
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted([*ROOT.glob("notebooks/*.ipynb"), *ROOT.glob("exercises/*/*.ipynb")])


def outputs(path):
    for n, cell in enumerate(json.loads(path.read_text())["cells"]):
        for out in cell.get("outputs", []):
            yield n, out.get("data", {})


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_stored_output_needs_javascript(path):
    for n, data in outputs(path):
        html = "".join(data.get("text/html", ""))
        assert "application/javascript" not in data, f"cell {n}: a JavaScript output"
        assert "<script" not in html.lower(), f"cell {n}: HTML with a <script>"


def test_lesson_01_stores_an_animated_image():
    from PIL import Image

    frames = []
    for _, data in outputs(ROOT / "notebooks" / "01_fixed_vs_current_frame.ipynb"):
        if "image/png" in data:
            with Image.open(io.BytesIO(base64.b64decode(data["image/png"]))) as image:
                if getattr(image, "is_animated", False):
                    frames.append(image.n_frames)
    assert frames and frames[0] > 10, "no animated PNG among lesson 01's outputs"


def test_lessons_store_no_widget_state():
    # a saved widget state draws dead sliders in a trusted notebook without a kernel
    for path in sorted(ROOT.glob("notebooks/*.ipynb")):
        assert "widgets" not in json.loads(path.read_text())["metadata"], path.name
