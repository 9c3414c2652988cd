"""Gimbal lock, seen: the frame of three angles together with the three axes turned about.

A ZYZ rotation ``R_{z,phi} R_{y,theta} R_{z,psi}`` turns first about ``z_0`` (by phi), then
about the current ``y_a`` (by theta), then about the current ``z_b`` (by psi).  At
``theta = 0`` the third axis ``z_b`` is ``z_0`` again: phi and psi turn about the same line,
only ``phi + psi`` matters, and one degree of freedom is lost (at ``theta = pi``, ``z_b = -z_0``
and only ``phi - psi`` matters).  Roll-pitch-yaw read in the current frame
(``R_{z,phi} R_{y,theta} R_{x,psi}``: about ``z_0``, the current ``y``, the current ``x``) loses
one the same way at ``theta = ±pi/2``.

:func:`gimbal_explorer` draws this with sliders (ipywidgets); :func:`plot_gimbal_lock` is the
static grid of panels for a page that must not change.
"""
import base64
from typing import Any, Optional, Sequence

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

import rotlib as rl
from rotlib.plot.frames import draw_frame, new_axes3d, new_figure

__all__ = ["gimbal_axes", "draw_gimbal", "plot_gimbal_lock", "explorer_figure", "gimbal_explorer"]

# convention -> (forward map, the three rotation axes as (axis letter, frame label))
_CONVENTIONS: dict[str, Any] = {
    "zyz": (rl.zyz_to_matrix, (("z", "z_0"), ("y", "y_a"), ("z", "z_b"))),
    "rpy": (rl.rpy_to_matrix, (("z", "z_0"), ("y", "y_a"), ("x", "x_b"))),
}
_BASIC = {"x": rl.rotx, "y": rl.roty, "z": rl.rotz}
_UNIT = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]),
         "z": np.array([0.0, 0.0, 1.0])}
#: Half-length of the drawn rotation axes: beyond the frame's unit arrows, so both show.
AXIS_REACH = 1.35
_ANGLE_NAMES = (r"\phi", r"\theta", r"\psi")
# The rotation axes get colours of their own, so they are not mistaken for frame axes
# (x red, y green, z blue); the third is dashed so that it shows when it covers the first.
_AXIS_STYLES = (dict(color="tab:purple", linestyle="-", linewidth=4, alpha=0.45),
                dict(color="tab:orange", linestyle="-", linewidth=3, alpha=0.8),
                dict(color="black", linestyle="--", linewidth=2, alpha=0.9))


def _check_convention(convention: str) -> None:
    if convention not in _CONVENTIONS:
        raise ValueError(f"convention must be one of {sorted(_CONVENTIONS)}, "
                         f"got {convention!r}")


def _radians(angles: Any, degrees: bool) -> Any:
    angles = np.asarray(angles, dtype=float)
    if angles.shape != (3,) or not np.all(np.isfinite(angles)):
        raise ValueError(f"expected three finite angles (phi, theta, psi), got {angles!r}")
    return np.deg2rad(angles) if degrees else angles


def gimbal_axes(phi: float, theta: float, psi: float, convention: str = "zyz",
                degrees: bool = False) -> Any:
    """The three axes the rotations turn about, in the fixed frame.

    The k-th axis is the k-th basic axis carried by the first k-1 rotations (a rotation
    about the current frame turns about the axis as the earlier rotations left it).

    Parameters
    ----------
    phi, theta, psi : float
        The three angles (only phi and theta move the axes; psi is accepted for symmetry).
    convention : {"zyz", "rpy"}
    degrees : bool

    Returns
    -------
    ndarray, shape (3, 3)
        Row k is the unit vector of the k-th rotation axis.
    """
    _check_convention(convention)
    angles = _radians([phi, theta, psi], degrees)
    R = np.eye(3)
    axes = []
    for (letter, _), angle in zip(_CONVENTIONS[convention][1], angles):
        axes.append(R @ _UNIT[letter])
        R = R @ _BASIC[letter](angle)
    return np.array(axes)


