"""The shared batch machinery: the Rodrigues kernel of rotlib._rodrigues (axis-angle, rotation
vectors, quaternions), batches beside other threads, and the compiled loops' buffer checks."""
import math
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from rotlib import _compiled
from strategies import ref_axis_angle, unit_vectors

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

wide_angles = st.floats(-200 * math.pi, 200 * math.pi)


def one_by_one(f, *args):
    return np.array([f(*a) for a in zip(*args)])


@settings(max_examples=60)
@given(k=st.lists(unit_vectors(), min_size=1, max_size=40),
       theta=st.lists(wide_angles, min_size=40, max_size=40))
def test_axis_angle_batch_matches_the_single_path_beyond_pi(k, theta):
    """Angles of many turns are reduced to [-π, π] before tan(θ/2); the result is the
    single (math.sin/cos) path's to ~1e-14, and the reference Rodrigues matrix's."""
    k = np.array(k * (40 // len(k) + 1))[:40]
    theta = np.array(theta)
    batch = rl.axis_angle_to_matrix(k, theta)
    single = one_by_one(rl.axis_angle_to_matrix, list(k), theta.tolist())
    np.testing.assert_allclose(batch, single, rtol=0, atol=1e-15)
    np.testing.assert_allclose(batch, ref_axis_angle(k, theta), rtol=0, atol=1e-15)


@settings(max_examples=40)
@given(theta=st.floats(-2.0**20 * 2 * math.pi, 2.0**20 * 2 * math.pi))
def test_many_turns_come_off_exactly(theta):
    """Up to 2^20 turns, the reduction to [-π, π] (a three-part Cody-Waite split of 2π)
    keeps the batch within an ulp or two of the rotation by the float θ (a 100-bit sin and
    cos of it); a plain θ - 2π j was off by j ulp(2π), 1e-13 at a million turns."""
    import mpmath
    mpmath.mp.prec = 100
    R = rl.axis_angle_to_matrix(np.array([[0.0, 0.0, 1.0]] * 2), np.array([theta, 0.1]))[0]
    c, s = float(mpmath.cos(theta)), float(mpmath.sin(theta))
    np.testing.assert_allclose(R, [[c, -s, 0], [s, c, 0], [0, 0, 1]], rtol=0, atol=4.5e-16)


def test_angles_of_a_million_turns_use_sin_and_cos():
    theta = np.array([0.3, 2e7 * math.pi + 0.3, -1e300])
    k = np.array([[0.0, 0.0, 1.0]] * 3)
    got = rl.axis_angle_to_matrix(k, theta)
    for R, t in zip(got, theta):
        np.testing.assert_allclose(R, rl.rotz(float(t)), rtol=0, atol=1e-15)


@pytest.mark.parametrize("theta", [math.pi, -math.pi, math.nextafter(math.pi, 0), 1e-300, 0.0,
                                   5e-9, math.pi / 2])
def test_half_angle_tangent_at_the_edges(theta):
    """tan(θ/2) is 1.6e16 at θ = π in floats: s_θ and v_θ stay right (no 0/0, no inf)."""
    k = np.array([[0.6, 0.0, 0.8]] * 2)
    got = rl.axis_angle_to_matrix(k, np.array([theta, -theta]))
    for R, t in zip(got, (theta, -theta)):
        np.testing.assert_allclose(R, ref_axis_angle(k[0], t), rtol=0, atol=4e-16)
        assert np.isfinite(R).all()


@settings(max_examples=60)
@given(w=st.lists(st.tuples(*[st.floats(-30, 30)] * 3), min_size=1, max_size=30))
def test_rotvec_batch_matches_the_single_path(w):
    w = np.array(w)
    np.testing.assert_allclose(rl.rotvec_to_matrix(w), one_by_one(rl.rotvec_to_matrix, list(w)),
                               rtol=0, atol=3e-14)


@settings(max_examples=60)
@given(q=st.lists(st.tuples(*[st.floats(-1e3, 1e3)] * 4).filter(
    lambda q: sum(c * c for c in q) > 1e-6), min_size=1, max_size=30))
def test_quaternion_batch_matches_the_single_path(q):
    q = np.array(q)
    np.testing.assert_allclose(rl.quaternion_to_matrix(q),
                               one_by_one(rl.quaternion_to_matrix, list(q)), rtol=0, atol=2e-15)


def test_zero_rotation_vectors_in_a_batch_are_the_identity():
    w = np.array([[0.0, 0.0, 0.0], [1e-200, 0.0, 0.0], [0.0, 0.3, 0.0]])
    got = rl.rotvec_to_matrix(w)
    np.testing.assert_array_equal(got[0], np.eye(3))
    np.testing.assert_allclose(got[1], np.eye(3), rtol=0, atol=1e-199)
    np.testing.assert_allclose(got[2], rl.roty(0.3), rtol=0, atol=1.2e-16)   # an ulp


def test_threads_computing_batches_at_once_get_their_own_answers():
    rng = np.random.default_rng(5)
    jobs = [(rng.normal(size=(3000, 3)), rng.uniform(-9, 9, 3000)) for _ in range(4)]
    expected = [rl.axis_angle_to_matrix(k, t) for k, t in jobs]
    got = [None] * len(jobs)

    def work(i):
        for _ in range(20):
            got[i] = rl.axis_angle_to_matrix(*jobs[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for g, e in zip(got, expected):
        np.testing.assert_array_equal(g, e)


def test_no_interpreter_setting_changes_beside_other_threads():
    """Batches once lowered the switch interval for the whole process while another thread
    existed (always, in a Jupyter kernel), and a fork inside a batch kept it lowered."""
    before = sys.getswitchinterval()
    seen = []
    R = rl.rotvec_to_matrix(np.random.default_rng(1).normal(size=(20_000, 3)))

    def spy(r, m):
        seen.append(sys.getswitchinterval())
        return (r[0],)

    from rotlib.so3 import apply_to_rotations
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        apply_to_rotations(R, spy)
        rl.matrix_to_zyz(R)
        rl.axis_angle_to_matrix(np.ones((20_000, 3)), np.ones(20_000))
        assert seen and set(seen) == {before}
        assert sys.getswitchinterval() == before
    finally:
        stop.set()
        other.join()
    source = "".join(p.read_text() for p in Path(rl.__file__).parent.glob("*.py"))
    assert "setswitchinterval" not in source


def test_slerp_of_one_fraction_validates_it():
    with pytest.raises(ValueError, match="t must be in"):
        rl.slerp(np.eye(3), rl.rotz(1.0), float("nan"))
    with pytest.raises(ValueError, match="t must be in"):
        rl.slerp(np.eye(3), rl.rotz(1.0), -0.1)
    with pytest.raises(rl.InputTypeError):
        rl.slerp(np.eye(3), rl.rotz(1.0), True)
    with pytest.raises(rl.NotARotationError):
        rl.slerp(2 * np.eye(3), np.eye(3), 0.5)
    np.testing.assert_allclose(rl.slerp(np.eye(3), rl.rotz(1.0), 1), rl.rotz(1.0), atol=1e-15)


@pytest.mark.skipif(not _compiled.COMPILED, reason="rotlib/_kernel.c was not built here")
def test_compiled_loops_refuse_mismatched_buffers():
    k, t = np.zeros((4, 3)), np.zeros(4)
    with pytest.raises(ValueError, match="buffer sizes"):
        _compiled.axis_angle_rows(k, t, np.empty((3, 9)))
    with pytest.raises(ValueError, match="buffer sizes"):
        _compiled.quaternion_rows(k, np.empty((4, 9)))
    with pytest.raises((TypeError, BufferError)):
        _compiled.rotvec_rows(k, np.empty((4, 18))[:, ::2])   # not contiguous


@pytest.mark.skipif(not _compiled.COMPILED, reason="rotlib/_kernel.c was not built here")
@settings(max_examples=50)
@given(n=st.integers(0, 200), seed=st.integers(0, 2**32 - 1),
       special=st.sampled_from([None, np.nan, np.inf, -np.inf, 1e200, 0.0]))
def test_compiled_check_gives_the_bits_of_the_numpy_check(n, seed, special):
    """The orthonormality check of every function taking a matrix: max |R^T R - I| and
    det R, NaN kept (a NaN entry is never within tolerance)."""
    from rotlib._backend import VECTOR
    from rotlib.so3 import _orthonormality
    rng = np.random.default_rng(seed)
    r = rl.rotvec_to_matrix(rng.normal(size=(n, 3))).reshape(n, 9).T.copy()  # n = 0 too
    r += rng.normal(size=r.shape) * 1e-9
    if special is not None and n:
        r[rng.integers(9), rng.integers(n)] = special
    err, det = np.empty(n), np.empty(n)
    _compiled.orthonormality(r, err, det)
    with np.errstate(all="ignore"):
        ref_err, ref_det = _orthonormality(r, VECTOR)
    np.testing.assert_array_equal(err, ref_err)
    np.testing.assert_array_equal(det, ref_det)


@pytest.mark.parametrize("call", [
    lambda: rl.rotvec_to_matrix(np.zeros((0, 3))), lambda: rl.quaternion_to_matrix(np.zeros((0, 4))),
    lambda: rl.axis_angle_to_matrix(np.zeros((0, 3)), np.zeros(0)),
    lambda: rl.axis_angle_to_matrix(np.zeros((2, 0, 3)), 0.5),
    lambda: rl.nearest_rotation(np.zeros((0, 3, 3))), lambda: rl.matrix_to_zyz(np.zeros((0, 3, 3))),
    lambda: rl.slerp(np.zeros((0, 3, 3)), np.zeros((0, 3, 3)), 0.5)])
def test_empty_batches_give_empty_answers(call):
    """An empty batch (a filter that matched nothing) is an empty answer, not an error."""
    assert call().size == 0


def test_a_bad_axis_in_a_batch_is_named_by_its_index():
    axes = np.array([[[1.0, 0, 0], [0, 1, 0]], [[0, 0, 1], [0, 0, 0]]])
    with pytest.raises(ValueError, match=r"non-zero at index \(1, 1\)"):
        rl.axis_angle_to_matrix(axes, 0.3)
    axes[0, 1, 0] = np.nan
    with pytest.raises(ValueError, match=r"non-finite values at index \(0, 1\) \(1 of 4 axes\)"):
        rl.axis_angle_to_matrix(axes, 0.3)


@pytest.mark.parametrize("f", [rl.zyz_to_matrix, rl.rpy_to_matrix])
@pytest.mark.parametrize("degrees", [False, True])
def test_a_forward_batch_refuses_non_finite_angles_with_the_same_message(f, degrees):
    """The compiled ZYZ/RPY loop checks the angles in its one pass; the error is the one of
    rotlib._backend.angles (the first array with an offender, its first one, their count)."""
    a = np.linspace(0.0, 1.0, 6)
    b = a.copy()
    b[3], b[5] = np.inf, np.nan
    with pytest.raises(ValueError, match=r"^angles must be finite, got inf \(2 non-finite of 6\)$"):
        f(a, b, a, degrees=degrees)
    c = a.copy()
    c[4] = -np.inf                                   # broadcast: copied a chunk at a time
    with pytest.raises(ValueError, match=r"^angles must be finite, got -inf \(1 non-finite of 6\)$"):
        f(c, b, 0.5, degrees=degrees)
    with pytest.raises(ValueError, match=r"^angles must be finite, got nan \(2 non-finite of 12\)$"):
        f(np.full((2, 6), 0.5), 0.1, np.where(a == 1.0, np.nan, a), degrees=degrees)
    with pytest.raises(ValueError, match="do not broadcast"):
        f(a, a[:5], a, degrees=degrees)
    with pytest.raises(rl.InputTypeError, match="complex"):
        f(a + 0j, a, a, degrees=degrees)


@pytest.mark.parametrize("f", [rl.zyz_to_matrix, rl.rpy_to_matrix])
def test_a_broadcast_forward_batch_gives_the_bits_of_full_arrays(f):
    rng = np.random.default_rng(5)
    a = rng.uniform(-4, 4, (3, 20000))               # more than one chunk
    full = f(np.full(20000, 0.7), a[1], np.full(20000, -0.3))
    np.testing.assert_array_equal(f(0.7, a[1], -0.3), full)
    np.testing.assert_array_equal(f(0.7, a[1][::-1][::-1], np.array(-0.3)), full)
    got = f(a[0, :, None], a[1, None, :5], a[2, :5])
    assert got.shape == (20000, 5, 3, 3)
    np.testing.assert_array_equal(got[123, 4], f(float(a[0, 123]), float(a[1, 4]), float(a[2, 4])))


def _bad_batches():
    R = rl.rotvec_to_matrix(np.random.default_rng(6).normal(size=(9000, 3)))
    for index, value in (((3, 1, 1), np.nan), ((8500, 0, 2), -np.inf), ((2, 0, 0), 1e200),
                         ((8999, 2, 2), 1.0 + 1e-6), ((0, 0, 1), 0.5)):
        bad = R.copy()
        bad[index] = value
        yield bad
        yield bad.reshape(3, 3000, 3, 3)
    flipped = R.copy()
    flipped[8192:8200] *= -1.0                       # reflections, in the second chunk
    yield flipped


@pytest.mark.parametrize("name, kernel", [("matrix_to_quaternion", "_shepperd"),
                                          ("matrix_to_rotvec", "_rotvec")])
def test_a_compiled_inverse_batch_refuses_bad_matrices_with_the_same_message(name, kernel):
    """The compiled loop checks each matrix in its one pass; a batch it refuses gets the
    numpy path's error (the offender, or the worst of its chunk, by index)."""
    from rotlib import quaternion, so3
    for bad in _bad_batches():
        for tol in (1e-9, 1e-3):
            with pytest.raises(rl.NotARotationError) as numpy_error:
                so3.apply_to_rotations(bad, getattr(quaternion, kernel), tol)
            with pytest.raises(rl.NotARotationError) as error:
                getattr(rl, name)(bad, tol=tol)
            assert str(error.value) == str(numpy_error.value)
            assert "at index" in str(error.value)


@pytest.mark.skipif(not _compiled.COMPILED, reason="rotlib/_kernel.c was not built here")
def test_compiled_nearest_rotation_gives_the_bits_of_the_numpy_batch(monkeypatch):
    """nearest_rotation's quaternion method in C: the same bits as numpy's, chunk by chunk
    (its Newton loop runs until the whole chunk has converged), hard samples by the SVD."""
    from rotlib import so3
    from strategies import ref_quaternion, well_conditioned
    rng = np.random.default_rng(7)
    R = ref_quaternion(rng.normal(size=(9000, 4)))
    mixed = rng.normal(size=(9000, 3, 3))
    mixed[::7] = 0.0                                   # M = 0: a NaN step ends the loop
    mixed[1::7] = R[1::7]
    mixed[2::7] = np.diag([1.0, 1.0, 0.0])             # a double top eigenvalue: the SVD
    mixed[3::7] *= 1e-300
    sets = [R + rng.normal(scale=1e-3, size=R.shape), well_conditioned(rng, 9000, (1, 1, -1)),
            mixed, mixed.reshape(3, 3000, 3, 3)[:, ::2], R[:10], np.zeros((0, 3, 3))]
    got = [rl.nearest_rotation(M) for M in sets]
    with pytest.raises(ValueError, match="buffer|9 n"):
        _compiled.nearest_rows(np.zeros((3, 9)), 8192, np.empty((3, 9)), np.empty(2, np.uint8))
    monkeypatch.setattr(so3.compiled, "nearest_rows", None)
    for g, M in zip(got, sets):
        assert g.tobytes() == rl.nearest_rotation(M).tobytes()


def test_vector_batches_refuse_non_finite_entries_with_the_same_message():
    """The compiled quaternion and rotation-vector loops check the entries in their one
    pass; the error is the numpy path's (a non-finite entry anywhere before a zero one)."""
    q = np.array([[1.0, 0, 0, 0], [0, 0, 0, 0], [np.nan, 0, 0, 0], [0.5, np.inf, 0, 0]])
    with pytest.raises(ValueError, match=r"^quaternion contains non-finite values \(2 of 16 entries\)$"):
        rl.quaternion_to_matrix(q)
    with pytest.raises(ValueError, match=r"^quaternion must be non-zero at index \(1, 0\)"):
        rl.quaternion_to_matrix(q[:2, None][[0, 1, 0]][:, :, ::1].reshape(3, 1, 4)[[0, 1]])
    w = np.zeros((20000, 3))
    w[15000, 2] = -np.inf
    for batch in (w, w[:, ::-1], w.reshape(2, 10000, 3)):    # contiguous or copied by chunks
        with pytest.raises(ValueError, match=r"^rotation vector contains non-finite values \(1 of 60000 entries\)$"):
            rl.rotvec_to_matrix(batch)
