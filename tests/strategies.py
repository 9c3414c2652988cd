"""Rotations for the tests of rotlib: reference maps, strategies, seeded batches, shared laws.

The reference maps are plain numpy transcriptions of the text's matrices (R_x, R_y, R_z,
Rodrigues' formula, the unit-quaternion matrix), written independently of rotlib, so that the
tests compare rotlib with something it did not compute itself.

The sets of rotations, as hypothesis strategies (single matrices, shrinkable) and as seeded
batches (thousands of matrices per set, one vectorised call per test):

- uniform: from random unit quaternions;
- near-singular: ZYZ theta within 1e-16..1e-6 of 0 and pi (both signs), RPY pitch within that
  of +-pi/2, axis-angle theta within 1e-12 of 0 and pi;
- exact singular: built in floating point at theta = 0, pi (ZYZ), +-pi/2 (RPY), the 24 signed
  permutation rotations (entries 0 and +-1 exactly);
- notebook: products of several basic rotations, so every entry carries rounding noise,
  including products that land near a singularity (Ry(a) Ry(theta - a)).
"""

import functools
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

PI = np.pi
AXES = ("x", "y", "z")

# ---------------------------------------------------------------------------------------------
# Reference maps (text's definitions, numpy only, broadcasting over leading dimensions)
# ---------------------------------------------------------------------------------------------


def ref_rot(axis, angle):
    """The text's basic rotation R_{axis,angle}; an angle array of shape S gives S+(3, 3)."""
    t = np.asarray(angle, dtype=float)
    c, s, o, z = np.cos(t), np.sin(t), np.ones_like(t), np.zeros_like(t)
    rows = {
        "x": [[o, z, z], [z, c, -s], [z, s, c]],
        "y": [[c, z, s], [z, o, z], [-s, z, c]],
        "z": [[c, -s, z], [s, c, z], [z, z, o]],
    }[axis]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def ref_product(*factors):
    """Matrix product of the factors, left to right."""
    return functools.reduce(np.matmul, factors)


def ref_zyz(phi, theta, psi):
    """R_{z,phi} R_{y,theta} R_{z,psi}."""
    return ref_product(ref_rot("z", phi), ref_rot("y", theta), ref_rot("z", psi))


def ref_rpy(phi, theta, psi):
    """R_{z,phi} R_{y,theta} R_{x,psi} (roll phi, pitch theta, yaw psi)."""
    return ref_product(ref_rot("z", phi), ref_rot("y", theta), ref_rot("x", psi))


