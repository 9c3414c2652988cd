"""The text's naive inverse formulas, and how far their round trip drifts near a singularity.

The lecture text gives closed forms for the inverse problems (ZYZ Euler angles, and
axis-angle; roll-pitch-yaw "by a similar method").  They are exact in exact arithmetic but
lose accuracy in floating point as the rotation approaches a singular configuration.  The
functions ``naive_matrix_to_*`` type them in literally (with the text's ``Atan2(x, y)``
translated to ``np.arctan2(y, x)``), and :func:`plot_roundtrip_error` compares their round
trip ``forward(inverse(R))`` with rotlib's, so that a learner sees why rotlib's inverse
functions are not written that way.
"""
from typing import Any, Callable, Optional, Sequence, cast

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

import rotlib as rl
from rotlib.plot.frames import DPI

__all__ = [
    "naive_matrix_to_zyz",
    "naive_matrix_to_rpy",
    "naive_matrix_to_axis_angle",
    "roundtrip_error",
    "near_singular_samples",
    "plot_roundtrip_error",
    "ERROR_FLOOR",
]

#: Errors below this (exact round trips) are drawn at this height on the log scale.
ERROR_FLOOR = 1e-18
#: Where a NaN round trip (no answer at all) is marked.
NAN_HEIGHT = 1.0


def _entries(R: Any) -> dict[str, Any]:
    """The nine entries r_ij of R (shape S+(3,3)) as arrays of shape S, 1-based names."""
    R = np.asarray(R, dtype=float)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"expected matrices of shape (..., 3, 3), got shape {R.shape}")
    return {f"r{i + 1}{j + 1}": R[..., i, j] for i in range(3) for j in range(3)}


def _check_branch(branch: int) -> None:
    if branch not in (1, -1):
        raise ValueError(f"branch must be 1 or -1, got {branch!r}")


def naive_matrix_to_zyz(R: Any, branch: int = 1) -> Any:
    """ZYZ Euler angles by the text's formulas, typed in literally.

    ``theta = Atan2(r33, ±sqrt(1 - r33**2))``, ``phi = Atan2(±r13, ±r23)``,
    ``psi = Atan2(∓r31, ±r32)``, where the text's ``Atan2(x, y)`` is ``np.arctan2(y, x)``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (not validated: this is a teaching specimen).
    branch : {1, -1}
        1 for the text's first solution (``s_theta > 0``), -1 for the second.

    Returns
    -------
    ndarray, shape (..., 3)
        ``phi, theta, psi``.  Inaccurate near ``theta = 0`` and ``theta = pi``, and
        arbitrary (not the text's convention) exactly there.
    """
    _check_branch(branch)
    r = _entries(R)
    s_theta = branch * np.sqrt(np.clip(1.0 - r["r33"] ** 2, 0.0, None))
    theta = np.arctan2(s_theta, r["r33"])
    phi = np.arctan2(branch * r["r23"], branch * r["r13"])
    psi = np.arctan2(branch * r["r32"], -branch * r["r31"])
    return np.stack([phi, theta, psi], axis=-1)


def naive_matrix_to_rpy(R: Any, branch: int = 1) -> Any:
    """Roll, pitch, yaw by the closed forms "similar to the Euler angles", read entry by entry.

    ``theta = Atan2(±hypot(r11, r21), -r31)``, ``phi = Atan2(±r11, ±r21)``,
    ``psi = Atan2(±r33, ±r32)`` (text's ``Atan2(x, y)`` = ``np.arctan2(y, x)``), for
    ``R = R_{z,phi} R_{y,theta} R_{x,psi}``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (not validated).
    branch : {1, -1}
        1 for ``cos(theta) >= 0``, -1 for ``cos(theta) <= 0``.

    Returns
    -------
    ndarray, shape (..., 3)
        ``phi, theta, psi``.  Inaccurate near ``theta = ±pi/2``: phi and psi are each read
        from entries of size ``|cos(theta)|`` that carry absolute rounding noise.
    """
    _check_branch(branch)
    r = _entries(R)
    c_theta = branch * np.hypot(r["r11"], r["r21"])
    theta = np.arctan2(-r["r31"], c_theta)
    phi = np.arctan2(branch * r["r21"], branch * r["r11"])
    psi = np.arctan2(branch * r["r32"], branch * r["r33"])
    return np.stack([phi, theta, psi], axis=-1)