def _lock_note(convention: str, theta: float) -> str:
    """The one-line verdict on the panel: which combination is all that matters, if any."""
    s = abs(np.cos(theta)) if convention == "rpy" else abs(np.sin(theta))
    if s > 1e-9:
        return ""
    # first and third axes parallel (+) or antiparallel (-)
    same = (np.cos(theta) > 0) if convention == "zyz" else (np.sin(theta) < 0)
    return r"gimbal lock: only $\phi + \psi$ matters" if same else \
        r"gimbal lock: only $\phi - \psi$ matters"


def draw_gimbal(ax: Any, phi: float, theta: float, psi: float, convention: str = "zyz",
                degrees: bool = False, title: Optional[str] = None) -> Any:
    """Draw the frame of (phi, theta, psi) and the three rotation axes on a 3D axes.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
    phi, theta, psi : float
    convention : {"zyz", "rpy"}
    degrees : bool
        Angles in degrees (also how they are printed in the title).
    title : str, optional
        Default: the three angles and, at a singularity, which combination matters.

    Returns
    -------
    Axes3D
        ``ax``.
    """
    _check_convention(convention)
    forward, names = _CONVENTIONS[convention]
    rad = _radians([phi, theta, psi], degrees)
    for k, (axis, (_, frame_axis), style) in enumerate(
            zip(gimbal_axes(rad[0], rad[1], rad[2], convention=convention), names, _AXIS_STYLES)):
        line = np.outer([-AXIS_REACH, AXIS_REACH], axis)
        ax.plot(line[:, 0], line[:, 1], line[:, 2],
                label=f"axis {k + 1}: ${frame_axis}$ (${_ANGLE_NAMES[k]}$)", **style)
    # frames after the axes, so that their arrows are drawn on top
    draw_frame(ax, np.eye(3), label="0", length=1.0, alpha=0.25, linestyle=":")
    draw_frame(ax, forward(*rad), label="1", length=1.0)
    if title is None:
        shown = np.rad2deg(rad) if degrees else rad
        unit = "°" if degrees else ""
        title = ", ".join(f"${n}={v:.0f}{unit}$" if degrees else f"${n}={v:.2f}$"
                          for n, v in zip(_ANGLE_NAMES, shown))
        note = _lock_note(convention, rad[1])
        title = f"{title}\n{note}" if note else title
    ax.set_title(title, fontsize=9)
    return ax


