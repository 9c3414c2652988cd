"""Tests of rotlib.plot.gimbal and rotlib.plot.accuracy (Agg backend, no display)."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import rotlib as rl  # noqa: E402
from rotlib.plot import accuracy, gimbal  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# --- the naive formulas are the text's, and are right away from the singularities ---------

def _random_angles(seed, n=50):
    rng = np.random.default_rng(seed)
    phi, psi = rng.uniform(-np.pi, np.pi, (2, n))
    return phi, rng.uniform(0.2, np.pi - 0.2, n), psi


def test_naive_zyz_recovers_angles_both_branches():
    phi, theta, psi = _random_angles(1)
    R = rl.zyz_to_matrix(phi, theta, psi)
    np.testing.assert_allclose(accuracy.naive_matrix_to_zyz(R), np.stack([phi, theta, psi], -1),
                               atol=1e-12)
    other = accuracy.naive_matrix_to_zyz(R, branch=-1)
    np.testing.assert_allclose(rl.zyz_to_matrix(*np.moveaxis(other, -1, 0)), R, atol=1e-12)
    assert np.all(other[:, 1] < 0)


def test_naive_rpy_recovers_angles_both_branches():
    rng = np.random.default_rng(2)
    phi, psi = rng.uniform(-np.pi, np.pi, (2, 50))
    theta = rng.uniform(-1.3, 1.3, 50)
    R = rl.rpy_to_matrix(phi, theta, psi)
    np.testing.assert_allclose(accuracy.naive_matrix_to_rpy(R), np.stack([phi, theta, psi], -1),
                               atol=1e-12)
    other = accuracy.naive_matrix_to_rpy(R, branch=-1)
    np.testing.assert_allclose(rl.rpy_to_matrix(*np.moveaxis(other, -1, 0)), R, atol=1e-12)
    assert np.all(np.cos(other[:, 1]) < 0)


def test_naive_axis_angle_recovers_axis_and_angle():
    rng = np.random.default_rng(3)
    k = rng.normal(size=(50, 3))
    k /= np.linalg.norm(k, axis=-1, keepdims=True)
    theta = rng.uniform(0.2, np.pi - 0.2, 50)
    k_out, theta_out = accuracy.naive_matrix_to_axis_angle(rl.axis_angle_to_matrix(k, theta))
    np.testing.assert_allclose(theta_out, theta, atol=1e-12)
    np.testing.assert_allclose(k_out, k, atol=1e-12)


def test_naive_formulas_fail_where_the_text_says_and_silently():
    with np.errstate(all="raise"):  # no floating-point warning may escape into a notebook
        k, theta = accuracy.naive_matrix_to_axis_angle(np.eye(3))
    assert theta == 0 and np.all(np.isnan(k))
    # exactly singular ZYZ: the formulas read atan2(0, 0) and lose phi + psi entirely
    R = rl.zyz_to_matrix(0.4, 0.0, 0.3)
    assert accuracy.roundtrip_error(R, "zyz", naive=True) > 0.5
    assert accuracy.roundtrip_error(R, "zyz") < 1e-14


@pytest.mark.parametrize("kind", ["zyz", "rpy", "axis_angle"])
def test_naive_is_poor_and_rotlib_accurate_near_singularities(kind):
    d = np.logspace(-10, -8, 10)
    for _, R in accuracy.near_singular_samples(kind, d, seed=0):
        assert rl.is_rotation(R).all()
        assert np.nanmax(accuracy.roundtrip_error(R, kind, naive=True)) > 1e-10
        assert accuracy.roundtrip_error(R, kind).max() <= 1e-14


def test_samples_are_seeded():
    a = accuracy.near_singular_samples("zyz", [1e-3, 1e-6], seed=5)
    b = accuracy.near_singular_samples("zyz", [1e-3, 1e-6], seed=5)
    for (la, Ra), (lb, Rb) in zip(a, b):
        assert la == lb and np.array_equal(Ra, Rb)


# --- the error plot ---------------------------------------------------------------------

@pytest.mark.parametrize("kind, titles", [
    ("zyz", [r"$\theta \to 0$", r"$\theta \to \pi$"]),
    ("rpy", [r"$\theta \to +\pi/2$", r"$\theta \to -\pi/2$"]),
    ("axis_angle", [r"$\theta \to 0$", r"$\theta \to \pi$"]),
])
def test_plot_roundtrip_error_has_panels_lines_and_labels(kind, titles):
    fig = accuracy.plot_roundtrip_error(kind, n=20)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == titles
    for ax in axes:
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        labels = ax.get_legend_handles_labels()[1]
        assert "rotlib" in labels and "text's formulas (naive)" in labels
        assert any("machine" in label for label in labels)
        eps_lines = [ln for ln in ax.get_lines() if np.allclose(ln.get_ydata(),
                                                                np.finfo(float).eps)]
        assert eps_lines, "no reference line at machine epsilon"
        assert "distance" in ax.get_xlabel()
    assert "error" in axes[0].get_ylabel()


def test_plot_roundtrip_error_is_reproducible():
    def data(fig):
        return [ln.get_ydata().copy() for ax in fig.axes for ln in ax.get_lines()]
    a, b = data(accuracy.plot_roundtrip_error("zyz", n=10)), data(
        accuracy.plot_roundtrip_error("zyz", n=10))
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def test_axis_angle_plot_marks_the_nan_answers():
    fig = accuracy.plot_roundtrip_error("axis_angle", n=30, dmin=1e-12, dmax=1e-6)
    assert any("NaN" in label for label in fig.axes[0].get_legend_handles_labels()[1])


@pytest.mark.parametrize("kwargs, match", [
    (dict(kind="xyz"), "kind must be one of"),
    (dict(kind="zyz", dmin=0.0), "dmin"),
    (dict(kind="zyz", dmin=1.0, dmax=0.1), "dmin"),
    (dict(kind="zyz", n=1), "n >= 2"),
])
def test_plot_roundtrip_error_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        accuracy.plot_roundtrip_error(**kwargs)


def test_naive_bad_input():
    with pytest.raises(ValueError, match="shape"):
        accuracy.naive_matrix_to_zyz(np.eye(2))
    with pytest.raises(ValueError, match="branch"):
        accuracy.naive_matrix_to_rpy(np.eye(3), branch=0)
    with pytest.raises(ValueError, match="kind"):
        accuracy.roundtrip_error(np.eye(3), "quaternion")


# --- gimbal lock ------------------------------------------------------------------------

def test_gimbal_axes_coincide_at_the_singularity():
    a = gimbal.gimbal_axes(0.3, 0.0, 0.2)
    np.testing.assert_allclose(a[0], a[2])                      # ZYZ, theta = 0: z_b = z_0
    np.testing.assert_allclose(gimbal.gimbal_axes(0.3, np.pi, 0.2)[2], -a[0], atol=1e-15)
    rpy = gimbal.gimbal_axes(30, 90, 10, convention="rpy", degrees=True)
    np.testing.assert_allclose(rpy[2], -rpy[0], atol=1e-15)     # RPY, pitch 90°: x_b = -z_0
    regular = gimbal.gimbal_axes(0.3, 0.5, 0.2)
    assert abs(regular[0] @ regular[2]) < 0.9
    # each axis is the basic axis carried by the earlier rotations
    np.testing.assert_allclose(regular[1], rl.rotz(0.3) @ [0, 1, 0])
    np.testing.assert_allclose(regular[2], rl.rotz(0.3) @ rl.roty(0.5) @ [0, 0, 1])


def test_plot_gimbal_lock_grid_titles_and_legend():
    fig = gimbal.plot_gimbal_lock()
    assert len(fig.axes) == 6
    titles = [ax.get_title() for ax in fig.axes]
    assert all("gimbal lock" in t and r"\phi + \psi" in t for t in titles[:3])
    assert not any("gimbal lock" in t for t in titles[3:])
    assert len(fig.legends) == 1
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["axis 1: $z_0$ ($\\phi$)", "axis 2: $y_a$ ($\\theta$)",
                      "axis 3: $z_b$ ($\\psi$)"]
    for ax in fig.axes:
        assert ax.name == "3d"
        tips = {t.get_text() for t in ax.texts}
        assert {"x₁", "y₁", "z₁", "x₀"} <= tips


def test_plot_gimbal_lock_rpy_and_theta_pi_notes():
    fig = gimbal.plot_gimbal_lock(pairs=[(30, 0)], thetas=[90, -90], convention="rpy")
    titles = [ax.get_title() for ax in fig.axes]
    assert r"\phi - \psi" in titles[0] and r"\phi + \psi" in titles[1]
    fig = gimbal.plot_gimbal_lock(pairs=[(30, 0)], thetas=[180])
    assert r"\phi - \psi" in fig.axes[0].get_title()


def test_gimbal_bad_input():
    with pytest.raises(ValueError, match="convention"):
        gimbal.gimbal_axes(0, 0, 0, convention="xyz")
    with pytest.raises(ValueError, match="three finite angles"):
        gimbal.gimbal_axes(0, np.nan, 0)
    with pytest.raises(ValueError, match="at least one"):
        gimbal.plot_gimbal_lock(pairs=[])
    with pytest.raises(ValueError, match="convention"):
        gimbal.gimbal_explorer(convention="zxz")


def test_gimbal_explorer_has_three_sliders_and_draws():
    widget = gimbal.gimbal_explorer()
    sliders = [w for w in widget.children if hasattr(w, "min") and hasattr(w, "value")]
    assert [s.description for s in sliders] == ["φ (deg)", "θ (deg)", "ψ (deg)"]
    assert sliders[1].value == 0.0
    plt.close("all")
    widget.update()                      # redraw with the current slider values
    assert len(plt.get_fignums()) == 1   # drew one figure, the frame with its axes
    ax = plt.gcf().axes[0]
    assert ax.name == "3d" and "gimbal lock" in ax.get_title()


def test_gimbal_explorer_without_ipywidgets(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ipywidgets", None)   # "import ipywidgets" now fails
    fig = gimbal.gimbal_explorer()
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "ipywidgets" in out
    assert len(fig.axes) == 6


def test_gimbal_explorer_output_has_a_picture_for_front_ends_without_widgets():
    import base64
    import io

    from PIL import Image

    bundle = gimbal.gimbal_explorer()._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle   # sliders where they work
    assert "run this cell" in bundle["text/plain"]                   # not the widget's repr
    with Image.open(io.BytesIO(base64.b64decode(bundle["image/png"]))) as picture:
        assert picture.format == "PNG" and min(picture.size) >= 400
    # the picture's figure is closed: only the sliders' own drawing may be open
    stills = [f for f in map(plt.figure, plt.get_fignums()) if f.texts]
    assert stills == []
