"""Basic rotations rotx, roty, rotz: the text's matrices, shapes, degrees, group laws."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rotlib as rl
from strategies import AXES, PI, angles, ref_rot

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

ROT = {"x": rl.rotx, "y": rl.roty, "z": rl.rotz}
E = np.eye(3)


@pytest.mark.parametrize("axis", AXES)
@given(theta=angles)
def test_matches_the_text(axis, theta):
    np.testing.assert_allclose(ROT[axis](theta), ref_rot(axis, theta), rtol=0, atol=1e-15)


@pytest.mark.parametrize("axis, v, image", [
    ("x", E[1], E[2]), ("y", E[2], E[0]), ("z", E[0], E[1]),
])
def test_quarter_turn_is_counterclockwise(axis, v, image):
    # active rotation, right-hand rule: x -> y about z, y -> z about x, z -> x about y
    np.testing.assert_allclose(ROT[axis](PI / 2) @ v, image, atol=1e-15)


@pytest.mark.parametrize("axis", AXES)
@given(theta=angles)
def test_axis_is_fixed_and_det_one(axis, theta):
    R = ROT[axis](theta)
    k = E["xyz".index(axis)]
    assert np.array_equal(R @ k, k)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("axis", AXES)
@given(a=angles, b=angles)
def test_angles_add(axis, a, b):
    rot = ROT[axis]
    np.testing.assert_allclose(rot(a) @ rot(b), rot(a + b), atol=2e-15)
    np.testing.assert_allclose(rot(a) @ rot(-a), E, atol=2e-15)


@pytest.mark.parametrize("axis", AXES)
def test_scalar_gives_one_float64_matrix(axis):
    for theta in (0.3, 1, np.float32(0.3), np.array(0.3)):
        R = ROT[axis](theta)
        assert isinstance(R, np.ndarray)
        assert R.shape == (3, 3) and R.dtype == np.float64


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("shape", [(5,), (2, 3), (1, 4, 1)])
def test_batch_shape_and_values(axis, shape):
    theta = np.random.default_rng(1).uniform(-PI, PI, shape)
    R = ROT[axis](theta)
    assert R.shape == shape + (3, 3)
    for idx in np.ndindex(shape):
        np.testing.assert_allclose(R[idx], ROT[axis](theta[idx]), rtol=0, atol=1e-16)


@pytest.mark.parametrize("axis", AXES)
def test_lists_and_integers_accepted(axis):
    R = ROT[axis]([0, 1, 2])
    assert R.shape == (3, 3, 3) and R.dtype == np.float64
    np.testing.assert_allclose(R, ref_rot(axis, [0.0, 1.0, 2.0]), atol=1e-15)


@pytest.mark.parametrize("axis", AXES)
@given(deg=st.floats(-720, 720))
def test_degrees(axis, deg):
    np.testing.assert_allclose(ROT[axis](deg, degrees=True), ROT[axis](np.radians(deg)),
                               atol=1e-15)


@pytest.mark.parametrize("axis", AXES)
def test_right_angle_in_degrees(axis):
    np.testing.assert_allclose(ROT[axis](90, degrees=True), ref_rot(axis, PI / 2), atol=1e-15)


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_angle_is_an_error(axis, bad):
    # nothing returns NaN silently
    with pytest.raises(ValueError):
        ROT[axis](bad)
    with pytest.raises(ValueError):
        ROT[axis]([0.1, bad])