def skew(k):
    """The cross-product matrix S(k), with S(k) v = k x v."""
    k = np.asarray(k, dtype=float)
    x, y, z = k[..., 0], k[..., 1], k[..., 2]
    o = np.zeros_like(x)
    rows = [[o, -z, y], [z, o, -x], [-y, x, o]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def ref_axis_angle(k, theta):
    """Rodrigues: I + sin(theta) S(k) + (1 - cos theta) S(k)^2, k normalised first.

    1 - cos(theta) is written 2 sin^2(theta/2) so that it keeps its digits at tiny theta.
    """
    k = np.asarray(k, dtype=float)
    K = skew(k / np.linalg.norm(k, axis=-1, keepdims=True))
    t = np.asarray(theta, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(t) * K + 2.0 * np.sin(t / 2) ** 2 * (K @ K)


def ref_quaternion(q):
    """Rotation matrix of the quaternion q = (w, x, y, z), normalised first."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def svd_nearest(M):
    """The special-orthogonal Procrustes answer U diag(1, 1, det(U V^T)) V^T."""
    U, _, Vt = np.linalg.svd(M)
    U[..., :, 2] *= np.sign(np.linalg.det(U @ Vt))[..., None]
    return U @ Vt


def well_conditioned(rng, n, signs=(1.0, 1.0, 1.0), noise=0.0):
    """Matrices P diag(s) Q with rotations P, Q and singular values in [2.2, 3], [1.2, 2],
    [0.3, 1] (times signs): well apart, a well-conditioned nearest rotation."""
    P, Q = (ref_rot("z", rng.uniform(-3, 3, n)) @ ref_rot("y", rng.uniform(-3, 3, n))
            @ ref_rot("z", rng.uniform(-3, 3, n)) for _ in range(2))
    s = rng.uniform([2.2, 1.2, 0.3], [3.0, 2.0, 1.0], (n, 3)) * np.array(signs)
    M = P * s[:, None, :] @ Q
    return M + noise * rng.normal(size=M.shape)


def frobenius(A, B):
    """Frobenius norm of A - B over the last two axes."""
    return np.linalg.norm(np.asarray(A) - np.asarray(B), axis=(-2, -1))


def wrap(angle):
    """Angle difference folded into [-pi, pi), for comparing angles modulo 2 pi."""
    return (np.asarray(angle) + PI) % (2 * PI) - PI


def zyz_margin(R):
    """hypot(r13, r23): |sin theta| of ZYZ, zero exactly at the ZYZ singular set."""
    return np.hypot(R[..., 0, 2], R[..., 1, 2])


def rpy_margin(R):
    """hypot(r11, r21): |cos theta| of RPY, zero exactly at the RPY singular set."""
    return np.hypot(R[..., 0, 0], R[..., 1, 0])


def cube_rotations():
    """The 24 rotations of the cube: signed permutation matrices of determinant +1."""
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            M = np.zeros((3, 3))
            M[range(3), perm] = signs
            if np.linalg.det(M) > 0:
                mats.append(M)
    return np.array(mats)


# ---------------------------------------------------------------------------------------------
# Hypothesis strategies
# ---------------------------------------------------------------------------------------------

angles = st.floats(-PI, PI)
signs = st.sampled_from([-1.0, 1.0])


def tiny(lo_exp, hi_exp):
    """Positive floats 10**e with e uniform in [lo_exp, hi_exp]."""
    return st.floats(lo_exp, hi_exp).map(lambda e: 10.0**e)


@st.composite
def unit_vectors(draw):
    """Unit 3-vectors (direction from a box, rejecting short ones)."""
    v = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    n = np.linalg.norm(v)
    if n < 0.1:
        v, n = np.array([0.0, 0.0, 1.0]), 1.0
    return v / n


@st.composite
def quaternion_rotations(draw):
    """Rotations from unit quaternions (close to uniform on SO(3))."""
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    return ref_quaternion(q)


zyz_rotations = st.tuples(angles, angles, angles).map(lambda a: ref_zyz(*a))
rpy_rotations = st.tuples(angles, angles, angles).map(lambda a: ref_rpy(*a))


@st.composite
def notebook_matrices(draw, min_factors=3, max_factors=7):
    """Products of basic rotations about random axes: rounding noise in every entry."""
    steps = draw(st.lists(st.tuples(st.sampled_from(AXES), angles),
                          min_size=min_factors, max_size=max_factors))
    return ref_product(*[ref_rot(a, t) for a, t in steps])


@st.composite
def near(draw, centres, lo_exp=-16, hi_exp=-6):
    """An angle within 10**lo_exp .. 10**hi_exp of one of the centres, either side."""
    return draw(st.sampled_from(centres)) + draw(signs) * draw(tiny(lo_exp, hi_exp))


ZYZ_SINGULAR = (0.0, PI)
RPY_SINGULAR = (PI / 2, -PI / 2)


@st.composite
def zyz_near_singular_angles(draw):
    """(phi, theta, psi) with theta within 1e-16..1e-6 of 0 or pi, both sides."""
    return draw(angles), draw(near(ZYZ_SINGULAR)), draw(angles)


@st.composite
def rpy_near_singular_angles(draw):
    """(phi, theta, psi) with pitch theta within 1e-16..1e-6 of +-pi/2, both sides."""
    return draw(angles), draw(near(RPY_SINGULAR)), draw(angles)


@st.composite
def axis_angle_near_singular(draw):
    """(k, theta): theta within 1e-12 of 0 (down to 1e-30) or of pi (down to below an ulp)."""
    k = draw(unit_vectors())
    if draw(st.booleans()):
        return k, draw(tiny(-30, -12))
    return k, PI - draw(tiny(-18, -12))


#: the singular test's threshold (rotlib.SINGULAR_TOL), written out: hypot(r13, r23) for ZYZ,
#: hypot(r11, r21) for RPY
THRESHOLD = 1e-15


def at_threshold():
    """|sin θ| (ZYZ) or |cos θ| (RPY) within 1e-15 of the singular threshold, either side
    (0 .. 2e-15), the threshold itself and its neighbours included."""
    edges = [THRESHOLD, np.nextafter(THRESHOLD, 0), np.nextafter(THRESHOLD, 1), 0.0, 9e-16]
    return st.one_of(st.sampled_from(edges), st.floats(0.0, 2 * THRESHOLD))


@st.composite
def rotation_vectors(draw, max_norm=1e300):
    """Rotation vectors of any finite size: a direction times 10**e, e up to log10(max_norm),
    and vectors with one huge and two tiny components."""
    k = draw(unit_vectors())
    size = 10.0 ** draw(st.floats(-300, np.log10(max_norm)))
    w = k * size
    if draw(st.booleans()):
        w[1:] *= 10.0 ** -draw(st.floats(0, 300))
    return w


@st.composite
def notebook_near_singular(draw, outer="z", centres=ZYZ_SINGULAR, last="z"):
    """R_{outer,phi} R_{y,a} R_{y,theta-a} R_{last,psi}: near-singular with noise everywhere."""
    phi, a, psi = draw(angles), draw(angles), draw(angles)
    theta = draw(near(centres, -17, -6))
    return ref_product(ref_rot(outer, phi), ref_rot("y", a), ref_rot("y", theta - a),
                       ref_rot(last, psi))


@st.composite
def exact_singular(draw):
    """Matrices exactly on a singular set, as floating point builds them."""
    phi, psi, k = draw(angles), draw(angles), draw(unit_vectors())
    return draw(st.sampled_from([
        ref_zyz(phi, 0.0, psi), ref_zyz(phi, PI, psi), ref_zyz(phi, -PI, psi),
        ref_rpy(phi, PI / 2, psi), ref_rpy(phi, -PI / 2, psi),
        ref_axis_angle(k, PI), ref_axis_angle(k, 0.0),
        ref_rot("x", PI), ref_rot("y", PI), ref_rot("z", PI / 2), np.eye(3),
    ] + list(cube_rotations())))


rotations = st.one_of(quaternion_rotations(), zyz_rotations, rpy_rotations, notebook_matrices())

adversarial = st.one_of(
    zyz_near_singular_angles().map(lambda a: ref_zyz(*a)),
    rpy_near_singular_angles().map(lambda a: ref_rpy(*a)),
    axis_angle_near_singular().map(lambda ka: ref_axis_angle(*ka)),
    notebook_near_singular(),
    notebook_near_singular("z", RPY_SINGULAR, "x"),
    exact_singular(),
)

#: every set: the round trips of every parameterisation must hold on all of them
any_rotation = st.one_of(rotations, adversarial)


@st.composite
def rotation_batches(draw, shape):
    """An array of shape `shape` + (3, 3) of rotations drawn from every set."""
    n = int(np.prod(shape, dtype=int))
    mats = draw(st.lists(any_rotation, min_size=n, max_size=n))
    return np.array(mats).reshape(tuple(shape) + (3, 3))


# ---------------------------------------------------------------------------------------------
# Seeded batches: thousands per set, for vectorised tests and the benchmark
# ---------------------------------------------------------------------------------------------


def _near(rng, n, centres, lo_exp=-16, hi_exp=-6):
    """n angles within 10**lo_exp .. 10**hi_exp of the centres, either side."""
    offset = 10.0 ** rng.uniform(lo_exp, hi_exp, n)
    return rng.choice(centres, n) + rng.choice([-1.0, 1.0], n) * offset


def _uniform_angles(rng, n, count=3):
    return rng.uniform(-PI, PI, (count, n))


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_axis_rotations(rng, n):
    """n basic rotations, each about its own random axis by a random angle."""
    t = rng.uniform(-PI, PI, n)
    each_axis = np.stack([ref_rot(a, t) for a in AXES])
    return each_axis[rng.integers(3, size=n), np.arange(n)]


def _notebook(rng, n, factors=5):
    return ref_product(*[_random_axis_rotations(rng, n) for _ in range(factors)])


def _exact_singular(rng, n):
    phi, psi = _uniform_angles(rng, n, 2)
    theta_zyz = rng.choice([0.0, PI, -PI], n)
    theta_rpy = rng.choice([PI / 2, -PI / 2], n)
    k = _unit(rng, n)
    built = np.concatenate([ref_zyz(phi, theta_zyz, psi), ref_rpy(phi, theta_rpy, psi),
                            ref_axis_angle(k, PI)])
    return np.concatenate([cube_rotations(), built[rng.permutation(len(built))]])[:n]


def sample_sets(n=2000, seed=2026):
    """Seeded batches of n rotations (shape (n, 3, 3)) per named set."""
    rng = np.random.default_rng(seed)
    phi, psi = _uniform_angles(rng, n, 2)
    k = _unit(rng, n)
    noisy_a = rng.uniform(-PI, PI, n)

    def noisy_singular(outer, centres, last):
        theta = _near(rng, n, centres, -17, -6)
        return ref_product(ref_rot(outer, phi), ref_rot("y", noisy_a),
                           ref_rot("y", theta - noisy_a), ref_rot(last, psi))

    return {
        "uniform": ref_quaternion(rng.normal(size=(n, 4))),
        "zyz theta~0": ref_zyz(phi, _near(rng, n, [0.0]), psi),
        "zyz theta~pi": ref_zyz(phi, _near(rng, n, [PI]), psi),
        "rpy pitch~+pi/2": ref_rpy(phi, _near(rng, n, [PI / 2]), psi),
        "rpy pitch~-pi/2": ref_rpy(phi, _near(rng, n, [-PI / 2]), psi),
        "axis-angle theta~0": ref_axis_angle(k, 10.0 ** rng.uniform(-30, -12, n)),
        "axis-angle theta~pi": ref_axis_angle(k, PI - 10.0 ** rng.uniform(-18, -12, n)),
        "exact singular": _exact_singular(rng, n),
        "notebook": _notebook(rng, n),
        "notebook zyz~singular": noisy_singular("z", ZYZ_SINGULAR, "z"),
        "notebook rpy~singular": noisy_singular("z", RPY_SINGULAR, "x"),
    }


SET_NAMES = tuple(sample_sets(n=1))


# ---------------------------------------------------------------------------------------------
# Shared checks and the laws every Euler-type parameterisation obeys
# ---------------------------------------------------------------------------------------------

ROUND_TRIP_TOL = 1e-14       # Frobenius, the contract's accuracy
SINGULAR_TOL = 1e-15         # hypot at most this: singular (the contract's definition)
BRANCHES = (1, -1)


def assert_small(err, R, tol=ROUND_TRIP_TOL, what="round trip"):
    """Every entry of err at most tol; the message shows the worst input matrix."""
    err = np.asarray(err)
    worst = np.unravel_index(np.argmax(err), err.shape) if err.ndim else ()
    assert err.max() <= tol, (
        f"{what}: error {err.max():.3g} > {tol:g} for R =\n{np.asarray(R)[worst]!r}")


def assert_in_range(x, lo, hi, what, slack=1e-15):
    """lo <= x <= hi (to within slack, for the ulp of pi)."""
    x = np.asarray(x)
    assert np.all((x >= lo - slack) & (x <= hi + slack)), (
        f"{what} outside [{lo:.17g}, {hi:.17g}]: {x[(x < lo - slack) | (x > hi + slack)]}")


def assert_angles_close(a, b, atol):
    """Angles equal modulo 2 pi, to within atol."""
    diff = np.abs(wrap(np.asarray(a) - np.asarray(b)))
    assert np.all(diff <= atol), f"angles differ by {diff.max():.3g}: {a} vs {b}"


def scipy_rotation():
    """scipy's Rotation class, or skip the test (scipy is a benchmark-only dependency)."""
    return pytest.importorskip("scipy.spatial.transform").Rotation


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
    scipy_sequence = None      # scipy's name of the convention (see DESIGN.md, traps)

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
