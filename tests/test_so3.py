"""SO(3): is_rotation, nearest_rotation, NotARotationError and the checks on matrix inputs.

Every function that takes a rotation matrix (the three inverse maps) checks shape, finiteness,
orthonormality and det = +1, and says which property failed and by how much.
"""

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rotlib as rl
from strategies import (any_rotation, cube_rotations, frobenius, ref_rot, rotation_batches,
                        svd_nearest, well_conditioned)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

INVERSES = {
    "zyz": rl.matrix_to_zyz,
    "rpy": rl.matrix_to_rpy,
    "axis-angle": rl.matrix_to_axis_angle,
}
E = np.eye(3)
R0 = ref_rot("x", 0.3) @ ref_rot("z", 1.1)


def numbers_in(message):
    """Every decimal number written in a message, as floats."""
    return [float(x) for x in re.findall(r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?", message)]


def assert_names_size(message, size):
    """The message states `size` (to two significant digits, in any format)."""
    assert any(abs(x - size) <= 0.06 * abs(size) + 1e-300 for x in numbers_in(message)), (
        f"message {message!r} does not state the size {size:.3g}")


# --- NotARotationError ----------------------------------------------------------------------

def test_not_a_rotation_error_is_a_value_error():
    assert issubclass(rl.NotARotationError, ValueError)
    assert rl.NotARotationError is not ValueError


# --- is_rotation ----------------------------------------------------------------------------

@given(R=any_rotation)
def test_is_rotation_accepts_every_set(R):
    assert rl.is_rotation(R)


def test_is_rotation_accepts_exact_cube_rotations():
    assert all(rl.is_rotation(R) for R in cube_rotations())


@pytest.mark.parametrize("name, M", [
    ("reflection", np.diag([1.0, 1.0, -1.0])),
    ("reflected rotation", -R0),
    ("scaled", 1.1 * R0),
    ("sheared", R0 + 0.2 * np.outer(E[0], E[1])),
    ("zero", np.zeros((3, 3))),
    ("nan", np.where(E == 1, np.nan, 0.0)),
    ("one nan entry", np.where(np.eye(3, k=1) == 1, np.nan, R0)),
    ("inf", np.full((3, 3), np.inf)),
    ("-inf entry", np.where(np.eye(3, k=-1) == 1, -np.inf, E)),
])
def test_is_rotation_says_false_never_raises(name, M):
    result = rl.is_rotation(M)
    assert isinstance(result, (bool, np.bool_))
    assert not result


def test_is_rotation_tolerance():
    noisy = R0 + 1e-6 * np.outer(E[0], E[2])
    assert rl.is_rotation(noisy, tol=1e-5)
    assert not rl.is_rotation(noisy, tol=1e-7)
    assert rl.is_rotation(R0 + 1e-11)          # default tol 1e-9
    assert not rl.is_rotation(R0 + 1e-7)


def test_is_rotation_batch():
    batch = np.stack([E, 2 * E, -E, R0, np.full((3, 3), np.nan)]).reshape(5, 3, 3)
    result = rl.is_rotation(batch)
    assert result.shape == (5,) and result.dtype == bool
    assert result.tolist() == [True, False, False, True, False]
    assert rl.is_rotation(batch.reshape(5, 1, 3, 3)).shape == (5, 1)


def test_is_rotation_accepts_lists_and_integers():
    assert rl.is_rotation([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    assert not rl.is_rotation(np.diag([1, 1, -1]))


# --- nearest_rotation -----------------------------------------------------------------------

@given(R=any_rotation)
def test_nearest_rotation_of_a_rotation_is_itself(R):
    assert frobenius(rl.nearest_rotation(R), R) <= 1e-14


@given(R=any_rotation, noise=st.lists(st.floats(-0.1, 0.1), min_size=9, max_size=9))
def test_nearest_rotation_is_a_rotation_and_nearest(R, noise):
    M = R + np.reshape(noise, (3, 3))
    Q = rl.nearest_rotation(M)
    assert rl.is_rotation(Q, tol=1e-12)
    # no worse than the rotation the noise was added to (optimality, not a tautology)
    assert frobenius(M, Q) <= frobenius(M, R) + 1e-14


def test_nearest_rotation_fixes_the_determinant():
    # diag(3, 2, -1): the nearest rotation flips the smallest singular direction
    np.testing.assert_allclose(rl.nearest_rotation(np.diag([3.0, 2.0, -1.0])), E, atol=1e-15)
    np.testing.assert_allclose(rl.nearest_rotation(2.5 * R0), R0, atol=1e-15)


@given(batch=rotation_batches((2, 3)))
def test_nearest_rotation_batch(batch):
    M = 1.5 * batch
    Q = rl.nearest_rotation(M)
    assert Q.shape == (2, 3, 3, 3)
    assert frobenius(Q, batch).max() <= 1e-14


@pytest.mark.parametrize("M", [np.full((3, 3), np.nan), np.where(E == 1, np.inf, 0.0),
                               np.ones((2, 2)), np.ones(3)])
def test_nearest_rotation_rejects_what_has_no_nearest_rotation(M):
    # nothing returns NaN silently; a wrong shape is an error
    with pytest.raises(ValueError):
        rl.nearest_rotation(M)


# --- checks on matrix inputs ----------------------------------------------------------------

@pytest.fixture(params=list(INVERSES), ids=list(INVERSES))
def inverse(request):
    return INVERSES[request.param]


@pytest.mark.parametrize("shape", [(3,), (2, 2), (3, 4), (4, 3), (9,), (5, 3), (3, 3, 2), ()])
def test_wrong_shape(inverse, shape):
    with pytest.raises(rl.NotARotationError, match="(?i)shape"):
        inverse(np.ones(shape))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(inverse, bad):
    M = R0.copy()
    M[1, 2] = bad
    with pytest.raises(rl.NotARotationError, match="(?i)finite|nan|inf"):
        inverse(M)
    batch = np.stack([E, M, E])
    with pytest.raises(rl.NotARotationError, match="(?i)finite|nan|inf"):
        inverse(batch)


@pytest.mark.parametrize("M", [
    R0 + 0.2 * np.outer(E[0], E[1]),
    1.1 * E,
    R0 + 1e-6,
    np.array([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
], ids=["sheared", "scaled", "noisy", "text-like"])
def test_non_orthonormal_names_property_and_size(inverse, M):
    size = np.abs(M.T @ M - E).max()
    with pytest.raises(rl.NotARotationError, match="(?i)orthonormal") as info:
        inverse(M)
    assert_names_size(str(info.value), size)


def test_example_message_from_the_contract(inverse):
    # max |R^T R - I| = 0.21 exactly as in docs/rotlib.md's example message
    M = np.array([[1.0, 0.0, 0.0], [0.0, np.sqrt(1.21), 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(rl.NotARotationError, match="(?i)orthonormal") as info:
        inverse(M)
    assert "0.21" in str(info.value)


@pytest.mark.parametrize("M", [np.diag([1.0, 1.0, -1.0]), -R0, -E, R0 @ np.diag([-1, 1, 1])])
def test_reflection_names_determinant(inverse, M):
    with pytest.raises(rl.NotARotationError, match="(?i)det") as info:
        inverse(M)
    assert_names_size(str(info.value), -1.0)


def test_one_bad_matrix_in_a_batch(inverse):
    batch = np.stack([E, R0, np.diag([1.0, -1.0, 1.0]), E])
    with pytest.raises(rl.NotARotationError):
        inverse(batch)


def as_arrays(result):
    """The parts of an inverse map's result ((k, theta) or one array) as arrays."""
    return [np.asarray(part) for part in (result if isinstance(result, tuple) else (result,))]


def test_lists_and_integer_arrays_accepted(inverse):
    quarter = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]          # R_{z, pi/2}, exact
    expected = as_arrays(inverse(np.array(quarter, dtype=float)))
    for given_as in (quarter, np.array(quarter, dtype=np.int64)):
        for got, want in zip(as_arrays(inverse(given_as)), expected):
            np.testing.assert_array_equal(got, want)
    batch = as_arrays(inverse(np.array([quarter, quarter], dtype=np.int32)))
    assert batch[0].shape[0] == 2


def test_noise_within_tol_is_accepted(inverse):
    # accepted within tol and answered as accurately as the noise allows; refused beyond it
    for got, want in zip(as_arrays(inverse(R0 + 1e-11)), as_arrays(inverse(R0))):
        np.testing.assert_allclose(got, want, atol=1e-9)
    with pytest.raises(rl.NotARotationError, match="orthonormal"):
        inverse(R0 + 1e-6)


@pytest.mark.parametrize("M", [1e200 * np.eye(3), np.stack([np.eye(3), 1e200 * np.eye(3)])])
def test_huge_finite_entries_are_reported_as_not_orthonormal(M):
    # the squares overflow: the message must still name the right property, with no warning
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(rl.NotARotationError, match=r"not orthonormal \(R\^T R overflows"):
            rl.matrix_to_zyz(M)
        assert not np.reshape(rl.is_rotation(M), -1)[-1]   # the huge one


# --- nearest_rotation without an SVD: the same answer as the SVD -----------------------------

@pytest.mark.parametrize("signs, noise", [((1, 1, 1), 0.0), ((1, 1, -1), 0.0),
                                          ((1, 1, 1), 1e-2), ((1, 1, -1), 1e-2)],
                         ids=["det>0", "det<0", "noisy det>0", "noisy det<0"])
def test_nearest_rotation_equals_the_svd_answer(signs, noise):
    # numpy's SVD answer is itself off by up to ~5e-14 here (its U and V are less accurate
    # than U V^T): the 40-digit SVD is the judge, numpy's is a sanity check
    M = well_conditioned(np.random.default_rng(5), 20000, signs, noise)
    Q = rl.nearest_rotation(M)
    assert frobenius(Q, svd_nearest(M)).max() <= 1e-13
    assert rl.is_rotation(Q, tol=1e-14).all()
    exact = np.array([mp_svd_nearest(m) for m in M[:150]])
    assert frobenius(Q[:150], exact).max() <= 5e-15           # numpy: up to 5e-14


def mp_svd_nearest(M):
    """The special-orthogonal Procrustes answer from a 40-digit SVD (mpmath)."""
    import mpmath
    with mpmath.workdps(40):
        U, _, V = mpmath.svd_r(mpmath.matrix(M.tolist()))
        d = mpmath.sign(mpmath.det(U * V))
        return np.array((U * mpmath.diag([1, 1, d]) * V).tolist(), dtype=float)


def test_nearest_rotation_of_noisy_rotations_equals_the_svd_answer():
    rng = np.random.default_rng(6)
    R = ref_rot("x", rng.uniform(-3, 3, 20000)) @ ref_rot("z", rng.uniform(-3, 3, 20000))
    for noise in (1e-12, 1e-6, 1e-3):
        M = R + noise * rng.normal(size=R.shape)
        assert frobenius(rl.nearest_rotation(M), svd_nearest(M)).max() <= 1e-14


@pytest.mark.parametrize("M", [np.zeros((3, 3)), np.ones((3, 3)), np.diag([1.0, 0.0, 0.0]),
                               -np.eye(3), np.diag([2.0, 1.0, -1.0]),
                               np.diag([1.0, 1.0, 1e-300]), 1e300 * R0, 1e-300 * R0,
                               np.diag([1.0, 1.0, -1.0]) @ R0])
def test_nearest_rotation_of_degenerate_and_extreme_matrices(M):
    # a double top eigenvalue (not a unique answer) goes to the SVD; scale is irrelevant
    Q = rl.nearest_rotation(M)
    assert rl.is_rotation(Q, tol=1e-14)
    assert np.sum(Q * M) >= np.sum(svd_nearest(M) * M) - 1e-14 * max(1.0, np.abs(M).max())


def test_nearest_rotation_batch_mixes_easy_and_degenerate():
    batch = np.stack([2 * R0, np.zeros((3, 3)), -np.eye(3), R0 + 1e-3])
    Q = rl.nearest_rotation(batch)
    np.testing.assert_allclose(Q[0], R0, atol=1e-15)
    assert rl.is_rotation(Q, tol=1e-14).all()
    assert frobenius(Q[3], svd_nearest(batch[3])) <= 1e-14


def test_the_message_tells_the_excess_apart_from_the_tolerance():
    # two digits would read "1e-09; tolerance is 1e-09"
    with pytest.raises(rl.NotARotationError, match=r"= 1\.0000001e-09\); tolerance is 1e-09"):
        rl.matrix_to_quaternion(np.diag([1 + 5.000001e-10, 1.0, 1.0]))


@pytest.mark.parametrize("scale", [1e200, 1e300])
@pytest.mark.parametrize("inverse", [rl.matrix_to_quaternion, rl.matrix_to_zyz, rl.matrix_to_rpy,
                                     rl.matrix_to_axis_angle, rl.matrix_to_rotvec])
def test_huge_finite_entries_are_refused_single_and_in_a_batch(inverse, scale):
    """rotz(0.3) * 1e300: R^T R overflows to inf - inf = NaN. A batch used to let it through
    (its check named the worst finite sample, and a NaN is none): a zero quaternion."""
    import warnings
    R = rl.rotz(0.3) * scale
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(rl.NotARotationError, match="overflows: entries far from unit size"):
            inverse(R)
        with pytest.raises(rl.NotARotationError, match=r"at index \(1,\).*overflows"):
            inverse(np.stack([rl.rotx(0.1), R]))
