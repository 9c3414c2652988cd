"""Quaternions, rotation vectors and slerp: accurate everywhere, theta near 0 and pi included."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from strategies import (PI, SET_NAMES, assert_small, frobenius, quaternion_rotations,
                        ref_axis_angle, rotation_vectors, ref_quaternion, sample_sets, scipy_rotation, skew,
                        unit_vectors)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")
SETS = sample_sets()
quaternions = st.lists(st.floats(-1e3, 1e3), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 1e-6)


def check_quaternion(R):
    q = rl.matrix_to_quaternion(R)
    assert q.shape == np.shape(R)[:-2] + (4,)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=4.5e-16)  # 2 ulp
    assert np.all(q[..., 0] >= 0), "w < 0"
    assert_small(frobenius(ref_quaternion(q), R), R)
    assert_small(frobenius(rl.quaternion_to_matrix(q), R), R)
    return q


@pytest.mark.parametrize("name", SET_NAMES)
def test_matrix_to_quaternion_round_trip_on_every_set(name):
    check_quaternion(SETS[name])


@pytest.mark.parametrize("name", SET_NAMES)
def test_rotvec_round_trip_on_every_set(name):
    R = SETS[name]
    w = rl.matrix_to_rotvec(R)
    theta = np.linalg.norm(w, axis=-1)
    assert np.all(theta <= PI + 1e-15)
    assert_small(frobenius(rl.rotvec_to_matrix(w), R), R)


@given(R=quaternion_rotations())
def test_single_matrix_agrees_with_the_batch(R):
    q = check_quaternion(R)
    np.testing.assert_array_equal(q, rl.matrix_to_quaternion(R[None])[0])
    np.testing.assert_allclose(rl.matrix_to_rotvec(R), rl.matrix_to_rotvec(R[None])[0],
                               rtol=5e-16, atol=0)   # math vs numpy atan2 and hypot: 2 ulp


@given(q=quaternions)
def test_q_and_minus_q_are_one_rotation_and_non_unit_q_is_normalised(q):
    q = np.array(q)
    expected = ref_quaternion(q)
    np.testing.assert_allclose(rl.quaternion_to_matrix(q), expected, atol=2e-15)
    np.testing.assert_allclose(rl.quaternion_to_matrix(-q), expected, atol=2e-15)
    np.testing.assert_allclose(rl.quaternion_to_matrix(q[None] * [[1], [-3]]),
                               [expected, expected], atol=2e-15)


@given(k=unit_vectors(), theta=st.floats(0, PI))
def test_quaternion_of_r_k_theta_is_cos_half_k_sin_half(k, theta):
    q = rl.matrix_to_quaternion(rl.axis_angle_to_matrix(k, theta))
    half = np.concatenate([[np.cos(theta / 2)], np.asarray(k) * np.sin(theta / 2)])
    assert np.allclose(q, half, atol=1e-12) or np.allclose(q, -half, atol=1e-12)


@given(p=quaternion_rotations(), q=quaternion_rotations())
def test_hamilton_product_composes_like_matrices(p, q):
    qp, qq = rl.matrix_to_quaternion(p), rl.matrix_to_quaternion(q)
    np.testing.assert_allclose(rl.quaternion_to_matrix(rl.quaternion_multiply(qp, qq)),
                               p @ q, atol=3e-15)
    batch = rl.quaternion_multiply(np.stack([qp, qq]), qq)      # broadcasting (2, 4) x (4,)
    np.testing.assert_allclose(rl.quaternion_to_matrix(batch), [p @ q, q @ q], atol=3e-15)


def test_half_turns_have_w_zero_and_a_canonical_sign():
    for i in range(3):                     # exact half turns about x, y, z: diag(+-1)
        q = rl.matrix_to_quaternion(np.diag([1.0 if j == i else -1.0 for j in range(3)]))
        assert q[0] == 0 and q[i + 1] == 1.0, q
    q = rl.matrix_to_quaternion(ref_axis_angle([1.0, -2.0, 0.5], PI))
    assert abs(q[0]) < 1e-16 and q[1] > 0


@pytest.mark.parametrize("theta", [0.0, 1e-300, 1e-160, 1e-12, 1e-8, PI - 1e-12, PI])
def test_rotvec_near_zero_and_pi(theta):
    k = np.array([0.36, -0.48, 0.8])
    w = theta * k
    R = ref_axis_angle(k, theta)
    np.testing.assert_allclose(rl.rotvec_to_matrix(w), R, rtol=0, atol=1e-15)
    back = rl.matrix_to_rotvec(R)
    scale = 2.0 ** 1000 if theta < 1e-150 else 1.0             # no subnormal squares
    norm = np.linalg.norm(back * scale) / scale
    assert abs(norm - theta) <= 4.5e-16 * theta
    assert frobenius(rl.rotvec_to_matrix(back), R) <= 1e-15


def test_rotvec_is_the_matrix_exponential():
    from scipy.linalg import expm
    rng = np.random.default_rng(5)
    for w in rng.normal(size=(20, 3)) * 2:
        np.testing.assert_allclose(rl.rotvec_to_matrix(w), expm(skew(w)), atol=2e-14)
    np.testing.assert_array_equal(rl.skew([1.0, 2.0, 3.0]), skew([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(rl.skew(np.ones((2, 5, 3))), skew(np.ones((2, 5, 3))))


def test_against_scipy_scalar_last():
    Rotation = scipy_rotation()
    R = SETS["uniform"]
    q = rl.matrix_to_quaternion(R)
    xyzw = Rotation.from_matrix(R).as_quat(canonical=True)
    np.testing.assert_allclose(q, xyzw[:, [3, 0, 1, 2]], atol=1e-15)
    np.testing.assert_allclose(rl.matrix_to_rotvec(R), Rotation.from_matrix(R).as_rotvec(),
                               atol=5e-15)


def test_slerp_matches_scipy_and_takes_the_shorter_arc():
    Rotation = scipy_rotation()
    from scipy.spatial.transform import Slerp
    R = SETS["uniform"][:2]
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(rl.slerp(R[0], R[1], t),
                               Slerp([0, 1], Rotation.from_matrix(R))(t).as_matrix(), atol=1e-14)
    half = rl.slerp(np.eye(3), rl.rotz(3.0), 0.5)
    np.testing.assert_allclose(half, rl.rotz(1.5), atol=1e-15)
    batch = rl.slerp(SETS["uniform"][:5], SETS["notebook"][:5], 0.3)
    for i in range(5):
        np.testing.assert_allclose(batch[i], rl.slerp(SETS["uniform"][i], SETS["notebook"][i], 0.3),
                                   atol=1e-15)
    np.testing.assert_array_equal(rl.slerp(R[0], R[1], 0.0), R[0])


@pytest.mark.parametrize("call, message", [
    (lambda: rl.quaternion_to_matrix([0, 0, 0, 0]), "must be non-zero"),
    (lambda: rl.quaternion_to_matrix(np.zeros((2, 3, 4))), r"non-zero at index \(0, 0\)"),
    (lambda: rl.quaternion_to_matrix([1, 0, np.nan, 0]), "non-finite"),
    (lambda: rl.quaternion_to_matrix([1, 0, 0]), r"shape \(4,\) or \(\.\.\., 4\)"),
    (lambda: rl.quaternion_to_matrix([1j, 0, 0, 1]), "complex"),
    (lambda: rl.quaternion_multiply(np.ones((2, 4)), np.ones((3, 4))), "do not broadcast"),
    (lambda: rl.rotvec_to_matrix([np.inf, 0, 0]), "non-finite"),
    (lambda: rl.skew([1, 2]), r"shape \(3,\)"),
    (lambda: rl.slerp(np.eye(3), np.eye(3), 1.5), r"t must be in \[0, 1\], got 1.5"),
    (lambda: rl.slerp(np.eye(3), np.eye(3), np.nan), r"t must be in \[0, 1\]"),
    (lambda: rl.slerp(2 * np.eye(3), np.eye(3), 0.5), "not a rotation matrix"),
    (lambda: rl.matrix_to_quaternion(np.diag([1.0, 1.0, -1.0])), "reflection"),
])
def test_bad_input_is_a_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_symbolic_twins_agree_with_the_numbers():
    import sympy as sp
    from rotlib import symbolic as rs
    rng = np.random.default_rng(11)
    for q, p, w in zip(rng.normal(size=(5, 4)), rng.normal(size=(5, 4)), rng.normal(size=(5, 3))):
        as_float = lambda M: np.array(sp.N(M), dtype=float)
        np.testing.assert_allclose(as_float(rs.quaternion_to_matrix(q)),
                                   rl.quaternion_to_matrix(q), atol=1e-14)
        np.testing.assert_allclose(as_float(rs.quaternion_multiply(p, q)).ravel(),
                                   rl.quaternion_multiply(p, q), atol=1e-14)
        np.testing.assert_allclose(as_float(rs.rotvec_to_matrix(w)), rl.rotvec_to_matrix(w),
                                   atol=1e-14)
        np.testing.assert_allclose(as_float(rs.skew(w)), rl.skew(w), atol=0)
    assert rs.rotvec_to_matrix([0, 0, 0]) == sp.eye(3)
    with pytest.raises(ValueError, match="non-zero"):
        rs.quaternion_to_matrix([0, 0, 0, 0])


@settings(max_examples=200)
@given(w=st.lists(rotation_vectors(), min_size=1, max_size=8))
def test_rotation_vectors_of_any_finite_size(w):
    """A batch of rotation vectors up to 1e300 (mixed with small ones): each row is the single
    call's matrix, a rotation, and fixes its axis. Before, the batch squared θ: beyond 1e154
    the w w^T term vanished and the row was no rotation."""
    w = np.array(w + [[0.0, 0.1, 0.0]])
    got = rl.rotvec_to_matrix(w)
    assert rl.is_rotation(got, tol=1e-14).all()
    for R, v in zip(got, w):
        np.testing.assert_array_equal(R, rl.rotvec_to_matrix(v))
        if not v.any():
            continue
        k = v / np.abs(v).max()
        k /= np.linalg.norm(k)
        np.testing.assert_allclose(R @ k, k, rtol=0, atol=1e-15)
