"""ZYZ Euler angles: R = R_{z,phi} R_{y,theta} R_{z,psi} and its inverse, both branches.

The general laws (round trips on every set, ranges, branches, singular convention, batches,
degrees, noisy inputs) come from euler_laws.EulerLaws; here the ZYZ-specific facts.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from euler_laws import EulerLaws
from strategies import (PI, angles, assert_angles_close, at_threshold, ref_rot,
                        ref_zyz, tiny, zyz_margin)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


class TestZYZ(EulerLaws):
    forward = staticmethod(rl.zyz_to_matrix)
    inverse = staticmethod(rl.matrix_to_zyz)
    reference = staticmethod(ref_zyz)
    margin = staticmethod(zyz_margin)
    inside = ((0.0, 1.0), (PI, -1.0))
    near_sets = ("zyz theta~0", "zyz theta~pi", "notebook zyz~singular")
    partner_shift = 0.0
    scipy_sequence = "ZYZ"     # upper case: intrinsic, the text's current-frame ZYZ

    @staticmethod
    def theta_range(branch):
        return (0.0, PI) if branch == 1 else (-PI, 0.0)


@given(a=st.tuples(angles, angles, angles))
def test_zyz_is_compose_of_current_z_y_z(a):
    steps = [("z", a[0], "current"), ("y", a[1], "current"), ("z", a[2], "current")]
    np.testing.assert_allclose(rl.zyz_to_matrix(*a), rl.compose(steps), rtol=0, atol=2e-15)


def test_text_closed_form():
    # the text's matrix, entry by entry
    phi, theta, psi = 0.4, 1.1, -2.3
    (cf, sf), (ct, st_), (cp, sp) = [(np.cos(x), np.sin(x)) for x in (phi, theta, psi)]
    text = np.array([
        [cf * ct * cp - sf * sp, -cf * ct * sp - sf * cp, cf * st_],
        [sf * ct * cp + cf * sp, -sf * ct * sp + cf * cp, sf * st_],
        [-st_ * cp, st_ * sp, ct],
    ])
    np.testing.assert_allclose(rl.zyz_to_matrix(phi, theta, psi), text, atol=1e-15)


@pytest.mark.parametrize("theta", [0.0, PI, -PI])
@given(phi=angles, psi=angles)
def test_theta_zero_and_pi_built_in_floating_point_are_singular(theta, phi, psi):
    # sin(pi) = 1.2e-16 in floating point: singular, so phi = 0 and psi carries it all
    R = ref_zyz(phi, theta, psi)
    for branch in (1, -1):
        A = rl.matrix_to_zyz(R, branch=branch)
        assert A[0] == 0
        assert abs(abs(A[1]) - abs(theta)) <= 1e-15
        np.testing.assert_allclose(rl.zyz_to_matrix(*A), R, rtol=0, atol=1e-15)


def test_singular_identity():
    np.testing.assert_array_equal(rl.matrix_to_zyz(np.eye(3)), [0.0, 0.0, 0.0])


@given(phi=angles, psi=angles)
def test_theta_zero_psi_is_the_total_angle(phi, psi):
    # the text: at theta = 0 only phi + psi is determined, and phi = 0 by convention
    A = rl.matrix_to_zyz(ref_zyz(phi, 0.0, psi))
    assert A[0] == 0 and A[1] == 0
    assert_angles_close(A[2], phi + psi, 1e-15)


@given(theta=tiny(-16, -6), phi=angles, psi=angles)
def test_margin_and_gimbal_lock_indicator(theta, phi, psi):
    R = ref_zyz(phi, theta, psi)
    assert rl.zyz_singular_margin(R) == pytest.approx(zyz_margin(R), rel=1e-12, abs=1e-300)
    assert rl.near_gimbal_lock(R, convention="zyz", margin=1e-6) == (zyz_margin(R) <= 1e-6)


def test_gimbal_lock_indicator_per_sample():
    R = np.stack([ref_zyz(0.3, t, 0.2) for t in (0.0, 1e-8, 1e-3, 1.0, PI - 1e-9)])
    assert rl.near_gimbal_lock(R).tolist() == [True, True, False, False, True]
    assert rl.near_gimbal_lock(R, margin=1e-2).tolist() == [True, True, True, False, True]
    assert rl.SINGULAR_TOL == 1e-15


def test_quarter_turns():
    # R_{z,pi/2} R_{y,pi/2}: theta = pi/2, phi = pi/2, psi = 0, exactly representable entries
    R = np.round(ref_rot("z", PI / 2) @ ref_rot("y", PI / 2))
    np.testing.assert_allclose(rl.matrix_to_zyz(R), [PI / 2, PI / 2, 0.0], atol=1e-15)


@settings(max_examples=300)
@given(h=at_threshold(), phi=angles, psi=angles, pi_side=st.booleans())
def test_round_trip_on_both_sides_of_the_singular_threshold(h, phi, psi, pi_side):
    """Above 1e-15 the general formulas reproduce R to rounding. At or below it φ = 0 leaves
    only a tilt about y, so the round trip can be no closer than the part of (r13, r23) such
    a tilt cannot reproduce (|r23|, or h where the sign of r13 is the other branch's); the
    rebuilt matrix is that close to a few units of 2^-53. Before, θ kept the whole tilt h
    and the error reached 2h for φ near π (8.9e-16 at h = 9e-16 was 1.8e-15)."""
    theta = math.asin(h)
    theta = PI - theta if pi_side else theta
    R = ref_zyz(phi, theta, psi)
    for branch in (1, -1):
        A = rl.matrix_to_zyz(R, branch=branch)
        err = np.abs(rl.zyz_to_matrix(*A) - R).max()
        r13, r23 = R[0, 2], R[1, 2]
        h = math.sqrt(r13 * r13 + r23 * r23)          # rotlib's test, to the bit
        if h > rl.SINGULAR_TOL:
            assert err <= 6 * 2.0 ** -53
        else:
            assert A[0] == 0.0
            floor = abs(r23) if branch * r13 > 0 else h
            assert err <= floor + 4 * 2.0 ** -53
