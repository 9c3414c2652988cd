"""compose: sequences of basic rotations about the current or the fixed frame.

A "current" step post-multiplies, a "fixed" step pre-multiplies, starting from I.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rotlib as rl
from strategies import AXES, PI, angles, ref_product, ref_rot, ref_rpy

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

FRAMES = ("current", "fixed")
steps_lists = st.lists(st.tuples(st.sampled_from(AXES), angles, st.sampled_from(FRAMES)),
                       max_size=7)


def reference_compose(steps):
    """The composition law of the text, by hand: post-multiply current, pre-multiply fixed."""
    R = np.eye(3)
    for axis, angle, frame in steps:
        R = R @ ref_rot(axis, angle) if frame == "current" else ref_rot(axis, angle) @ R
    return R


@given(steps=steps_lists)
def test_composition_law(steps):
    np.testing.assert_allclose(rl.compose(steps), reference_compose(steps), atol=1e-14)


@given(steps=steps_lists, axis=st.sampled_from(AXES), angle=angles)
def test_one_more_step(steps, axis, angle):
    before = rl.compose(steps)
    after_current = rl.compose(steps + [(axis, angle, "current")])
    after_fixed = rl.compose(steps + [(axis, angle, "fixed")])
    np.testing.assert_allclose(after_current, before @ ref_rot(axis, angle), atol=1e-14)
    np.testing.assert_allclose(after_fixed, ref_rot(axis, angle) @ before, atol=1e-14)


def test_empty_sequence_is_the_identity():
    R = rl.compose([])
    assert isinstance(R, np.ndarray) and R.dtype == np.float64
    np.testing.assert_array_equal(R, np.eye(3))


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("axis", AXES)
def test_single_step_is_the_basic_rotation(axis, frame):
    np.testing.assert_allclose(rl.compose([(axis, 0.7, frame)]), ref_rot(axis, 0.7), atol=1e-16)


def test_text_five_step_example():
    # current x by theta, current z by phi, fixed z by alpha, current y by beta, fixed x by
    # delta: R = R_{x,delta} R_{z,alpha} R_{x,theta} R_{z,phi} R_{y,beta}
    theta, phi, alpha, beta, delta = 0.3, -1.2, 2.0, 0.9, -0.4
    steps = [("x", theta, "current"), ("z", phi, "current"), ("z", alpha, "fixed"),
             ("y", beta, "current"), ("x", delta, "fixed")]
    expected = ref_product(ref_rot("x", delta), ref_rot("z", alpha), ref_rot("x", theta),
                           ref_rot("z", phi), ref_rot("y", beta))
    np.testing.assert_allclose(rl.compose(steps), expected, atol=1e-15)


def test_text_fixed_frame_example():
    # the text: about y0 by phi, then about the fixed z0 by theta is R = R_{z,theta} R_{y,phi}
    R = rl.compose([("y", 0.5, "current"), ("z", 1.3, "fixed")])
    np.testing.assert_allclose(R, ref_rot("z", 1.3) @ ref_rot("y", 0.5), atol=1e-15)
    assert not np.allclose(R, ref_rot("y", 0.5) @ ref_rot("z", 1.3))


@given(phi=angles, theta=angles, psi=angles)
def test_fixed_xyz_is_current_zyx_is_rpy(phi, theta, psi):
    fixed = rl.compose([("x", psi, "fixed"), ("y", theta, "fixed"), ("z", phi, "fixed")])
    current = rl.compose([("z", phi, "current"), ("y", theta, "current"),
                          ("x", psi, "current")])
    np.testing.assert_allclose(fixed, current, rtol=0, atol=2e-15)
    np.testing.assert_allclose(fixed, rl.rpy_to_matrix(phi, theta, psi), rtol=0, atol=2e-15)
    np.testing.assert_allclose(fixed, ref_rpy(phi, theta, psi), rtol=0, atol=2e-15)


def test_steps_may_be_any_iterable():
    steps = [("x", 0.3, "current"), ("y", 0.2, "fixed")]
    np.testing.assert_array_equal(rl.compose(iter(steps)), rl.compose(steps))
    np.testing.assert_array_equal(rl.compose(tuple(steps)), rl.compose(steps))


@given(steps=steps_lists)
def test_degrees(steps):
    in_degrees = [(a, np.degrees(t), f) for a, t, f in steps]
    np.testing.assert_allclose(rl.compose(in_degrees, degrees=True), rl.compose(steps),
                               rtol=0, atol=1e-14)


def test_right_angles_in_degrees():
    R = rl.compose([("z", 90, "current"), ("x", 90, "current")], degrees=True)
    np.testing.assert_allclose(R, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)


def test_integer_angles_accepted():
    R = rl.compose([("x", 1, "current"), ("z", 2, "fixed")])
    assert R.dtype == np.float64
    np.testing.assert_allclose(R, ref_rot("z", 2.0) @ ref_rot("x", 1.0), atol=1e-15)


def test_batched_angles_broadcast():
    # angles of shape S give matrices of shape S + (3, 3)
    a = np.linspace(-PI, PI, 5)
    R = rl.compose([("x", a, "current"), ("z", 0.4, "fixed"), ("y", a[:, None], "current")])
    assert R.shape == (5, 5, 3, 3)
    np.testing.assert_allclose(
        R[1, 3], ref_rot("z", 0.4) @ ref_rot("x", a[3]) @ ref_rot("y", a[1]), atol=1e-15)


@pytest.mark.parametrize("axis, named", [("w", "w"), ("xy", "xy"), ("", None), (1, None)])
def test_unknown_axis_is_a_value_error(axis, named):
    with pytest.raises(ValueError) as info:
        rl.compose([("x", 0.2, "current"), (axis, 0.1, "fixed")])
    if named:
        assert named in str(info.value)


@pytest.mark.parametrize("frame", ["moving", "body", "", None, "Current "])
def test_unknown_frame_is_a_value_error(frame):
    with pytest.raises(ValueError):
        rl.compose([("x", 0.2, frame)])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_angle_is_an_error(bad):
    with pytest.raises(ValueError):
        rl.compose([("x", 0.2, "current"), ("y", bad, "fixed")])