def plot_gimbal_lock(pairs: Sequence[tuple[float, float]] = ((90, -30), (0, 60), (-90, 150)),
                     thetas: Sequence[float] = (0, 45), convention: str = "zyz",
                     degrees: bool = True) -> Figure:
    """A fixed grid of panels: same ``phi + psi``, singular vs regular theta.

    Row r uses ``theta = thetas[r]``; column c uses ``(phi, psi) = pairs[c]``.  With the
    default pairs (all with ``phi + psi = 60°``) the top row (theta = 0) shows one and the same
    frame three times, the bottom row (theta = 45°) three different frames.  (The default
    phi keep the second axis, at azimuth phi + 90°, out of the default line of sight, along
    which it would shrink to a dot.)

    Parameters
    ----------
    pairs : sequence of (phi, psi)
    thetas : sequence of float
    convention : {"zyz", "rpy"}
    degrees : bool

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_convention(convention)
    pairs, thetas = list(pairs), list(thetas)
    if not pairs or not thetas:
        raise ValueError("need at least one (phi, psi) pair and one theta")
    # fixed margins, not a layout engine: a layout pass would draw every 3D panel twice
    fig = new_figure(3.4 * len(pairs), 3.4 * len(thetas) + 0.7)
    fig.subplots_adjust(left=0.02, right=0.96, bottom=0.7 / fig.get_figheight(), top=0.9,
                        wspace=0.15, hspace=0.2)
    for r, theta in enumerate(thetas):
        for c, (phi, psi) in enumerate(pairs):
            ax = fig.add_subplot(len(thetas), len(pairs), r * len(pairs) + c + 1,
                                 projection="3d")
            new_axes3d(ax, limits=AXIS_REACH)
            draw_gimbal(ax, phi, theta, psi, convention=convention, degrees=degrees)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 6), fontsize=8)
    fig.suptitle(f"{convention.upper()}: the three rotation axes and the frame they produce")
    return fig


#: Slider start values (degrees): phi, psi, and theta per convention (at gimbal lock).
_START: dict[str, Any] = {"phi": 60.0, "psi": 30.0, "theta": {"zyz": 0.0, "rpy": 90.0}}


def explorer_figure(phi: float, theta: float, psi: float, convention: str = "zyz") -> Figure:
    """The explorer's picture for one slider setting (degrees): frame, axes and legend.

    Parameters
    ----------
    phi, theta, psi : float
        Angles in degrees.
    convention : {"zyz", "rpy"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(5.4, 5.0)
    ax = new_axes3d(fig.add_subplot(projection="3d"), limits=AXIS_REACH)
    draw_gimbal(ax, phi, theta, psi, convention=convention, degrees=True)
    ax.legend(loc="lower left", fontsize=8)
    return fig


def _explorer_plot(convention: str) -> Any:
    """The function the sliders call: one fresh figure per slider move."""
    def show(phi: float, theta: float, psi: float) -> None:
        explorer_figure(phi, theta, psi, convention)
        plt.show()
    return show


def _png(fig: Figure) -> bytes:
    """The PNG bytes of `fig` (closed afterwards), as the notebook's inline backend draws it."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def gimbal_explorer(convention: str = "zyz") -> Any:
    """Sliders for phi, theta, psi (degrees) that redraw the frame and the rotation axes.

    The widget's stored output carries a picture of its start setting: a front end that
    cannot show widgets (an untrusted notebook, a static page, no kernel) shows that
    picture and a line saying how to get the sliders, instead of the widget's text.
    Without ipywidgets, prints one line saying so and shows :func:`plot_gimbal_lock`.

    Parameters
    ----------
    convention : {"zyz", "rpy"}

    Returns
    -------
    ipywidgets.interactive or matplotlib.figure.Figure
        The widget (display it, or let it be the cell's value), or the static figure.
    """
    _check_convention(convention)
    try:
        import ipywidgets as widgets
    except ImportError:
        print("ipywidgets is not installed: showing the static panels instead of sliders.")
        return plot_gimbal_lock(convention=convention)
    start = dict(phi=_START["phi"], theta=_START["theta"][convention], psi=_START["psi"])
    still = explorer_figure(**start, convention=convention)
    still.text(0.5, 0.02, "A picture of the sliders' start: run this cell to move them.",
               ha="center", fontsize=9, style="italic")
    picture = base64.b64encode(_png(still))

    class Explorer(widgets.interactive):  # type: ignore[misc]  # ipywidgets is untyped
        def _repr_mimebundle_(self, **kwargs: Any) -> dict[str, Any]:
            # the sliders where widgets work; elsewhere the start picture and a sentence
            bundle: dict[str, Any] = super()._repr_mimebundle_(**kwargs)
            bundle["image/png"] = picture.decode("ascii")
            bundle["text/plain"] = ("Sliders for phi, theta, psi: run this cell in a "
                                    "running notebook to move them.")
            return bundle

    slider = dict(min=-180.0, max=180.0, step=5.0, continuous_update=False)
    return Explorer(
        _explorer_plot(convention),
        phi=widgets.FloatSlider(value=start["phi"], description="φ (deg)", **slider),
        theta=widgets.FloatSlider(value=start["theta"], description="θ (deg)", **slider),
        psi=widgets.FloatSlider(value=start["psi"], description="ψ (deg)", **slider),
    )
