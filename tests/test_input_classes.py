"""Every class of unusual input gets a clear error or a correct, documented result.

The rules (docs/rotlib.md, "Numbers in"): rotlib computes in float64 and returns
float64 whatever real dtype comes in; complex, boolean, text, date and masked inputs are
refused with an ``InputTypeError`` (a TypeError and a ValueError) naming what they are, and
``is_rotation`` answers False for them instead of raising. Nothing answers for the real part
of a complex number, for a masked-out entry, or for True taken as 1.
"""
import warnings
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

import rotlib as rl
from strategies import frobenius, ref_axis_angle, ref_rot, ref_zyz

pytestmark = pytest.mark.filterwarnings("error")        # a ComplexWarning is a failure here

R0 = ref_rot("x", 0.3) @ ref_rot("z", 1.1)
BATCH = np.stack([R0, np.eye(3), R0.T])
INVERSES = [rl.matrix_to_zyz, rl.matrix_to_rpy, rl.matrix_to_axis_angle,
            rl.zyz_singular_margin, rl.rpy_singular_margin]
FORWARDS = {                      # name -> (function of one angle-like value)
    "rotx": rl.rotx,
    "zyz": lambda t: rl.zyz_to_matrix(t, 0.2, 0.1),
    "rpy": lambda t: rl.rpy_to_matrix(0.1, t, 0.2),
    "axis-angle": lambda t: rl.axis_angle_to_matrix([0.0, 0.0, 1.0], t),
    "compose": lambda t: rl.compose([("y", t, "fixed")]),
}


def test_input_type_error_is_both_type_and_value_error():
    assert issubclass(rl.InputTypeError, TypeError) and issubclass(rl.InputTypeError, ValueError)
    with pytest.raises(rl.InputTypeError):
        rl.rotx(True)
    with pytest.raises(rl.InputTypeError):
        rl.matrix_to_zyz(R0 + 0j)


# --- complex ----------------------------------------------------------------------------------

@pytest.mark.parametrize("M", [R0 + 0.5j, R0 + 0j, BATCH + 0j, BATCH.astype(np.complex64)],
                         ids=["complex", "zero imaginary part", "batch", "complex64"])
@pytest.mark.parametrize("inverse", INVERSES)
def test_complex_matrix_is_refused_naming_the_dtype(inverse, M):
    with pytest.raises(rl.NotARotationError, match="complex") as info:
        inverse(M)
    assert isinstance(info.value, TypeError)
    assert str(M.dtype) in str(info.value)


def test_complex_matrix_is_not_a_rotation_and_never_raises():
    assert rl.is_rotation(R0 + 0.5j) is False
    assert rl.is_rotation(R0 + 0j) is False
    result = rl.is_rotation(BATCH + 0j)
    assert result.shape == (3,) and not result.any()


def test_nearest_rotation_refuses_complex():
    with pytest.raises(TypeError, match="complex128"):
        rl.nearest_rotation(R0 + 0.5j)


@pytest.mark.parametrize("name", FORWARDS)
@pytest.mark.parametrize("theta", [0.3 + 1j, complex(0.3, 0), np.complex128(0.3),
                                   np.array([0.3, 0.4 + 0j])])
def test_complex_angle_is_refused(name, theta):
    with pytest.raises(TypeError, match="complex"):
        FORWARDS[name](theta)


@pytest.mark.parametrize("k", [[1j, 0, 1], np.array([1.0, 0.0, 1.0]) + 0j,
                               np.ones((2, 3), dtype=complex)])
def test_complex_axis_is_refused(k):
    with pytest.raises(TypeError, match="complex"):
        rl.axis_angle_to_matrix(k, 0.3)


# --- masked arrays: refused (the mask would be lost); is_rotation honours the mask -----------

@pytest.mark.parametrize("name", FORWARDS)
def test_masked_angles_are_refused(name):
    theta = np.ma.masked_array([0.3, 99.0], mask=[0, 1])
    with pytest.raises(TypeError, match="masked"):
        FORWARDS[name](theta)


