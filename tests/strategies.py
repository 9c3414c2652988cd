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
