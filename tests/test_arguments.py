"""The flags and tolerances every function takes: branch, degrees, tol, near_gimbal_lock's
margin. Before, branch=True and degrees='yes' were accepted, tol=nan or tol=-1 rejected a
perfect rotation, tol='a' raised a bare TypeError and tol=inf accepted 2 R;
near_gimbal_lock(R, conv, tol=...) used tol as its margin, so the float32 hint
'pass tol=1e-6' did not help there."""
import math

import numpy as np
import pytest

import rotlib as rl

R = rl.zyz_to_matrix(0.1, 0.2, 0.3)
INVERSE = [rl.matrix_to_zyz, rl.matrix_to_rpy]


@pytest.mark.parametrize("f", INVERSE)
@pytest.mark.parametrize("branch", [True, False, 1.0, "1", None, np.float64(1.0)])
def test_branch_must_be_an_integer(f, branch):
    with pytest.raises(rl.InputTypeError, match="branch must be the integer 1 or -1"):
        f(R, branch=branch)


@pytest.mark.parametrize("f", INVERSE)
@pytest.mark.parametrize("branch", [0, 2, -2])
def test_branch_must_be_plus_or_minus_one(f, branch):
    with pytest.raises(ValueError, match="branch must be 1 or -1"):
        f(R, branch=branch)


@pytest.mark.parametrize("f", INVERSE)
def test_numpy_integer_branches_are_fine(f):
    np.testing.assert_array_equal(f(R, branch=np.int64(-1)), f(R, branch=-1))


DEGREE_CALLS = {
    "rotx": lambda d: rl.rotx(30, degrees=d),
    "rotx batch": lambda d: rl.rotx([30, 40], degrees=d),
    "zyz_to_matrix": lambda d: rl.zyz_to_matrix(1, 2, 3, degrees=d),
    "axis_angle_to_matrix": lambda d: rl.axis_angle_to_matrix([0, 0, 1], 30, degrees=d),
    "axis_angle_to_matrix batch": lambda d: rl.axis_angle_to_matrix([0, 0, 1], [3, 4], degrees=d),
    "matrix_to_zyz": lambda d: rl.matrix_to_zyz(R, degrees=d),
    "matrix_to_rpy": lambda d: rl.matrix_to_rpy(R, degrees=d),
    "matrix_to_axis_angle": lambda d: rl.matrix_to_axis_angle(R, degrees=d),
    "compose": lambda d: rl.compose([], degrees=d),
}


@pytest.mark.parametrize("call", list(DEGREE_CALLS))
@pytest.mark.parametrize("degrees", ["yes", "", 1, 0, None, 1.0, [True]])
def test_degrees_must_be_a_bool(call, degrees):
    with pytest.raises(rl.InputTypeError, match="degrees must be True or False"):
        DEGREE_CALLS[call](degrees)


@pytest.mark.parametrize("call", list(DEGREE_CALLS))
def test_bools_are_fine_for_degrees(call):
    DEGREE_CALLS[call](True)
    DEGREE_CALLS[call](np.bool_(False))


TOL_CALLS = {
    "is_rotation": lambda t: rl.is_rotation(R, tol=t),
    "is_rotation batch": lambda t: rl.is_rotation(np.stack([R, R]), tol=t),
    "matrix_to_zyz": lambda t: rl.matrix_to_zyz(R, tol=t),
    "matrix_to_rpy batch": lambda t: rl.matrix_to_rpy(np.stack([R, R]), tol=t),
    "matrix_to_axis_angle": lambda t: rl.matrix_to_axis_angle(R, tol=t),
    "matrix_to_quaternion": lambda t: rl.matrix_to_quaternion(R, tol=t),
    "matrix_to_rotvec": lambda t: rl.matrix_to_rotvec(R, tol=t),
    "singular_margin": lambda t: rl.singular_margin(R, "zyz", tol=t),
    "near_gimbal_lock": lambda t: rl.near_gimbal_lock(R, "zyz", margin=1e-6, tol=t),
}


@pytest.mark.parametrize("call", list(TOL_CALLS))
@pytest.mark.parametrize("tol", [math.nan, math.inf, -math.inf, -1.0, 0.0, 0, -1, 10**400])
def test_tol_must_be_finite_and_positive(call, tol):
    with pytest.raises(ValueError, match="tol must be finite and positive"):
        TOL_CALLS[call](tol)


@pytest.mark.parametrize("call", list(TOL_CALLS))
@pytest.mark.parametrize("tol", ["a", None, True, 1e-9j, [1e-9]])
def test_tol_must_be_a_real_number(call, tol):
    if tol is None and call == "near_gimbal_lock":
        return                                   # its default: 1e-9, as everywhere
    with pytest.raises(rl.InputTypeError, match="tol must be a real number"):
        TOL_CALLS[call](tol)


def test_an_infinite_tol_no_longer_accepts_twice_a_rotation():
    with pytest.raises(ValueError, match="tol must be finite"):
        rl.matrix_to_zyz(2 * R, tol=math.inf)


@pytest.mark.parametrize("call", list(TOL_CALLS))
@pytest.mark.parametrize("tol", [1e-9, 1, np.float32(1e-6), np.int64(1)])
def test_real_tolerances_are_fine(call, tol):
    TOL_CALLS[call](tol)


def test_near_gimbal_lock_takes_a_margin_and_an_orthonormality_tol():
    Rs = np.stack([rl.zyz_to_matrix(0.3, t, 0.2) for t in (0.0, 1e-8, 1e-3, 1.0)])
    assert rl.near_gimbal_lock(Rs).tolist() == [True, True, False, False]
    assert rl.near_gimbal_lock(Rs, "zyz", margin=1e-2).tolist() == [True, True, True, False]
    assert rl.near_gimbal_lock(Rs, "zyz", 1e-2).tolist() == [True, True, True, False]
    noisy = Rs + 1e-7
    with pytest.raises(rl.NotARotationError):
        rl.near_gimbal_lock(noisy, margin=1e-2)
    assert rl.near_gimbal_lock(noisy, margin=1e-2, tol=1e-6).tolist() == [True, True, True, False]


def test_near_gimbal_lock_refuses_tol_alone_naming_margin():
    with pytest.raises(rl.InputTypeError, match="margin"):
        rl.near_gimbal_lock(R, "zyz", tol=1e-2)
    with pytest.raises(ValueError, match="margin must be in"):
        rl.near_gimbal_lock(R, "zyz", margin=-1.0)
    with pytest.raises(rl.InputTypeError, match="margin must be a real number"):
        rl.near_gimbal_lock(R, "zyz", margin="big")


def test_the_float32_hint_works_where_it_is_given():
    """The hint 'pass tol=1e-6' (and, in near_gimbal_lock, its margin) is a call that works."""
    R32 = rl.zyz_to_matrix(0.1, 1e-8, 0.3).astype(np.float32)
    with pytest.raises(rl.NotARotationError, match=r"pass tol=1e-6") as exc:
        rl.matrix_to_zyz(R32)
    rl.matrix_to_zyz(R32, tol=1e-6)
    with pytest.raises(rl.NotARotationError, match=r"pass margin=1e-06, tol=1e-6"):
        rl.near_gimbal_lock(R32)
    assert rl.near_gimbal_lock(R32, margin=1e-6, tol=1e-6)
    assert "float32" in str(exc.value)
