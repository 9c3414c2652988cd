"""Coordinate frames drawn as three coloured arrows on a 3D matplotlib Axes.

Colours follow the usual convention everywhere in the course: x red, y green, z blue.
"""

from typing import Any, Iterable, Optional, Sequence

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from matplotlib.legend import Legend

AXIS_NAMES = ("x", "y", "z")
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")

#: Resolution of every figure rotlib.plot makes (pixels per inch): sharp in a notebook
#: without a ``figure.dpi`` setting, and PNGs of a reasonable size.
DPI = 100

#: How a frame is drawn by its role in a picture: the frame a step starts from (faded,
#: dashed, shorter), a frame passed on the way (dash-dot), the frame reached (solid).
FRAME_STYLES: dict[str, dict[str, Any]] = {
    "before": dict(alpha=0.35, length=0.8, linestyle="--"),
    "between": dict(alpha=0.8, length=0.9, linestyle="-."),
    "after": dict(alpha=1.0, length=1.0, linestyle="-"),
}


# Unicode has subscripts for the digits and for some letters only (no "b", for one)
_SUBSCRIPTS = str.maketrans("0123456789aehijklmnoprstuvx", "₀₁₂₃₄₅₆₇₈₉ₐₑₕᵢⱼₖₗₘₙₒₚᵣₛₜᵤᵥₓ")


def subscript(label: object) -> str:
    """Return `label` as a subscript: Unicode where it exists ("1" -> "₁", "a" -> "ₐ"),
    else matplotlib mathtext ("b" -> "$_{b}$"), so frames o_a, o_b are labelled x_a, y_b.

    Parameters
    ----------
    label : str or int
        Frame label such as ``"1"`` or ``"2'"``.

    Returns
    -------
    str
    """
    label = str(label)
    sub = label.translate(_SUBSCRIPTS)
    if all(c not in sub for c in label if c.isalnum()):
        return sub
    return f"$_{{{label}}}$"


def draw_frame(ax: Any, R: Any, origin: Sequence[float] = (0, 0, 0), label: object = "",
               length: float = 1.0, alpha: float = 1.0, linestyle: str = "-") -> list[Any]:
    """Draw the frame whose axes are the columns of `R`.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        A 3D Axes, e.g. from :func:`new_axes3d`.
    R : array_like, shape (3, 3)
        Rotation matrix; column j is the j-th axis of the frame in base coordinates.
    origin : array_like, shape (3,)
        Where the frame's origin is drawn.
    label : str or int
        Frame label: tips are labelled ``x₁``, ``y₁``, ``z₁`` for ``label="1"``;
        no tip labels if empty.
    length : float
        Arrow length.
    alpha : float
        Opacity (a faded frame for "before" pictures).
    linestyle : str
        Line style of the arrows.

    Returns
    -------
    list of matplotlib.artist.Artist
        The three quivers followed by the tip labels (if any).
    """
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"draw_frame needs a 3x3 matrix, got shape {R.shape}")
    o = np.asarray(origin, dtype=float)
    arrows, texts = [], []
    for j, (name, color) in enumerate(zip(AXIS_NAMES, AXIS_COLORS)):
        u = R[:, j] * length
        arrows.append(ax.quiver(*o, *u, color=color, alpha=alpha, linestyle=linestyle,
                                arrow_length_ratio=0.12, linewidth=2))
        if label != "":
            tip = o + 1.12 * u
            texts.append(ax.text(*tip, name + subscript(label), color=color, alpha=alpha,
                                 ha="center", va="center", fontsize=11))
    return arrows + texts


def new_figure(width: float, height: float) -> Figure:
    """A matplotlib figure of `width` x `height` inches at the course's resolution :data:`DPI`.

    Parameters
    ----------
    width, height : float
        Size in inches.

    Returns
    -------
    matplotlib.figure.Figure
    """
    return plt.figure(figsize=(width, height), dpi=DPI)


