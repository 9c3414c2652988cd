"""Animation of a sequence of rotations, as an animated PNG that plays everywhere.

:func:`animation_png` turns an animation into one animated PNG (APNG, drawn with Pillow):
as a notebook's stored output it plays in an untrusted JupyterLab, in VS Code, in an
nbconvert HTML page and on GitHub, because it needs no JavaScript (a viewer without APNG
support shows its first frame). :func:`animation_html` is the interactive player with
buttons (``anim.to_jshtml()``): it needs JavaScript, so it works only in a live, trusted
notebook; show it on demand, never as a stored output.
"""
import io
import pathlib
import tempfile
from typing import Any, Optional, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation

from rotlib.plot.frames import (DPI, FRAME_STYLES, check_steps, cumulative_frames,
                                draw_axis_line, draw_frame, new_axes3d,
                                rotation_axis, step_title)


def interpolated_frames(steps: list[Any], frames_per_step: int = 6,
                        degrees: bool = False) -> list[Any]:
    """Frame matrices and titles of a sequence, each step's angle interpolated.

    Parameters
    ----------
    steps : list of (axis, angle, frame)
        Validated steps.
    frames_per_step : int
        Animation frames per step (the step's angle at 1/n, 2/n, ..., n/n).
    degrees : bool
        Whether the angles are in degrees.

    Returns
    -------
    list of (ndarray, ndarray, ndarray, str)
        For each animation frame: the frame before the step, the moving frame, the
        rotation axis and the title. The first item shows the start (angle 0).
    """
    import rotlib as rl

    before = cumulative_frames(steps, degrees)
    first = steps[0]
    items = [(before[0], before[0], rotation_axis(first, before[0]),
              step_title(1, first, degrees))]
    for i, step in enumerate(steps, start=1):
        axis, angle, frame = step
        k = rotation_axis(step, before[i - 1])
        title = step_title(i, step, degrees)
        for t in np.arange(1, frames_per_step + 1) / frames_per_step:
            moving = rl.compose(steps[:i - 1] + [(axis, t * angle, frame)], degrees=degrees)
            items.append((before[i - 1], moving, k, title))
    return items


def animate_sequence(steps: Sequence[Any], frames_per_step: int = 6, degrees: bool = False,
                     interval: int = 120, size: float = 3.6, dpi: int = DPI) -> FuncAnimation:
    """Animate a ``compose`` sequence, each step's angle growing from 0 to its value.

    Parameters
    ----------
    steps : iterable of (axis, angle, frame)
        As for :func:`rotlib.compose`; bad names raise its ValueError.
    frames_per_step : int
        Animation frames per step (keep it small: every frame is an embedded PNG).
    degrees : bool
        Whether the angles are in degrees.
    interval : int
        Milliseconds between frames.
    size : float
        Figure width and height in inches.
    dpi : int
        Figure resolution (the embedded PNGs' size grows with its square).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Its figure is already closed, so a notebook shows only
        ``animation_png(anim)`` (or the player) and no extra static figure.
    """
    steps = check_steps(steps, degrees)
    if not steps:
        raise ValueError("animate_sequence needs at least one step")
    if int(frames_per_step) < 1:
        raise ValueError(f"frames_per_step must be at least 1, got {frames_per_step}")
    items = interpolated_frames(steps, int(frames_per_step), degrees)
    fig = plt.figure(figsize=(size, size), dpi=dpi)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.92)
    ax = new_axes3d(fig.add_subplot(projection="3d"))
    for set_labels in (ax.set_xticklabels, ax.set_yticklabels, ax.set_zticklabels):
        set_labels([])  # every frame redraws every text: fewer texts, faster embedding
    draw_frame(ax, np.eye(3), label=0, alpha=0.2, linestyle=":")
    drawn: list[Any] = []

    def update(n: int) -> list[Any]:
        for artist in drawn:
            artist.remove()
        before, moving, k, title = items[n]
        drawn[:] = draw_frame(ax, before, **FRAME_STYLES["before"])
        drawn.extend(draw_frame(ax, moving, label="'", **FRAME_STYLES["after"]))
        drawn.append(draw_axis_line(ax, k))
        ax.set_title(title, fontsize=10)
        return drawn

    anim = FuncAnimation(fig, update, frames=len(items), interval=interval, blit=False)
    plt.close(fig)
    return anim


# Font Awesome icons of matplotlib's player -> plain Unicode glyphs, so the buttons show
# even where no icon font is loaded (an exported HTML file opened offline, some JupyterLabs).
_ICON_GLYPHS = {
    "fa fa-minus": "−", "fa fa-plus": "+",
    "fa fa-fast-backward": "|◀◀", "fa fa-fast-forward": "▶▶|",
    "fa fa-step-backward": "|◀", "fa fa-step-forward": "▶|",
    "fa fa-play fa-flip-horizontal": "◀", "fa fa-play": "▶", "fa fa-pause": "❚❚",
}


def animation_html(anim: FuncAnimation) -> str:
    """``anim.to_jshtml()`` with the player's icon-font buttons drawn as Unicode glyphs.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
        E.g. from :func:`animate_sequence`.

    Returns
    -------
    str
        Self-contained HTML (frames embedded as PNG); show it with
        ``IPython.display.HTML(animation_html(anim))``.
    """
    html = anim.to_jshtml()
    for icon, glyph in _ICON_GLYPHS.items():
        html = html.replace(f'<i class="{icon}"></i>', f"<span>{glyph}</span>")
    return html


class AnimatedPNG:
    """An animated PNG (APNG) that a notebook shows as an ``image/png`` output.

    Attributes
    ----------
    data : bytes
        The APNG file.
    n_frames : int
        Number of frames.
    """

    def __init__(self, data: bytes, n_frames: int) -> None:
        self.data, self.n_frames = data, n_frames

    def _repr_png_(self) -> bytes:
        return self.data

    def __repr__(self) -> str:
        return f"animated PNG, {self.n_frames} frames"


def animation_png(anim: FuncAnimation, fps: Optional[float] = None,
                  hold: float = 1.0) -> AnimatedPNG:
    """All frames of `anim` as one looping animated PNG, for a stored notebook output.

    The bytes depend only on the drawing (no time stamp, no file name), so running the
    cell again gives the same output with the same matplotlib and FreeType.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
        E.g. from :func:`animate_sequence`.
    fps : float, optional
        Frames per second; default: the animation's own interval.
    hold : float
        Seconds the last frame stays before the animation starts again.

    Returns
    -------
    AnimatedPNG
        Displayed as an image in a notebook (the value of a cell, or ``display(...)``).
    """
    from PIL import Image, ImageSequence

    with tempfile.TemporaryDirectory() as folder:
        path = pathlib.Path(folder) / "animation.png"   # the .png suffix makes Pillow write APNG
        # matplotlib takes a float fps and dpi="figure", though its stubs say int and float
        anim.save(path, writer="pillow", fps=fps, dpi="figure")  # type: ignore[arg-type]  # fps None: the interval's
        with Image.open(path) as drawn:
            frames = [frame.copy() for frame in ImageSequence.Iterator(drawn)]
            step = drawn.info["duration"]
    out = io.BytesIO()
    durations = [step] * (len(frames) - 1) + [step + 1000 * hold]
    frames[0].save(out, format="PNG", save_all=True, append_images=frames[1:],
                   duration=durations, loop=0)
    return AnimatedPNG(out.getvalue(), len(frames))
