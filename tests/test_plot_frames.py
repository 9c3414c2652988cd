"""Tests of rotlib.plot's frames, sequence plots and animation (Agg backend, no display)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.animation import FuncAnimation  # noqa: E402

import rotlib as rl  # noqa: E402
from rotlib.plot import (animate_sequence, draw_frame, new_axes3d,  # noqa: E402
                         plot_fixed_vs_current, plot_sequence)

FIVE_STEPS = [("x", 30, "current"), ("z", 45, "current"), ("z", 60, "fixed"),
              ("y", 40, "current"), ("x", 50, "fixed")]


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def texts(ax):
    return [t.get_text() for t in ax.texts]


def test_import_rotlib_does_not_import_matplotlib():
    import subprocess
    import sys

    code = "import sys, rotlib; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_new_axes3d_labels_and_equal_aspect():
    ax = new_axes3d(title="hello", limits=1.5)
    assert ax.name == "3d"
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x₀", "y₀", "z₀")
    assert ax.get_title() == "hello"
    assert ax.get_xlim() == ax.get_ylim() == ax.get_zlim() == (-1.5, 1.5)
    assert np.allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], 1)


def test_draw_frame_arrows_colours_and_tip_labels():
    ax = new_axes3d()
    artists = draw_frame(ax, rl.rotz(0.3), label="1")
    assert len(artists) == 6 and len(ax.collections) == 3
    assert texts(ax) == ["x₁", "y₁", "z₁"]
    colours = [matplotlib.colors.to_hex(t.get_color()) for t in ax.texts]
    expected = [matplotlib.colors.to_hex(c) for c in ("tab:red", "tab:green", "tab:blue")]
    assert colours == expected


def test_draw_frame_without_label_has_no_text():
    ax = new_axes3d()
    assert len(draw_frame(ax, np.eye(3))) == 3
    assert texts(ax) == []


def test_draw_frame_tip_points_along_column():
    ax = new_axes3d()
    R = rl.rotx(np.pi / 2)
    draw_frame(ax, R, origin=(1, 0, 0), label="a", length=1.0)
    y_tip = np.array(ax.texts[1].get_position_3d())
    assert np.allclose(y_tip, np.array([1, 0, 0]) + 1.12 * R[:, 1])


def test_draw_frame_rejects_wrong_shape():
    with pytest.raises(ValueError, match="3x3"):
        draw_frame(new_axes3d(), np.eye(2))


def test_plot_sequence_one_panel_per_step_with_titles():
    fig = plot_sequence(FIVE_STEPS, degrees=True)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["1. rotate 30° about the current x₀", "2. rotate 45° about the current z₁",
                      "3. rotate 60° about the fixed z₀", "4. rotate 40° about the current y₃",
                      "5. rotate 50° about the fixed x₀"]
    # before (faded) and after frames, labelled by their index
    assert texts(fig.axes[2]) == ["x₂", "y₂", "z₂", "x₃", "y₃", "z₃"]


def test_plot_sequence_radians_titles():
    fig = plot_sequence([("z", np.pi / 2, "fixed")])
    assert fig.axes[0].get_title() == "1. rotate 90° about the fixed z₀"


def test_plot_sequence_draws_current_axis_of_previous_frame():
    fig = plot_sequence([("z", 90, "current"), ("x", 90, "current")], degrees=True)
    line = fig.axes[1].lines[0]
    xs, ys, zs = line.get_data_3d()
    direction = np.array([xs[1], ys[1], zs[1]])
    assert np.allclose(direction / np.linalg.norm(direction), [0, 1, 0])  # x₁ = y₀


def compose_error(steps):
    with pytest.raises(ValueError) as info:
        rl.compose(steps)
    return str(info.value)


@pytest.mark.parametrize("bad", [[("w", 1.0, "current")], [("x", 1.0, "body")]])
@pytest.mark.parametrize("plot", [plot_sequence, animate_sequence])
def test_bad_names_raise_compose_error(plot, bad):
    with pytest.raises(ValueError) as info:
        plot(bad)
    assert str(info.value) == compose_error(bad)


def test_empty_sequence_is_an_error():
    for plot in (plot_sequence, animate_sequence, plot_fixed_vs_current):
        with pytest.raises(ValueError, match="at least one"):
            plot([])


def test_fixed_vs_current_shows_different_end_frames():
    fig = plot_fixed_vs_current([("y", 90), ("z", 90)], degrees=True)
    left, right = fig.axes
    assert "current" in left.get_title() and "fixed" in right.get_title()
    assert "R_{y,90^\\circ}\\,R_{z,90^\\circ}" in left.get_title()
    assert "R_{z,90^\\circ}\\,R_{y,90^\\circ}" in right.get_title()
    end = {ax: {t.get_text(): np.array(t.get_position_3d()) for t in ax.texts} for ax in fig.axes}
    assert not np.allclose(end[left]["x₂"], end[right]["x₂"])


def test_fixed_vs_current_rejects_bad_axis_like_compose():
    with pytest.raises(ValueError) as info:
        plot_fixed_vs_current([("q", 1.0)])
    assert str(info.value) == compose_error([("q", 1.0, "current")])


def test_animation_frames_and_closed_figure():
    anim = animate_sequence(FIVE_STEPS[:2], frames_per_step=3, degrees=True)
    assert isinstance(anim, FuncAnimation)
    assert not plt.fignum_exists(anim._fig.number)  # closed: no duplicate static figure
    html = anim.to_jshtml()
    assert html.count("data:image/png;base64") == 1 + 2 * 3  # start + 3 per step


def test_animation_ends_at_compose_result():
    from rotlib.plot.animation import interpolated_frames

    items = interpolated_frames(FIVE_STEPS, frames_per_step=4, degrees=True)
    assert len(items) == 1 + 5 * 4
    assert np.allclose(items[-1][1], rl.compose(FIVE_STEPS, degrees=True))
    assert np.allclose(items[0][1], np.eye(3))


def test_animation_rejects_zero_frames():
    with pytest.raises(ValueError, match="frames_per_step"):
        animate_sequence(FIVE_STEPS, frames_per_step=0)


def test_animation_html_has_glyph_buttons_not_icon_font():
    from rotlib.plot import animation_html

    html = animation_html(animate_sequence(FIVE_STEPS[:1], frames_per_step=1, degrees=True))
    assert 'class="fa' not in html
    assert "<span>▶</span>" in html and "<span>❚❚</span>" in html


def test_figures_are_drawn_at_the_course_resolution():
    import inspect

    from rotlib.plot.frames import DPI

    assert DPI >= 100
    for fig in (plot_sequence(FIVE_STEPS[:2], degrees=True),
                plot_fixed_vs_current([("y", 60), ("z", 60)], degrees=True),
                new_axes3d().figure):
        assert fig.dpi == DPI
    assert inspect.signature(animate_sequence).parameters["dpi"].default == DPI


def test_fixed_vs_current_labels_every_frame_and_explains_the_styles():
    fig = plot_fixed_vs_current([("y", 60), ("z", 60)], degrees=True)
    for ax in fig.axes:
        # frame 1 (after the first step) is labelled too, not only frames 0 and 2
        assert set(texts(ax)) == {f"{a}{s}" for a in "xyz" for s in "₀₁₂"}
        styles = {str(q.get_linestyle()) for q in ax.collections}
        assert len(styles) == 3          # start, on the way and end frames look different
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        "frame 0 (start)", "frame 1 (on the way)", "frame 2 (end)"]


def test_fixed_vs_current_legend_for_one_and_three_steps():
    one = plot_fixed_vs_current([("x", 30)], degrees=True)
    assert [t.get_text() for t in one.legends[0].get_texts()] == ["frame 0 (start)",
                                                                 "frame 1 (end)"]
    three = plot_fixed_vs_current([("x", 30), ("y", 20), ("z", 10)], degrees=True)
    assert "frames 1-2 (on the way)" in [t.get_text() for t in three.legends[0].get_texts()]


def test_animation_png_is_an_animated_png_needing_no_script_and_is_reproducible():
    import io

    from PIL import Image

    from rotlib.plot import animation_png

    make = lambda: animation_png(animate_sequence(FIVE_STEPS[:2], frames_per_step=2,  # noqa: E731
                                                  degrees=True), hold=0.5)
    first, again = make(), make()
    assert first.data == again.data                     # nbval compares stored outputs
    assert first._repr_png_() == first.data and not hasattr(first, "_repr_html_")
    assert repr(first) == "animated PNG, 5 frames"      # start + 2 frames per step
    with Image.open(io.BytesIO(first.data)) as image:
        assert image.format == "PNG" and image.is_animated and image.n_frames == 5
        assert image.info["loop"] == 0                  # plays forever
        image.seek(4)
        assert image.info["duration"] > 400             # the end frame is held


def test_animation_png_last_frame_is_the_end_frame_of_the_player():
    # the APNG and the JavaScript player draw the same frames
    import base64
    import io
    import re

    from PIL import Image

    from rotlib.plot import animation_png

    anim = animate_sequence(FIVE_STEPS[:1], frames_per_step=1, degrees=True)
    png = animation_png(anim)
    frames = re.findall(r'data:image/png;base64,([^"]+)"', anim.to_jshtml())
    with Image.open(io.BytesIO(png.data)) as image:
        image.seek(image.n_frames - 1)
        ours = np.asarray(image.convert("RGB"), dtype=float)
    with Image.open(io.BytesIO(base64.b64decode(frames[-1].replace("\\n", "")))) as last:
        theirs = np.asarray(last.convert("RGB"), dtype=float)
    assert ours.shape == theirs.shape and np.abs(ours - theirs).mean() < 1.0