def new_axes3d(ax: Any = None, title: str = "", limits: float = 1.2) -> Any:
    """Return a 3D Axes ready for frames: equal aspect, axes labelled x₀ y₀ z₀.

    Parameters
    ----------
    ax : Axes3D, optional
        Axes to prepare; a new figure and Axes are made if None.
    title : str
        Axes title.
    limits : float
        The view is the cube [-limits, limits]³.

    Returns
    -------
    Axes3D
    """
    if ax is None:
        ax = new_figure(4.2, 4.2).add_subplot(projection="3d")
    for set_lim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        set_lim(-limits, limits)
    ax.set_box_aspect((1, 1, 1), zoom=0.88)  # equal aspect: a rotated frame keeps its right angles
    ax.set_xlabel("x₀")
    ax.set_ylabel("y₀")
    ax.set_zlabel("z₀")
    ticks = [-1, 0, 1] if limits >= 1 else [-limits, 0, limits]
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.set_zticks(ticks)
    ax.tick_params(labelsize=7)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.pane.set_alpha(0.03)  # light panes and grid so the frame dominates
        axis._axinfo["grid"]["color"] = (0.85, 0.85, 0.85, 1.0)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


# ---------------------------------------------------------------------------
# Sequences of basic rotations (the steps of ``rotlib.compose``)
# ---------------------------------------------------------------------------

def check_steps(steps: Any, degrees: bool = False) -> list[tuple[Any, ...]]:
    """Validate `steps` exactly as :func:`rotlib.compose` does and return them as a list.

    Parameters
    ----------
    steps : iterable of (axis, angle, frame)
        As for :func:`rotlib.compose`.
    degrees : bool
        Whether the angles are in degrees.

    Returns
    -------
    list of tuple
        The steps; ``rotlib.compose`` has accepted them (its ValueError otherwise).
    """
    import rotlib as rl

    steps = steps if isinstance(steps, (str, bytes)) else list(steps)
    rl.compose(steps, degrees=degrees)  # the one place where axis/frame names are checked
    return [tuple(step) for step in steps]


def cumulative_frames(steps: Sequence[Any], degrees: bool = False) -> list[Any]:
    """The frames R_0^0 = I, R_1^0, ..., R_n^0 after each step of a sequence.

    Parameters
    ----------
    steps : list of (axis, angle, frame)
        Validated steps (see :func:`check_steps`).
    degrees : bool
        Whether the angles are in degrees.

    Returns
    -------
    list of ndarray, shape (3, 3)
        ``n + 1`` matrices: ``rotlib.compose(steps[:i])`` for i = 0..n.
    """
    import rotlib as rl

    return [rl.compose(steps[:i], degrees=degrees) for i in range(len(steps) + 1)]


def rotation_axis(step: Sequence[Any], R_before: Any) -> Any:
    """The unit axis, in base coordinates, that `step` rotates about.

    A "current" step turns about an axis of the frame it starts from (a column of
    `R_before`); a "fixed" step turns about an axis of the fixed frame 0.
    """
    axis, _, frame = step
    j = AXIS_NAMES.index(axis)
    return np.asarray(R_before)[:, j] if frame == "current" else np.eye(3)[:, j]


def format_angle(angle: Any, degrees: bool = False) -> str:
    """``"90°"`` for an angle in radians (or in degrees if `degrees`)."""
    value = float(angle) if degrees else float(np.degrees(angle))
    return f"{value:.4g}°"


def step_title(i: int, step: Sequence[Any], degrees: bool = False) -> str:
    """Panel title of step `i` (1-based): "2. rotate 90° about the fixed z₀".

    A current axis belongs to frame i-1, the frame the step starts from.
    """
    axis, angle, frame = step
    owner = i - 1 if frame == "current" else 0
    return f"{i}. rotate {format_angle(angle, degrees)} about the {frame} {axis}{subscript(owner)}"


def draw_axis_line(ax: Any, k: Any, length: float = 1.1) -> Any:
    """Draw the rotation axis `k` as a dashed black line through the origin."""
    k = np.asarray(k, dtype=float) * length
    (line,) = ax.plot(*np.stack([-k, k]).T, color="black", linestyle=":", linewidth=1.5)
    return line


