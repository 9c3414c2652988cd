"""Coordinate frames drawn as three coloured arrows on a 3D matplotlib Axes.

Colours follow the usual convention everywhere in the course: x red, y green, z blue.
"""

import numpy as np
import matplotlib.pyplot as plt

AXIS_NAMES = ("x", "y", "z")
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")

_SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def subscript(label):
    """Return `label` with its digits as Unicode subscripts ("1" -> "₁").

    Parameters
    ----------
    label : str or int
        Frame label such as ``"1"`` or ``"2'"``.

    Returns
    -------
    str
    """
    return str(label).translate(_SUBSCRIPTS)


def draw_frame(ax, R, origin=(0, 0, 0), label="", length=1.0, alpha=1.0, linestyle="-"):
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


def new_axes3d(ax=None, title="", limits=1.2):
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
        fig = plt.figure(figsize=(4, 4))
        ax = fig.add_subplot(projection="3d")
    for set_lim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        set_lim(-limits, limits)
    ax.set_box_aspect((1, 1, 1))  # equal aspect: a rotated frame keeps its right angles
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