def naive_matrix_to_axis_angle(R: Any) -> tuple[Any, Any]:
    """Axis and angle by the text's formulas, typed in literally.

    ``theta = acos((r11 + r22 + r33 - 1) / 2)`` and
    ``k = (r32 - r23, r13 - r31, r21 - r12) / (2 sin(theta))``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (not validated).

    Returns
    -------
    k : ndarray, shape (..., 3)
        The axis; NaN at ``theta = 0`` (0/0) and garbage near ``theta = pi``.
    theta : ndarray, shape (...)
        The angle in [0, pi].  The cosine is clipped to [-1, 1] so that rounding alone does
        not give NaN (the kindest reading of the text); still only ~1e-8 accurate near 0.
    """
    r = _entries(R)
    cos_theta = (r["r11"] + r["r22"] + r["r33"] - 1.0) / 2.0
    theta = np.arccos(np.clip(cos_theta, -1.0, 1.0))
    skew = np.stack([r["r32"] - r["r23"], r["r13"] - r["r31"], r["r21"] - r["r12"]], axis=-1)
    # 0/0 at theta = 0 is the text's "axis undefined": let it be NaN, silently.
    with np.errstate(divide="ignore", invalid="ignore"):
        k = skew / (2.0 * np.sin(theta))[..., None]
    return k, theta


def _zyz_forward(a: Any) -> Any:
    return rl.zyz_to_matrix(a[..., 0], a[..., 1], a[..., 2])


def _rpy_forward(a: Any) -> Any:
    return rl.rpy_to_matrix(a[..., 0], a[..., 1], a[..., 2])


def _axis_angle_forward(k_theta: Any) -> Any:
    k, theta = k_theta
    # rotlib rejects a NaN axis; the naive formula's NaN must show up as a NaN error instead.
    bad = ~np.all(np.isfinite(k), axis=-1) | np.all(k == 0, axis=-1)
    safe_k = np.where(bad[..., None], [0.0, 0.0, 1.0], k)
    out = rl.axis_angle_to_matrix(safe_k, theta)
    return np.where(bad[..., None, None], np.nan, out)


# kind -> (naive inverse, rotlib inverse, forward map)
_KINDS: dict[str, tuple[Callable[..., Any], Callable[..., Any], Callable[[Any], Any]]] = {
    "zyz": (naive_matrix_to_zyz, rl.matrix_to_zyz, _zyz_forward),
    "rpy": (naive_matrix_to_rpy, rl.matrix_to_rpy, _rpy_forward),
    "axis_angle": (naive_matrix_to_axis_angle, rl.matrix_to_axis_angle, _axis_angle_forward),
}

# kind -> [(label of the singular point, parameters at distance d from it)]
_SINGULARITIES: dict[str, Any] = {
    "zyz": [(r"$\theta \to 0$", lambda d: d), (r"$\theta \to \pi$", lambda d: np.pi - d)],
    "rpy": [(r"$\theta \to +\pi/2$", lambda d: np.pi / 2 - d),
            (r"$\theta \to -\pi/2$", lambda d: -np.pi / 2 + d)],
    "axis_angle": [(r"$\theta \to 0$", lambda d: d), (r"$\theta \to \pi$", lambda d: np.pi - d)],
}

_TITLES = {"zyz": "ZYZ Euler angles", "rpy": "roll-pitch-yaw", "axis_angle": "axis-angle"}


def _check_kind(kind: str) -> None:
    if kind not in _KINDS:
        raise ValueError(f"kind must be one of {sorted(_KINDS)}, got {kind!r}")


def roundtrip_error(R: Any, kind: str, naive: bool = False) -> Any:
    """Frobenius norm of ``forward(inverse(R)) - R`` per matrix.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices.
    kind : {"zyz", "rpy", "axis_angle"}
        Which parameterization.
    naive : bool
        Use the text's closed forms instead of rotlib's inverse.

    Returns
    -------
    ndarray, shape (...)
        The error; NaN where the naive formula gives NaN.
    """
    _check_kind(kind)
    naive_inverse, rotlib_inverse, forward = _KINDS[kind]
    R = np.asarray(R, dtype=float)
    params = naive_inverse(R) if naive else rotlib_inverse(R)
    return np.linalg.norm(forward(params) - R, axis=(-2, -1))