def test_masked_axis_is_refused():
    with pytest.raises(TypeError, match="masked"):
        rl.axis_angle_to_matrix(np.ma.masked_array([1.0, 0.0, 0.0], mask=[0, 1, 0]), 0.3)


@pytest.mark.parametrize("inverse", INVERSES + [rl.nearest_rotation])
def test_masked_matrices_are_refused(inverse):
    mask = np.zeros(BATCH.shape, dtype=bool)
    mask[1, 0, 0] = True
    with pytest.raises(TypeError, match="masked"):
        inverse(np.ma.masked_array(BATCH, mask=mask))


def test_is_rotation_answers_false_for_masked_samples_only():
    mask = np.zeros(BATCH.shape, dtype=bool)
    mask[1, 2, 2] = True
    assert rl.is_rotation(np.ma.masked_array(BATCH, mask=mask)).tolist() == [True, False, True]
    assert rl.is_rotation(np.ma.masked_array(R0)) is True            # nothing masked
    assert rl.is_rotation(np.ma.masked_array(R0, mask=np.eye(3))) is False


# --- angle sums that overflow; huge integers --------------------------------------------------

def test_finite_angles_whose_sum_overflows_give_the_product_of_basic_rotations():
    R = rl.zyz_to_matrix(1e308, 1e308, 0.0)
    expected = rl.rotz(1e308) @ rl.roty(1e308) @ rl.rotz(0.0)
    np.testing.assert_allclose(R, expected, rtol=0, atol=1e-15)
    assert len(list(map(rl.zyz_to_matrix, [0.1, 1e308, 0.3], [0.2, 1e308, 0.1],
                        [0.3, 0.0, 0.2]))) == 3
    np.testing.assert_allclose(rl.rpy_to_matrix(-1.7e308, -1.7e308, 1.7e308),
                               ref_rot("z", -1.7e308) @ ref_rot("y", -1.7e308)
                               @ ref_rot("x", 1.7e308), atol=1e-15)


@pytest.mark.parametrize("name", FORWARDS)
@pytest.mark.parametrize("theta", [10 ** 400, -10 ** 309, [0, 10 ** 400]])
def test_integer_beyond_float64_is_a_clear_value_error(name, theta):
    with pytest.raises(ValueError, match="float64"):
        FORWARDS[name](theta)


def test_integer_angles_within_range_are_exact():
    np.testing.assert_array_equal(rl.rotx(10 ** 15), ref_rot("x", float(10 ** 15)))


@pytest.mark.parametrize("inverse", INVERSES + [rl.nearest_rotation])
def test_integer_matrix_beyond_float64_is_refused(inverse):
    M = [[10 ** 400, 0, 0], [0, 1, 0], [0, 0, 1]]
    with pytest.raises(ValueError, match="float64"):
        inverse(M)


def test_is_rotation_never_raises_on_huge_integers():
    assert rl.is_rotation([[10 ** 400, 0, 0], [0, 1, 0], [0, 0, 1]]) is False
    assert rl.is_rotation([[[10 ** 400, 0, 0], [0, 1, 0], [0, 0, 1]]] * 2).tolist() == [False] * 2


def test_integer_axis_beyond_float64_is_a_clear_value_error():
    with pytest.raises(ValueError, match="float64"):
        rl.axis_angle_to_matrix([10 ** 400, 0, 1], 0.3)


# --- a huge but finite axis: the same answer on the single and the batch path ----------------

@pytest.mark.parametrize("k", [[1e308, 1e308, 0.0], [1.7e308, -1.7e308, 1.7e308],
                               (1e308, 0, 1e308)])
def test_huge_finite_axis_is_normalised_without_overflow(k):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        single = rl.axis_angle_to_matrix(k, 0.3)
        array = rl.axis_angle_to_matrix(np.array(k, dtype=float), 0.3)
        batch = rl.axis_angle_to_matrix(np.array([k, k], dtype=float), 0.3)
    unit = np.array(k, dtype=float) / 1e300
    expected = ref_axis_angle(unit, 0.3)
    for R in (single, array, batch[0], batch[1]):
        np.testing.assert_allclose(R, expected, rtol=0, atol=2e-15)


