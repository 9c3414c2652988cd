"""Axis-angle: R_{k,theta} (Rodrigues) and its inverse, accurate at theta near 0 and pi."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from strategies import (AXES, PI, SET_NAMES, angles, any_rotation, assert_in_range,
                        assert_small, axis_angle_near_singular, cube_rotations, frobenius,
                        ref_axis_angle, ref_rot, rotation_batches, scipy_rotation, unit_vectors)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

E = np.eye(3)
axes = st.tuples(unit_vectors(), st.floats(0.01, 100)).map(lambda kc: kc[0] * kc[1])


def check_inverse(R):
    """matrix_to_axis_angle(R): ranges, unit axis, round trip; returns (k, theta)."""
    k, theta = rl.matrix_to_axis_angle(R)
    k, theta = np.asarray(k), np.asarray(theta)
    assert k.shape == np.shape(R)[:-1] and theta.shape == np.shape(R)[:-2]
    assert np.isfinite(k).all() and np.isfinite(theta).all(), "NaN returned"
    assert_in_range(theta, 0.0, PI, "theta")
    np.testing.assert_allclose(np.linalg.norm(k, axis=-1), 1.0, rtol=0, atol=1e-15)
    assert_small(frobenius(ref_axis_angle(k, theta), R), R)
    assert_small(frobenius(rl.axis_angle_to_matrix(k, theta), R), R)
    return k, theta


# --- forward --------------------------------------------------------------------------------

@given(k=axes, theta=angles)
def test_forward_is_rodrigues_with_normalised_axis(k, theta):
    np.testing.assert_allclose(rl.axis_angle_to_matrix(k, theta), ref_axis_angle(k, theta),
                               rtol=0, atol=2e-15)


@given(k=axes, theta=angles)
def test_axis_is_fixed_and_trace(k, theta):
    R = rl.axis_angle_to_matrix(k, theta)
    np.testing.assert_allclose(R @ k, k, rtol=1e-14, atol=1e-14 * np.linalg.norm(k))
    assert np.trace(R) == pytest.approx(1 + 2 * np.cos(theta), abs=4e-15)


@given(k=axes, theta=angles)
def test_minus_axis_minus_angle_is_the_same_rotation(k, theta):
    np.testing.assert_allclose(rl.axis_angle_to_matrix(-k, -theta),
                               rl.axis_angle_to_matrix(k, theta), rtol=0, atol=2e-15)


@pytest.mark.parametrize("i, axis", list(enumerate(AXES)))
@given(theta=angles)
def test_coordinate_axes_give_basic_rotations(i, axis, theta):
    np.testing.assert_allclose(rl.axis_angle_to_matrix(E[i], theta), ref_rot(axis, theta),
                               rtol=0, atol=1e-15)


@given(k=axes, theta=angles)
def test_forward_agrees_with_scipy_rotation_vector(k, theta):
    unit = k / np.linalg.norm(k)
    expected = scipy_rotation().from_rotvec(theta * unit).as_matrix()
    np.testing.assert_allclose(rl.axis_angle_to_matrix(k, theta), expected, atol=1e-14)


def test_forward_shapes_broadcast():
    theta = np.linspace(-3, 3, 5)
    assert rl.axis_angle_to_matrix([1.0, 2.0, 2.0], theta).shape == (5, 3, 3)
    assert rl.axis_angle_to_matrix(np.ones((5, 3)), 0.3).shape == (5, 3, 3)
    R = rl.axis_angle_to_matrix(np.ones((2, 1, 3)), np.linspace(0, 1, 4))
    assert R.shape == (2, 4, 3, 3)
    np.testing.assert_allclose(R[1, 2], ref_axis_angle([1, 1, 1], 2 / 3), atol=1e-15)
    single = rl.axis_angle_to_matrix([0, 0, 1], 0.5)
    assert isinstance(single, np.ndarray) and single.shape == (3, 3)


def test_lists_and_integers_accepted():
    R = rl.axis_angle_to_matrix([0, 0, 2], 1)
    assert R.dtype == np.float64
    np.testing.assert_allclose(R, ref_rot("z", 1.0), atol=1e-15)


@given(k=axes, deg=st.floats(-720, 720))
def test_forward_degrees(k, deg):
    np.testing.assert_allclose(rl.axis_angle_to_matrix(k, deg, degrees=True),
                               rl.axis_angle_to_matrix(k, np.radians(deg)), atol=2e-15)


@pytest.mark.parametrize("k", [[0, 0, 0], [0.0, 0.0, 0.0], np.zeros((2, 3))])
def test_zero_axis_is_a_value_error(k):
    with pytest.raises(ValueError):
        rl.axis_angle_to_matrix(k, 1.0)


def test_zero_axis_in_a_batch_is_a_value_error():
    with pytest.raises(ValueError):
        rl.axis_angle_to_matrix([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 0.5)


@pytest.mark.parametrize("k", [[1.0, 0.0], [1.0, 0.0, 0.0, 0.0], 1.0, np.ones((3, 2))])
def test_axis_of_wrong_shape_is_a_value_error(k):
    with pytest.raises(ValueError):
        rl.axis_angle_to_matrix(k, 0.5)


@pytest.mark.parametrize("k, theta", [
    ([np.nan, 0.0, 1.0], 0.5), ([np.inf, 0.0, 1.0], 0.5), ([0.0, 0.0, 1.0], np.nan),
    ([0.0, 0.0, 1.0], np.inf),
])
def test_non_finite_input_is_an_error(k, theta):
    with pytest.raises(ValueError):
        rl.axis_angle_to_matrix(k, theta)


# --- inverse --------------------------------------------------------------------------------

@given(R=any_rotation)
def test_round_trip_and_ranges(R):
    check_inverse(R)


@pytest.mark.parametrize("name", SET_NAMES)
def test_round_trip_on_every_set(sets, name):
    check_inverse(sets[name])


@given(ka=axis_angle_near_singular())
def test_theta_recovered_near_zero_and_pi(ka):
    k_true, theta_true = ka
    k, theta = check_inverse(ref_axis_angle(k_true, theta_true))
    if theta_true < 1:
        # near 0: relative accuracy, so never rounded to 0
        assert theta == pytest.approx(theta_true, rel=1e-12, abs=0)
    else:
        assert abs(theta - theta_true) <= 1e-15
    assert abs(np.dot(k, k_true)) == pytest.approx(1.0, abs=1e-12)


@given(k_true=unit_vectors(), theta_true=st.floats(1e-3, PI - 1e-3))
def test_axis_and_angle_recovered(k_true, theta_true):
    k, theta = check_inverse(ref_axis_angle(k_true, theta_true))
    assert theta == pytest.approx(theta_true, abs=1e-14)
    np.testing.assert_allclose(k, k_true, rtol=0, atol=1e-12)


@given(k_true=unit_vectors(), theta_true=st.floats(PI + 1e-3, 2 * PI - 1e-3))
def test_angle_beyond_pi_comes_back_with_the_opposite_axis(k_true, theta_true):
    k, theta = check_inverse(ref_axis_angle(k_true, theta_true))
    assert theta == pytest.approx(2 * PI - theta_true, abs=1e-14)
    np.testing.assert_allclose(k, -k_true, rtol=0, atol=1e-12)


@given(R=any_rotation)
def test_agrees_with_the_text_away_from_0_and_pi(R):
    # theta = acos((tr R - 1) / 2), k = (r32 - r23, r13 - r31, r21 - r12) / (2 sin theta)
    theta_text = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if not 0.1 < theta_text < PI - 0.1:
        return
    k_text = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    k_text /= 2 * np.sin(theta_text)
    k, theta = rl.matrix_to_axis_angle(R)
    assert theta == pytest.approx(theta_text, abs=1e-12)
    np.testing.assert_allclose(k, k_text, atol=1e-12)


@pytest.mark.parametrize("R", [E, np.eye(3, dtype=int), ref_rot("x", 0.0), "compose"])
def test_theta_zero_gives_axis_z(R):
    R = rl.compose([]) if isinstance(R, str) else R
    k, theta = rl.matrix_to_axis_angle(R)
    assert theta == 0
    np.testing.assert_array_equal(k, [0.0, 0.0, 1.0])


def test_theta_zero_in_a_batch():
    k, theta = rl.matrix_to_axis_angle(np.stack([ref_rot("x", 0.5), E, E]))
    np.testing.assert_array_equal(k[1:], [[0.0, 0.0, 1.0]] * 2)
    np.testing.assert_array_equal(theta[1:], [0.0, 0.0])
    np.testing.assert_allclose(k[0], [1.0, 0.0, 0.0], atol=1e-15)


def test_half_turns_of_the_cube():
    for R in cube_rotations():
        check_inverse(R)
    k, theta = rl.matrix_to_axis_angle(np.diag([1.0, -1.0, -1.0]))
    assert theta == pytest.approx(PI, abs=1e-15)
    np.testing.assert_allclose(np.abs(k), [1.0, 0.0, 0.0], atol=1e-15)


def test_single_matrix_gives_axis_and_scalar_angle():
    k, theta = rl.matrix_to_axis_angle(ref_rot("y", 0.5))
    assert isinstance(k, np.ndarray) and k.shape == (3,) and k.dtype == np.float64
    assert np.shape(theta) == () and float(theta) == pytest.approx(0.5, abs=1e-15)


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)])
@settings(max_examples=10)
@given(data=st.data())
def test_batch_equals_one_by_one(shape, data):
    batch = data.draw(rotation_batches(shape))
    k, theta = rl.matrix_to_axis_angle(batch)
    k_flat, theta_flat = rl.matrix_to_axis_angle(batch.reshape(-1, 3, 3))
    for i, idx in enumerate(np.ndindex(shape)):
        k1, theta1 = rl.matrix_to_axis_angle(batch[idx])
        # at a half turn to rounding, k and -k are the same rotation
        sign = 1.0 if PI - theta1 > 1e-14 else np.sign(np.dot(k[idx], k1))
        np.testing.assert_allclose([theta[idx], theta_flat[i]], theta1, rtol=0, atol=1e-15)
        np.testing.assert_allclose(sign * k[idx], k1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.abs(np.dot(k_flat[i], k1)), 1.0, rtol=0, atol=1e-12)


@given(R=any_rotation)
def test_inverse_degrees(R):
    k_deg, theta_deg = rl.matrix_to_axis_angle(R, degrees=True)
    k, theta = rl.matrix_to_axis_angle(R)
    np.testing.assert_array_equal(k_deg, k)
    assert theta_deg == pytest.approx(np.degrees(theta), abs=1e-12)


@pytest.mark.parametrize("name", SET_NAMES)
def test_noisy_input_within_tol_as_accurate_as_its_noise(sets, name):
    R = sets[name][:500]
    noise = np.random.default_rng(8).normal(scale=3e-12, size=R.shape)
    M = R + noise
    err = frobenius(rl.axis_angle_to_matrix(*rl.matrix_to_axis_angle(M)), M)
    bound = 20 * np.linalg.norm(noise, axis=(-2, -1)) + 1e-14
    assert np.all(err <= bound), f"error {np.max(err / bound):.3g} x the noise bound"


@pytest.mark.parametrize("theta", [1e-150, 1e-158, 1e-200, 1e-300, 1e-310, 5e-324])
@pytest.mark.parametrize("axis", [(1.0, 2.0, -3.0), (1e-160, 0.0, 1e-160), (3e200, -1e200, 2e200)])
def test_tiny_angles_keep_a_unit_axis(theta, axis):
    # squares of such numbers are subnormal or zero: a naive norm loses the axis' digits
    R = rl.axis_angle_to_matrix(axis, theta)
    k, t = rl.matrix_to_axis_angle(R)
    kb, tb = rl.matrix_to_axis_angle(np.stack([R, R]))
    for kk in (k, kb[0]):
        assert abs(np.linalg.norm(kk) - 1.0) <= 4e-16
    assert frobenius(rl.axis_angle_to_matrix(k, t), R) <= 1e-14
    assert 0.0 <= t <= 2 * theta and tb[0] == t


def test_huge_axes_in_a_batch_raise_no_overflow_warning():
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        R = rl.axis_angle_to_matrix([[1e300, 0.0, 0.0], [0.0, 3e200, 3e200]], 0.5)
    np.testing.assert_allclose(R[0], rl.rotx(0.5), rtol=0, atol=1e-15)
