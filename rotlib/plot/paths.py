"""Paths of orientations R(t): where the body axes' tips go, and the motion as an animation.

Lesson 7 compares two interpolations from R_0 to R_1 (slerp and linear Euler angles). The
pictures are plumbing, not rotation code, so they live here and a lesson calls one line:
:func:`plot_tip_paths` draws the tips' curves on the unit sphere, :func:`animate_paths` the
moving frames side by side (show it with :func:`rotlib.plot.animation_png`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from rotlib.plot.frames import new_axes3d

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")       # x, y, z, as draw_frame colours them
PATH_STYLES = (("tab:blue", "-"), ("tab:orange", "--"), ("tab:green", "-."), ("tab:purple", ":"))


def _paths(paths: Mapping[str, ArrayLike]) -> dict[str, NDArray[np.float64]]:
    """The paths as float arrays of shape (n, 3, 3), all of the same length n >= 2."""
    arrays = {name: np.asarray(R_t, dtype=float) for name, R_t in paths.items()}
    if not arrays:
        raise ValueError("no paths given")
    lengths = {R_t.shape[0] if R_t.ndim == 3 else -1 for R_t in arrays.values()}
    if any(R_t.ndim != 3 or R_t.shape[1:] != (3, 3) for R_t in arrays.values()) or \
            len(lengths) != 1 or min(lengths) < 2:
        raise ValueError("each path must be an array of shape (n, 3, 3), the same n >= 2 for all")
    return arrays


def unit_sphere(ax: Axes, radius: float = 1.0, color: str = "0.85") -> None:
    """Draw a wire-frame sphere of ``radius`` about the origin on the 3D axes ``ax``.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    radius : float
        The sphere's radius.
    color : str
        The wires' colour.

    Examples
    --------
    >>> from rotlib.plot import new_axes3d
    >>> ax = new_axes3d()
    >>> unit_sphere(ax)
    >>> plt.close(ax.figure)
    """
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    ax.plot_wireframe(radius * np.cos(u) * np.sin(v), radius * np.sin(u) * np.sin(v),  # type: ignore[attr-defined]
                      radius * np.cos(v), color=color, linewidth=0.4)


def plot_tip_paths(paths: Mapping[str, ArrayLike], body_axes: Sequence[int] = (0, 2),
                   title: str = "", size: float = 4.8) -> Figure:
    """The curves that the tips of body axes trace on the unit sphere along each path.

    Parameters
    ----------
    paths : mapping of str to array_like, shape (n, 3, 3)
        Named paths of rotations R(t), all of the same length; the first and last matrices
        of the first path are marked as start (circle) and end (square).
    body_axes : sequence of int
        Which body axes to follow (0 = x, 1 = y, 2 = z): one panel each.
    title : str
        The figure's title.
    size : float
        Height of the figure in inches (each panel is about as wide).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import rotlib as rl
    >>> ts = np.linspace(0, 1, 5)
    >>> fig = plot_tip_paths({"about z": rl.rotz(ts)})
    >>> len(fig.axes)
    2
    >>> plt.close(fig)
    """
    arrays = _paths(paths)
    first = next(iter(arrays.values()))
    fig = plt.figure(figsize=(size * 2.1 * len(body_axes) / 2, size))
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.88, wspace=0.0)
    for n, j in enumerate(body_axes):
        ax = new_axes3d(fig.add_subplot(1, len(body_axes), n + 1, projection="3d"), limits=1.05,
                        title=f"tip of the body {'xyz'[j]}-axis")
        unit_sphere(ax)
        for (label, R_t), (color, style) in zip(arrays.items(), PATH_STYLES):
            ax.plot(*R_t[:, :, j].T, color=color, linestyle=style, linewidth=2.2, label=label)
        ax.scatter(*first[0, :, j], color="k", s=30, marker="o")
        ax.scatter(*first[-1, :, j], color="k", s=30, marker="s")
        ax.view_init(elev=25, azim=35)
        if n == 0:
            ax.legend(loc="upper left", fontsize=9)
    if title:
        fig.suptitle(title)
    return fig


def animate_paths(paths: Mapping[str, ArrayLike], t: ArrayLike | None = None,
                  n_frames: int = 14, interval: int = 150, size: float = 3.1,
                  dpi: int = 72) -> FuncAnimation:
    """The moving frames of each path side by side, with the target (the last R) dotted.

    Each panel shows the base axes (grey), the path's last frame (dotted), the moving frame
    (thick) and the curves its axis tips have traced so far (thin).

    Parameters
    ----------
    paths : mapping of str to array_like, shape (n, 3, 3)
        Named paths of rotations R(t), all of the same length n.
    t : array_like, shape (n,), optional
        The parameter of the samples, shown under the panels (default: 0 to 1).
    n_frames : int
        Frames of the animation, spread evenly over the samples (at least 2).
    interval : int
        Milliseconds between frames.
    size : float
        Height of the figure in inches (each panel is about as wide).
    dpi : int
        Resolution: every frame is stored, so keep it small.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Its figure is closed already; show it with ``rotlib.plot.animation_png(anim)``.

    Examples
    --------
    >>> import rotlib as rl
    >>> from rotlib.plot import animation_png
    >>> anim = animate_paths({"about z": rl.rotz(np.linspace(0, 1, 9))}, n_frames=3)
    >>> animation_png(anim).n_frames
    3
    """
    arrays = _paths(paths)
    n = next(iter(arrays.values())).shape[0]
    t = np.linspace(0, 1, n) if t is None else np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ValueError(f"t must have one value per sample, shape ({n},), got {t.shape}")
    if int(n_frames) < 2:
        raise ValueError(f"n_frames must be at least 2, got {n_frames}")
    samples = np.round(np.linspace(0, n - 1, int(n_frames))).astype(int)
    fig = plt.figure(figsize=(size * 1.95 * len(arrays) / 2, size), dpi=dpi)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.92, wspace=0.0)
    clock = fig.text(0.5, 0.04, "", ha="center", fontsize=10)
    panels = []
    for k, (name, R_t) in enumerate(arrays.items()):
        ax = new_axes3d(fig.add_subplot(1, len(arrays), k + 1, projection="3d"), limits=0.85,
                        title=name)
        ax.set_axis_off()                                   # lines only: fast to draw, small to store
        for j, color in enumerate(AXIS_COLORS):             # the target, faded, and the base axes
            ax.plot(*np.c_[np.zeros(3), R_t[-1][:, j]], color=color, linewidth=1, linestyle=":")
            ax.plot(*np.c_[np.zeros(3), 1.1 * np.eye(3)[j]], color="0.75", linewidth=0.8)
        ax.view_init(elev=25, azim=35)
        axis_lines = [ax.plot([], [], [], color=color, linewidth=3)[0] for color in AXIS_COLORS]
        tip_lines = [ax.plot([], [], [], color=color, linewidth=1)[0] for color in AXIS_COLORS]
        panels.append((R_t, axis_lines, tip_lines))

    def draw(i: int) -> list[Artist]:
        upto = int(samples[i])
        clock.set_text(f"t = {t[upto]:.2f}")
        for R_t, axis_lines, tip_lines in panels:
            for j in range(3):                              # the moving frame, the tips so far
                axis_lines[j].set_data_3d(*np.c_[np.zeros(3), R_t[upto][:, j]])
                tip_lines[j].set_data_3d(*R_t[:upto + 1, :, j].T)
        return []

    anim = FuncAnimation(fig, draw, frames=len(samples), interval=interval, blit=False)
    plt.close(fig)
    return anim
