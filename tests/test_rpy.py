"""Roll-pitch-yaw: R = R_{z,phi} R_{y,theta} R_{x,psi} and its inverse, both branches.

Yaw psi about x0, then pitch theta about y0, then roll phi about z0 (the text's names: most
libraries call the x rotation "roll"). General laws from euler_laws.EulerLaws.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from euler_laws import EulerLaws
from strategies import (PI, angles, assert_angles_close, at_threshold, ref_rpy,
                        rpy_margin, scipy_rotation, tiny)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


class TestRPY(EulerLaws):
    forward = staticmethod(rl.rpy_to_matrix)
    inverse = staticmethod(rl.matrix_to_rpy)
    reference = staticmethod(ref_rpy)
    margin = staticmethod(rpy_margin)
    inside = ((PI / 2, -1.0), (-PI / 2, 1.0))
    near_sets = ("rpy pitch~+pi/2", "rpy pitch~-pi/2", "notebook rpy~singular")
    partner_shift = PI
    scipy_sequence = "ZYX"     # Rz(phi) Ry(theta) Rx(psi) with [phi, theta, psi]

    @staticmethod
    def theta_range(branch):
        return (-PI / 2, PI / 2) if branch == 1 else (-PI, PI)

    def check_theta(self, theta, branch):
        super().check_theta(theta, branch)
        if branch == -1:                             # cos(theta) <= 0
            assert np.all(np.cos(theta) <= 1e-15), f"cos(theta) > 0: {theta}"


def test_text_closed_form():
    phi, theta, psi = 0.4, 1.1, -2.3
    (cf, sf), (ct, st_), (cp, sp) = [(np.cos(x), np.sin(x)) for x in (phi, theta, psi)]
    text = np.array([
        [cf * ct, -sf * cp + cf * st_ * sp, sf * sp + cf * st_ * cp],
        [sf * ct, cf * cp + sf * st_ * sp, -cf * sp + sf * st_ * cp],
        [-st_, ct * sp, ct * cp],
    ])
    np.testing.assert_allclose(rl.rpy_to_matrix(phi, theta, psi), text, atol=1e-15)


@pytest.mark.parametrize("theta", [PI / 2, -PI / 2])
@given(phi=angles, psi=angles)
def test_pitch_quarter_turn_built_in_floating_point_is_singular(theta, phi, psi):
    # cos(pi/2) = 6.1e-17 in floating point: singular, so phi = 0
    R = ref_rpy(phi, theta, psi)
    for branch in (1, -1):
        A = rl.matrix_to_rpy(R, branch=branch)
        assert A[0] == 0
        assert_angles_close(A[1], theta, 1e-15)
        np.testing.assert_allclose(rl.rpy_to_matrix(*A), R, rtol=0, atol=1e-15)


def test_branch_minus_one_of_the_identity():
    # cos(theta) <= 0 rules out theta = 0: the other solution is (pi, pi, pi)
    A = rl.matrix_to_rpy(np.eye(3), branch=-1)
    assert_angles_close(A, [PI, PI, PI], 1e-15)
    np.testing.assert_allclose(rl.rpy_to_matrix(*A), np.eye(3), atol=1e-15)


@given(theta=tiny(-16, -6), sign=st.sampled_from([-1.0, 1.0]), phi=angles, psi=angles)
def test_margin_and_gimbal_lock_indicator(theta, sign, phi, psi):
    R = ref_rpy(phi, sign * (PI / 2 - theta), psi)
    assert rl.rpy_singular_margin(R) == pytest.approx(rpy_margin(R), rel=1e-12, abs=1e-300)
    assert rl.near_gimbal_lock(R, convention="rpy") == (rpy_margin(R) <= 1e-6)


def test_gimbal_lock_indicator_per_sample():
    R = np.stack([ref_rpy(0.3, t, 0.0) for t in (PI / 2, 0.0, -PI / 2 + 1e-9, 1.0)])
    assert rl.near_gimbal_lock(R, convention="rpy").tolist() == [True, False, True, False]
    assert rl.near_gimbal_lock(R, convention="zyz").tolist() == [False, True, False, False]


@given(a=st.tuples(angles, angles, angles))
def test_forward_is_scipys_extrinsic_xyz_reversed(a):
    expected = scipy_rotation().from_euler("xyz", a[::-1]).as_matrix()
    np.testing.assert_allclose(rl.rpy_to_matrix(*a), expected, rtol=0, atol=1e-14)


def test_unknown_convention_is_an_error():
    with pytest.raises(ValueError):
        rl.near_gimbal_lock(np.eye(3), convention="xyz")


@settings(max_examples=300)
@given(h=at_threshold(), phi=angles, psi=angles, down=st.booleans())
def test_round_trip_on_both_sides_of_the_singular_threshold(h, phi, psi, down):
    """As for ZYZ (tests/test_euler_zyz.py): at or below the 1e-15 threshold φ = 0 and the
    round trip is as close as φ = 0 allows (|r21|, or h where the sign of r11 is the other
    branch's), to a few units of 2^-53; above it, to rounding. Before, pitch π/2 - 9e-16
    rebuilt with 6.1e-16 for φ = 0.7 and 1e-15 for φ = 3.0 (now 5.8e-16 and 1.3e-16 + the
    floor)."""
    theta = PI / 2 - math.asin(h)
    theta = -theta if down else theta
    R = ref_rpy(phi, theta, psi)
    for branch in (1, -1):
        A = rl.matrix_to_rpy(R, branch=branch)
        err = np.abs(rl.rpy_to_matrix(*A) - R).max()
        r11, r21 = R[0, 0], R[1, 0]
        h = math.sqrt(r11 * r11 + r21 * r21)          # rotlib's test, to the bit
        if h > rl.SINGULAR_TOL:
            assert err <= 6 * 2.0 ** -53
        else:
            assert A[0] == 0.0
            floor = abs(r21) if branch * r11 > 0 else h
            assert err <= floor + 4 * 2.0 ** -53
