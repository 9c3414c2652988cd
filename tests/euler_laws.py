"""The laws every three-angle parameterisation with two branches obeys, as one test class.

``tests/test_euler_zyz.py`` and ``tests/test_rpy.py`` subclass :class:`EulerLaws` with their
convention's functions (the strategies and helpers stay in ``strategies.py``)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strategies import (BRANCHES, PI, ROUND_TRIP_TOL, SET_NAMES, SINGULAR_TOL, angles,
                        any_rotation, assert_angles_close,
                        assert_in_range, assert_small, frobenius,
                        rotation_batches, rotations, scipy_rotation,
                        tiny)


class EulerLaws:
    """Laws of a three-angle parameterisation (phi, theta, psi) with two branches.

    A subclass named Test... in a test module sets the convention's data as class attributes
    (functions wrapped in staticmethod) and adds its own specific tests.
    """

    forward = inverse = reference = margin = None
    singular_centres = ()      # theta on the singular set
    inside = ()                # (centre, direction into the branch-1 range) pairs
    near_sets = ()             # seeded sets near this convention's singularity
    partner_shift = None       # branch -1 = (phi + pi, shift - theta, psi + pi)
    scipy_sequence = None      # scipy's name of the convention (docs/rotlib.md)

    @staticmethod
    def theta_range(branch):
        """(lo, hi) of theta for the branch."""
        raise NotImplementedError

    def check_theta(self, theta, branch):
        lo, hi = self.theta_range(branch)
        assert_in_range(theta, lo, hi, f"theta (branch {branch})")

    def apply_forward(self, A, fn=None):
        A = np.asarray(A)
        return (fn or self.forward)(A[..., 0], A[..., 1], A[..., 2])

    def check_round_trip(self, R, branch):
        A = self.inverse(R, branch=branch)
        assert A.shape == np.shape(R)[:-2] + (3,)
        assert np.isfinite(A).all(), "NaN returned"
        assert_in_range(A[..., 0], -PI, PI, "phi")
        assert_in_range(A[..., 2], -PI, PI, "psi")
        self.check_theta(A[..., 1], branch)
        assert_small(frobenius(self.apply_forward(A, self.reference), R), R)
        assert_small(frobenius(self.apply_forward(A), R), R)
        return A

    @pytest.mark.parametrize("branch", BRANCHES)
    @given(R=any_rotation)
    def test_round_trip_and_ranges(self, R, branch):
        self.check_round_trip(R, branch)

    @pytest.mark.parametrize("branch", BRANCHES)
    @pytest.mark.parametrize("name", SET_NAMES)
    def test_round_trip_on_every_set(self, sets, name, branch):
        self.check_round_trip(sets[name], branch)

    def partner(self, A):
        """The branch -1 solution from the branch 1 one."""
        phi, theta, psi = np.moveaxis(np.asarray(A), -1, 0)
        return np.stack([phi + PI, self.partner_shift - theta, psi + PI], axis=-1)

    @given(R=rotations)
    def test_branches_are_the_two_solutions(self, R):
        if self.margin(R) < 1e-3:
            return                                   # singular: phi and psi not unique
        assert_angles_close(self.inverse(R, branch=-1), self.partner(self.inverse(R)), 1e-12)

    def singular_samples(self, sets):
        R = np.concatenate([sets["exact singular"], *(sets[n] for n in self.near_sets)])
        return R[self.margin(R) <= 0.99 * SINGULAR_TOL]

    @pytest.mark.parametrize("branch", BRANCHES)
    def test_singular_convention_phi_zero(self, sets, branch):
        R = self.singular_samples(sets)
        assert len(R) > 500                          # the test has something to test
        A = self.check_round_trip(R, branch)
        zero = A[:, 0] == 0
        assert zero.all(), f"phi != 0 at the singular set: {A[~zero][:5]}"

    @pytest.mark.parametrize("branch", BRANCHES)
    @given(phi=st.one_of(st.floats(0.5, 2.6), st.floats(-2.6, -0.5)), psi=angles,
           side=st.integers(0, 1), delta=tiny(-13, -6))
    def test_general_formulas_just_off_the_singular_set(self, phi, psi, side, delta, branch):
        # at theta = 1e-12 the general formulas apply (phi is NOT set to 0) and stay accurate
        centre, direction = self.inside[side]
        theta = centre + direction * delta
        R = self.reference(phi, theta, psi)
        assert self.margin(R) > SINGULAR_TOL
        expected = np.array([phi, theta, psi])
        if branch == -1:
            expected = self.partner(expected)
        A = self.inverse(R, branch=branch)
        assert_angles_close(A[[0, 2]], expected[[0, 2]], 1e-12)
        assert_angles_close(A[1], expected[1], 2e-15)

    @pytest.mark.parametrize("branch", BRANCHES)
    @pytest.mark.parametrize("shape", [(), (5,), (2, 3)])
    @settings(max_examples=10)
    @given(data=st.data())
    def test_batch_equals_one_by_one(self, shape, branch, data):
        batch = data.draw(rotation_batches(shape))
        A = self.inverse(batch, branch=branch)
        assert A.shape == shape + (3,) and A.dtype == np.float64
        flat = self.inverse(batch.reshape(-1, 3, 3), branch=branch)
        for i, idx in enumerate(np.ndindex(shape)):
            one = self.inverse(batch[idx], branch=branch)
            assert_angles_close(A[idx], one, 1e-12)
            assert_angles_close(flat[i], one, 1e-12)

    @settings(max_examples=10)
    @given(data=st.data())
    def test_forward_batch_equals_one_by_one(self, data):
        A = np.array(data.draw(st.lists(st.tuples(angles, angles, angles),
                                        min_size=6, max_size=6))).reshape(2, 3, 3)
        R = self.apply_forward(A)
        assert R.shape == (2, 3, 3, 3) and R.dtype == np.float64
        for idx in np.ndindex(2, 3):
            np.testing.assert_allclose(R[idx], self.forward(*A[idx]), rtol=0, atol=1e-15)

    def test_forward_broadcasts(self):
        phi, theta, psi = np.linspace(-3, 3, 2)[:, None], np.linspace(-1, 1, 3), 0.25
        R = self.forward(phi, theta, psi)
        assert R.shape == (2, 3, 3, 3)
        np.testing.assert_allclose(R[1, 2], self.reference(3.0, 1.0, 0.25), atol=1e-15)

    def test_scalar_forward_gives_one_float64_matrix(self):
        R = self.forward(0.1, 0.2, 0.3)
        assert isinstance(R, np.ndarray) and R.shape == (3, 3) and R.dtype == np.float64
        assert self.forward(0, 1, 2).dtype == np.float64

    @given(a=st.tuples(angles, angles, angles))
    def test_forward_matches_the_text(self, a):
        np.testing.assert_allclose(self.forward(*a), self.reference(*a), rtol=0, atol=2e-15)

    @pytest.mark.parametrize("branch", BRANCHES)
    @given(R=any_rotation)
    def test_degrees_inverse(self, R, branch):
        deg = self.inverse(R, branch=branch, degrees=True)
        assert_angles_close(np.radians(deg), self.inverse(R, branch=branch), 1e-13)
        assert np.all(np.abs(deg) <= 180 + 1e-12)

    @given(a=st.tuples(angles, angles, angles))
    def test_degrees_forward(self, a):
        np.testing.assert_allclose(self.forward(*np.degrees(a), degrees=True),
                                   self.forward(*a), rtol=0, atol=2e-15)

    @pytest.mark.parametrize("name", SET_NAMES)
    def test_noisy_input_within_tol_as_accurate_as_its_noise(self, sets, name):
        R = sets[name][:500]
        noise = np.random.default_rng(7).normal(scale=3e-12, size=R.shape)
        M = R + noise
        err = frobenius(self.apply_forward(self.inverse(M)), M)
        bound = 20 * np.linalg.norm(noise, axis=(-2, -1)) + ROUND_TRIP_TOL
        assert np.all(err <= bound), f"error {np.max(err / bound):.3g} x the noise bound"

    @given(a=st.tuples(angles, angles, angles))
    def test_forward_agrees_with_scipy(self, a):
        expected = scipy_rotation().from_euler(self.scipy_sequence, a).as_matrix()
        np.testing.assert_allclose(self.forward(*a), expected, rtol=0, atol=1e-14)

    @given(R=rotations)
    def test_inverse_agrees_with_scipy_away_from_the_singularity(self, R):
        if self.margin(R) < 1e-3:
            return                                   # scipy is inaccurate near gimbal lock
        expected = scipy_rotation().from_matrix(R).as_euler(self.scipy_sequence)
        assert_angles_close(self.inverse(R), expected, 1e-9)

    @pytest.mark.parametrize("branch", [0, 2, -2, 0.5, "1", None])
    def test_branch_must_be_plus_or_minus_one(self, branch):
        with pytest.raises(ValueError):
            self.inverse(np.eye(3), branch=branch)

    @pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
    def test_non_finite_angles_are_an_error(self, bad):
        # nothing returns NaN silently
        with pytest.raises(ValueError):
            self.forward(0.1, bad, 0.3)
        with pytest.raises(ValueError):
            self.forward(np.array([0.1, 0.2]), np.array([0.3, bad]), 0.0)

    def test_single_matrix_gives_three_angles(self):
        A = self.inverse(self.reference(0.1, 0.2, 0.3))
        assert isinstance(A, np.ndarray) and A.shape == (3,) and A.dtype == np.float64