# --- bools, strings and other non-numbers -----------------------------------------------------

@pytest.mark.parametrize("name", FORWARDS)
@pytest.mark.parametrize("theta", [True, np.bool_(False), np.array([True, False]), [False]])
def test_bool_is_not_an_angle(name, theta):
    with pytest.raises(TypeError, match="bool"):
        FORWARDS[name](theta)


@pytest.mark.parametrize("name", FORWARDS)
@pytest.mark.parametrize("theta", ["0.5", b"0.5", ["0.5", "1"], np.array(["0.5"], dtype=object)])
def test_string_is_not_an_angle(name, theta):
    with pytest.raises(TypeError, match="text|bytes"):
        FORWARDS[name](theta)


@pytest.mark.parametrize("theta", [None, [0.1, None], object(), np.datetime64("2020"),
                                   np.timedelta64(3, "s")])
def test_other_non_numbers_are_type_errors(theta):
    with pytest.raises(TypeError, match="real numbers"):
        rl.rotx(theta)


@pytest.mark.parametrize("k", [[True, False, False], ["1", "0", "0"], np.eye(3, dtype=bool)])
def test_bool_and_string_axes_are_refused(k):
    with pytest.raises(TypeError, match="bool|text"):
        rl.axis_angle_to_matrix(k, 0.3)


@pytest.mark.parametrize("M", [np.eye(3, dtype=bool), np.eye(3).astype(str),
                               np.array(BATCH, dtype=object).astype(str)])
@pytest.mark.parametrize("inverse", INVERSES + [rl.nearest_rotation])
def test_bool_and_string_matrices_are_refused(inverse, M):
    with pytest.raises(TypeError, match="bool|text"):
        inverse(M)


@pytest.mark.parametrize("M", [np.eye(3, dtype=bool), np.eye(3).astype(str), "abc", None,
                               [[1, 0, 0], [0, 1], [0, 0, 1]]])
def test_is_rotation_is_false_for_non_numbers(M):
    assert rl.is_rotation(M) is False


def test_numbers_of_other_types_are_converted_exactly():
    for theta in (Fraction(1, 3), Decimal("0.3333333333333333"), np.longdouble(1 / 3),
                  np.array([1 / 3], dtype=object)):
        np.testing.assert_allclose(np.reshape(rl.rotx(theta), (3, 3)), ref_rot("x", 1 / 3),
                                   rtol=0, atol=1e-16)
    np.testing.assert_array_equal(rl.matrix_to_zyz(np.array(np.eye(3), dtype=object)),
                                  [0.0, 0.0, 0.0])


# --- float32 and float16: computed in float64, float64 out; tolerance hint -------------------

@pytest.mark.parametrize("dtype", [np.float32, np.float16])
def test_low_precision_angles_are_computed_in_float64(dtype):
    theta = np.array([0.3, -1.2], dtype=dtype)
    R = rl.rotx(theta)
    assert R.dtype == np.float64
    np.testing.assert_array_equal(R, rl.rotx(theta.astype(np.float64)))
    assert rl.zyz_to_matrix(dtype(0.3), dtype(0.2), dtype(0.1)).dtype == np.float64


@pytest.mark.parametrize("dtype, tol", [(np.float32, "1e-6"), (np.float16, "1e-2")])
@pytest.mark.parametrize("inverse", INVERSES)
def test_rounded_low_precision_rotation_gets_a_tolerance_hint(inverse, dtype, tol):
    for M in (R0.astype(dtype), BATCH.astype(dtype)):
        with pytest.raises(rl.NotARotationError, match="orthonormal") as info:
            inverse(M)
        assert f"{np.dtype(dtype)} input" in str(info.value)
        assert f"pass tol={tol}" in str(info.value)
        result = inverse(M, tol=float(tol))                    # the hint works
        parts = result if isinstance(result, tuple) else (result,)
        assert all(np.asarray(p).dtype == np.float64 for p in parts)