def plot_sequence(steps: Sequence[Any], degrees: bool = False, ncols: int = 3,
                  size: float = 3.2) -> Figure:
    """One small 3D panel per step of a ``compose`` sequence.

    Each panel shows the frame before the step (faded, dashed), the frame after it
    (solid) and the axis the step rotates about (dotted black).

    Parameters
    ----------
    steps : iterable of (axis, angle, frame)
        As for :func:`rotlib.compose`; bad names raise its ValueError.
    degrees : bool
        Whether the angles are in degrees.
    ncols : int
        Panels per row.
    size : float
        Width and height of one panel, in inches.

    Returns
    -------
    matplotlib.figure.Figure
    """
    steps = check_steps(steps, degrees)
    if not steps:
        raise ValueError("plot_sequence needs at least one step")
    frames = cumulative_frames(steps, degrees)
    ncols = min(ncols, len(steps))
    nrows = -(-len(steps) // ncols)
    fig = new_figure(size * ncols, size * nrows)
    for i, step in enumerate(steps, start=1):
        ax = new_axes3d(fig.add_subplot(nrows, ncols, i, projection="3d"),
                        title=step_title(i, step, degrees))
        draw_frame(ax, frames[i - 1], label=i - 1, **FRAME_STYLES["before"])
        draw_frame(ax, frames[i], label=i, **FRAME_STYLES["after"])
        draw_axis_line(ax, rotation_axis(step, frames[i - 1]))
    fig.tight_layout()
    return fig


def product_label(pairs: Iterable[tuple[str, Any]], degrees: bool = False) -> str:
    """Mathtext product such as ``$R_{y,30°} R_{z,90°}$`` for (axis, angle) pairs."""
    factors = [rf"R_{{{axis},{format_angle(angle, degrees)[:-1]}^\circ}}"
               for axis, angle in pairs]
    return "$" + r"\,".join(factors) + "$"


def style_legend(fig: Figure, entries: Sequence[tuple[str, str]]) -> Legend:
    """A figure legend that explains the frame styles: `entries` is [(role, text), ...]."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="0.2", linewidth=2, alpha=FRAME_STYLES[role]["alpha"],
                      linestyle=FRAME_STYLES[role]["linestyle"]) for role, _ in entries]
    return fig.legend(handles, [text for _, text in entries], loc="lower center",
                      ncol=len(entries), fontsize=9, frameon=False, handlelength=3)


def plot_fixed_vs_current(steps: Sequence[Any], degrees: bool = False,
                          size: float = 4.2) -> Figure:
    """The same axis/angle list applied about current axes and about fixed axes.

    Left: every step about the current frame (post-multiply,
    R = R_1 R_2 ... R_n); right: every step about the fixed frame (pre-multiply,
    R = R_n ... R_2 R_1). Each panel shows frame 0 faded and dashed, the intermediate
    frames dash-dotted and labelled with their number, and the end frame solid, with a
    legend that says so; the different end frames are side by side.

    Parameters
    ----------
    steps : iterable of (axis, angle) or (axis, angle, frame)
        Axis/angle pairs; a third item (a frame name) is ignored.
    degrees : bool
        Whether the angles are in degrees.
    size : float
        Width and height of one panel, in inches.

    Returns
    -------
    matplotlib.figure.Figure
    """
    pairs = [tuple(step)[:2] for step in steps]
    if not pairs:
        raise ValueError("plot_fixed_vs_current needs at least one (axis, angle) pair")
    fig = new_figure(2 * size, size + 0.7)
    for col, frame in enumerate(("current", "fixed")):
        seq = check_steps([(axis, angle, frame) for axis, angle in pairs], degrees)
        order = pairs if frame == "current" else pairs[::-1]
        verb = "post" if frame == "current" else "pre"
        title = f"about {frame} axes ({verb}-multiply)\nR = {product_label(order, degrees)}"
        ax = new_axes3d(fig.add_subplot(1, 2, col + 1, projection="3d"), title=title)
        frames = cumulative_frames(seq, degrees)
        draw_frame(ax, frames[0], label=0, **FRAME_STYLES["before"])
        for i, R in enumerate(frames[1:-1], start=1):
            draw_frame(ax, R, label=i, **FRAME_STYLES["between"])
        draw_frame(ax, frames[-1], label=len(seq), **FRAME_STYLES["after"])
    n = len(pairs)
    entries = [("before", "frame 0 (start)")]
    if n > 1:
        between = "frame 1" if n == 2 else f"frames 1-{n - 1}"
        entries.append(("between", f"{between} (on the way)"))
    entries.append(("after", f"frame {n} (end)"))
    style_legend(fig, entries)
    fig.subplots_adjust(left=0.0, right=0.96, bottom=0.1, top=0.88, wspace=0.1)
    return fig