def near_singular_samples(kind: str, distances: Any, seed: int = 0) -> Any:
    """Rotation matrices at the given distances from each singular point of ``kind``.

    The other parameters are drawn at random (seeded), and each matrix is passed through
    ``(R Q) Q^T`` with a random rotation ``Q``: the same matrix up to rounding, but with
    rounding noise of order 1e-16 in every entry, as a matrix computed in a notebook has.

    Parameters
    ----------
    kind : {"zyz", "rpy", "axis_angle"}
    distances : array_like, shape (n,)
        Distances of the angle theta from the singular value, in radians.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    list of (str, ndarray of shape (n, 3, 3))
        One (label, matrices) pair per singular point.
    """
    _check_kind(kind)
    d = np.asarray(distances, dtype=float)
    rng = np.random.default_rng(seed)
    samples = []
    for label, theta_at in _SINGULARITIES[kind]:
        theta = theta_at(d)
        if kind == "axis_angle":
            R0 = rl.axis_angle_to_matrix(rng.normal(size=d.shape + (3,)), theta)
        else:
            phi, psi = rng.uniform(-np.pi, np.pi, size=(2,) + d.shape)
            R0 = _KINDS[kind][2](np.stack([phi, theta, psi], axis=-1))
        Q = rl.zyz_to_matrix(*rng.uniform(-np.pi, np.pi, size=(3,) + d.shape))
        samples.append((label, (R0 @ Q) @ np.swapaxes(Q, -1, -2)))
    return samples


def plot_roundtrip_error(kind: str, n: int = 120, seed: int = 0, dmin: float = 1e-12,
                         dmax: float = 1.0, axes: Optional[Sequence[Any]] = None) -> Figure:
    """Round-trip error of the text's naive inverse vs rotlib's, near each singularity.

    One panel per singular point (theta -> 0 and theta -> pi for ZYZ and axis-angle,
    pitch -> ±pi/2 for RPY): Frobenius error of ``forward(inverse(R)) - R`` (log scale)
    against the distance of theta from the singular value (log scale), with a reference
    line at machine epsilon.

    Parameters
    ----------
    kind : {"zyz", "rpy", "axis_angle"}
    n : int
        Number of distances, log-spaced in [dmin, dmax].
    seed : int
        Seed for the random other parameters and the noise rotation.
    dmin, dmax : float
        Range of distances, 0 < dmin < dmax.
    axes : sequence of two matplotlib Axes, optional
        Where to draw; a new figure with two panels when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_kind(kind)
    if not 0 < dmin < dmax:
        raise ValueError(f"need 0 < dmin < dmax, got dmin={dmin}, dmax={dmax}")
    if int(n) < 2:
        raise ValueError(f"need n >= 2 distances, got n={n}")
    d = np.logspace(np.log10(dmin), np.log10(dmax), int(n))
    samples = near_singular_samples(kind, d, seed=seed)
    fig: Figure
    if axes is None:
        fig, axes = plt.subplots(1, len(samples), figsize=(10, 4), sharey=True,
                                 layout="constrained", dpi=DPI)
    fig = cast(Figure, axes[0].figure)
    for ax, (label, R) in zip(axes, samples):
        _error_panel(ax, d, R, kind, label)
    axes[0].set_ylabel(r"round-trip error $\|R' - R\|_F$")
    fig.suptitle(f"{_TITLES[kind]}: the text's formulas vs rotlib near the singularities")
    return fig


def _error_panel(ax: Any, d: Any, R: Any, kind: str, label: str) -> None:
    """One panel: naive and rotlib errors against distance, and the epsilon line."""
    for naive, style, name in [(True, "o", "text's formulas (naive)"),
                               (False, "s", "rotlib")]:
        err = np.maximum(roundtrip_error(R, kind, naive=naive), ERROR_FLOOR)
        ax.loglog(d, err, style, markersize=3, alpha=0.7, label=name)
        failed = np.isnan(err)
        if failed.any():  # the formula gave no answer at all (x/0): mark it at the top
            ax.loglog(d[failed], np.full(failed.sum(), NAN_HEIGHT), "x", color="tab:red",
                      markersize=5, label="no answer (NaN: 0/0)")
    ax.axhline(np.finfo(float).eps, color="k", linestyle="--", linewidth=1,
               label=r"machine $\varepsilon \approx 2.2\cdot 10^{-16}$")
    ax.set_xlabel("distance of $\\theta$ from the singular value (rad)")
    ax.set_title(label)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