def test_no_tolerance_hint_when_rounding_cannot_explain_the_error():
    with pytest.raises(rl.NotARotationError) as info:
        rl.matrix_to_zyz((1.1 * R0).astype(np.float32))
    assert "tol=" not in str(info.value).split("tolerance is")[1]
    with pytest.raises(rl.NotARotationError) as info:
        rl.matrix_to_zyz(R0 + 1e-6)                                 # float64: no hint
    assert "input is rounded" not in str(info.value)


def test_float32_round_trip_within_its_precision():
    M = ref_zyz(0.3, 0.2, 0.1).astype(np.float32)
    angles = rl.matrix_to_zyz(M, tol=1e-6)
    assert angles.dtype == np.float64
    assert frobenius(rl.zyz_to_matrix(*angles), M.astype(np.float64)) <= 1e-6
    assert rl.is_rotation(M) is False and rl.is_rotation(M, tol=1e-6) is True


# --- found by a learner trial: bools among numbers, degrees, products ------------------------

BOOLS_AMONG_NUMBERS = {
    "angle list": lambda: rl.rotx([True, 0.5]),
    "object angles": lambda: rl.rotx(np.array([0.5, True], dtype=object)),
    "quaternion": lambda: rl.quaternion_to_matrix([0.9, True, 0, 0]),
    "axis": lambda: rl.axis_angle_to_matrix([True, 0, 0], 0.5),
    "rotation vector": lambda: rl.rotvec_to_matrix([True, 0, 0.0]),
    "matrix": lambda: rl.matrix_to_quaternion([[True, 0, 0], [0, 1, 0], [0, 0, 1]]),
    "slerp t": lambda: rl.slerp(np.eye(3), rl.rotz(1.0), [True, 0.5]),
    "degrees": lambda: rl.axis_angle_to_matrix([0, 0, 1.0], True, degrees=True),
    "degrees list": lambda: rl.axis_angle_to_matrix([0, 0, 1.0], [True, 90], degrees=True),
}


@pytest.mark.parametrize("call", BOOLS_AMONG_NUMBERS.values(), ids=BOOLS_AMONG_NUMBERS)
def test_a_bool_among_numbers_is_refused(call):
    """numpy turns [True, 0.5] into [1.0, 0.5]: True would be 1 rad, silently."""
    with pytest.raises(rl.InputTypeError, match="boolean"):
        call()


def test_a_bool_among_numbers_is_not_a_rotation():
    assert not rl.is_rotation([[True, 0, 0], [0, 1, 0], [0, 0, 1]])


@pytest.mark.parametrize("theta, error", [(1j, rl.InputTypeError), ("90", rl.InputTypeError),
                                          (None, rl.InputTypeError), (10**400, ValueError),
                                          (float("nan"), ValueError)])
def test_degrees_are_checked_before_they_are_converted(theta, error):
    with pytest.raises(error):
        rl.axis_angle_to_matrix([0, 0, 1.0], theta, degrees=True)
    with pytest.raises(error):
        rl.axis_angle_to_matrix([0, 0, 1.0], [theta, 1.0], degrees=True)


def test_fraction_degrees_are_exact():
    np.testing.assert_allclose(rl.axis_angle_to_matrix([0, 0, 1.0], Fraction(90), degrees=True),
                               rl.rotz(np.pi / 2), atol=1e-16)


def test_quaternion_product_of_ints_is_float64():
    for p, q in [([1, 2, 3, 4], [5, 6, 7, 8]), ([2**40, 0, 0, 0], [2**40, 0, 0, 0])]:
        got = rl.quaternion_multiply(p, q)
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, rl.quaternion_multiply(np.array(p, float),
                                                                  np.array(q, float)))


@pytest.mark.parametrize("p", [[1e200, 0, 0, 0], [10**300, 0, 0, 0], [1e-200, 0, 0, 0],
                               [0, 0, 0, 0]])
def test_a_quaternion_product_out_of_range_is_an_error(p):
    """|pq| = |p||q|: beyond float64 it would be inf, below it the zero quaternion."""
    with pytest.raises(ValueError, match="quaternion product"):
        rl.quaternion_multiply(p, p)
    with pytest.raises(ValueError, match="quaternion product"):
        rl.quaternion_multiply(np.array([p, [1.0, 0, 0, 0]], dtype=float), p)
