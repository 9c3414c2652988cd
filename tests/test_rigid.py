"""Rigid motions: H = [[R, d], [0, 1]], its inverse, points vs free vectors, the basic
transformations Rot and Trans, and their composition about the current and the fixed frame.

The reference here is written from the text's definitions with plain numpy (a 4x4 built by
hand, np.linalg.inv as an independent inverse), never from rotlib.rigid itself.
"""
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import rotlib as rl
from rotlib import symbolic as rs
from strategies import AXES, angles, quaternion_rotations, ref_rot

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

FRAMES = ("current", "fixed")
coordinates = st.floats(-10, 10)
vectors = st.lists(coordinates, min_size=3, max_size=3).map(np.array)


@st.composite
def transforms(draw):
    """A homogeneous transformation built by hand from a rotation and a translation."""
    H = np.eye(4)
    H[:3, :3] = draw(quaternion_rotations())
    H[:3, 3] = draw(vectors)
    return H


def ref_trans(axis, a):
    """Trans_{axis,a} by hand."""
    H = np.eye(4)
    H["xyz".index(axis), 3] = a
    return H


def ref_rot4(axis, t):
    """Rot_{axis,t} by hand."""
    H = np.eye(4)
    H[:3, :3] = ref_rot(axis, t)
    return H


steps_lists = st.lists(st.one_of(
    st.tuples(st.just("rot"), st.sampled_from(AXES), angles, st.sampled_from(FRAMES)),
    st.tuples(st.just("trans"), st.sampled_from(AXES), coordinates, st.sampled_from(FRAMES))),
    max_size=6)


def reference_compose(steps):
    H = np.eye(4)
    for kind, axis, value, frame in steps:
        B = ref_rot4(axis, value) if kind == "rot" else ref_trans(axis, value)
        H = H @ B if frame == "current" else B @ H
    return H


@given(H=transforms())
def test_parts_round_trip(H):
    R, d = rl.homogeneous_parts(H)
    assert np.array_equal(rl.homogeneous(R, d), H)
    assert rl.is_homogeneous(H)


@given(H=transforms(), p=vectors)
def test_points_are_moved_by_rotation_and_translation(H, p):
    expected = (H @ np.append(p, 1.0))[:3]                 # P' = H (p, 1)
    assert np.allclose(rl.transform_points(H, p), expected, atol=1e-12)


@given(H=transforms(), v=vectors)
def test_free_vectors_ignore_the_translation(H, v):
    expected = (H @ np.append(v, 0.0))[:3]                 # V' = H (v, 0)
    assert np.allclose(rl.transform_vectors(H, v), expected, atol=1e-12)


@given(H=transforms(), p=vectors, q=vectors)
def test_difference_of_points_is_a_free_vector(H, p, q):
    moved = rl.transform_points(H, p) - rl.transform_points(H, q)
    assert np.allclose(moved, rl.transform_vectors(H, p - q), atol=1e-10)


@given(H=transforms())
def test_inverse_is_the_inverse(H):
    inv = rl.inverse_homogeneous(H)
    assert np.allclose(inv, np.linalg.inv(H), atol=1e-10)
    assert np.array_equal(inv[3], [0.0, 0.0, 0.0, 1.0])   # exact structure, not a general inverse
    assert np.allclose(inv @ H, np.eye(4), atol=1e-12)


@given(H=transforms())
def test_minus_d_is_not_the_inverse(H):
    wrong = np.eye(4)
    wrong[:3, :3], wrong[:3, 3] = H[:3, :3].T, -H[:3, 3]
    right = rl.inverse_homogeneous(H)
    # -d is right only when R^T d = d (d on the axis, or R = I)
    same = np.allclose(H[:3, :3].T @ H[:3, 3], H[:3, 3], atol=1e-9)
    assert np.allclose(wrong, right, atol=1e-9) == same


@given(A=transforms(), B=transforms(), C=transforms(), p=vectors)
def test_group_law(A, B, C, p):
    assert rl.is_homogeneous(A @ B)                                    # closed
    assert np.allclose((A @ B) @ C, A @ (B @ C), atol=1e-9)            # associative
    assert np.allclose(rl.inverse_homogeneous(A @ B),                  # (AB)^-1 = B^-1 A^-1
                       rl.inverse_homogeneous(B) @ rl.inverse_homogeneous(A), atol=1e-9)
    assert np.allclose(rl.transform_points(A @ B, p),                  # composition of motions
                       rl.transform_points(A, rl.transform_points(B, p)), atol=1e-9)


@given(steps=steps_lists)
def test_composition_law(steps):
    assert np.allclose(rl.compose_homogeneous(steps), reference_compose(steps), atol=1e-9)


@given(steps=st.lists(st.tuples(st.sampled_from(AXES), angles, st.sampled_from(FRAMES)),
                      max_size=5))
def test_rotations_only_agree_with_compose(steps):
    H = rl.compose_homogeneous([("rot", a, t, f) for a, t, f in steps])
    assert np.allclose(H[:3, :3], rl.compose(steps), atol=1e-12)
    assert np.array_equal(H[:3, 3], np.zeros(3))


def test_degrees_apply_to_angles_only():
    H = rl.compose_homogeneous([("rot", "z", 90, "current"), ("trans", "x", 2.0, "current")],
                               degrees=True)
    assert np.allclose(H, ref_rot4("z", np.pi / 2) @ ref_trans("x", 2.0))


def test_order_of_rotation_and_translation_matters():
    turn_then_move = rl.compose_homogeneous([("rot", "z", np.pi / 2, "current"),
                                             ("trans", "x", 1.0, "current")])
    move_then_turn = rl.compose_homogeneous([("trans", "x", 1.0, "current"),
                                             ("rot", "z", np.pi / 2, "current")])
    assert np.allclose(turn_then_move[:3, 3], [0.0, 1.0, 0.0])   # along the turned x axis
    assert np.allclose(move_then_turn[:3, 3], [1.0, 0.0, 0.0])
    assert np.allclose(turn_then_move[:3, :3], move_then_turn[:3, :3])


@settings(max_examples=20)
@given(st.lists(transforms(), min_size=6, max_size=6), st.lists(vectors, min_size=6, max_size=6))
def test_batch_equals_single_rows(Hs, ps):
    H = np.array(Hs).reshape(2, 3, 4, 4)
    p = np.array(ps).reshape(2, 3, 3)
    inv, pts = rl.inverse_homogeneous(H), rl.transform_points(H, p)
    vec, ok = rl.transform_vectors(H, p), rl.is_homogeneous(H)
    R, d = rl.homogeneous_parts(H)
    assert ok.shape == (2, 3) and ok.all()
    for i in range(2):
        for j in range(3):
            assert np.array_equal(inv[i, j], rl.inverse_homogeneous(H[i, j]))
            assert np.allclose(pts[i, j], rl.transform_points(H[i, j], p[i, j]), atol=1e-12)
            assert np.allclose(vec[i, j], rl.transform_vectors(H[i, j], p[i, j]), atol=1e-12)
            assert np.array_equal(rl.homogeneous(R[i, j], d[i, j]), H[i, j])


def test_broadcasting_of_points_and_values():
    H = rl.homogeneous(rl.rotz(0.3), [1.0, 2.0, 3.0])
    p = np.arange(12.0).reshape(4, 3)
    assert rl.transform_points(H, p).shape == (4, 3)
    assert rl.homogeneous_rotation("y", np.zeros((2, 5))).shape == (2, 5, 4, 4)
    assert rl.homogeneous_translation("z", [1.0, 2.0]).shape == (2, 4, 4)
    H2 = rl.compose_homogeneous([("rot", "x", [0.1, 0.2, 0.3], "fixed"),
                                 ("trans", "y", 2.0, "current")])
    assert H2.shape == (3, 4, 4)
    assert np.allclose(H2[1], ref_rot4("x", 0.2) @ ref_trans("y", 2.0))
    assert rl.homogeneous(rl.rotx([0.1, 0.2]), np.zeros((3, 1, 3))).shape == (3, 2, 4, 4)


def test_is_homogeneous_never_raises():
    bottom = np.eye(4)
    bottom[3, 0] = 0.5
    reflection = np.diag([1.0, 1.0, -1.0, 1.0])
    nan = np.eye(4)
    nan[0, 3] = np.nan
    for bad in (bottom, reflection, nan, 2 * np.eye(4), np.eye(3), "text", None,
                np.eye(4) * 1j, [[1, 2], [3]]):
        assert rl.is_homogeneous(bad) is False or not rl.is_homogeneous(bad).any()
    assert rl.is_homogeneous(np.stack([np.eye(4), nan, bottom])).tolist() == [True, False, False]
    almost = np.eye(4)
    almost[3, 3] = 1 + 1e-12
    assert rl.is_homogeneous(almost) and not rl.is_homogeneous(almost, tol=1e-14)


BAD = [   # (function, input, error class, words of the message)
    (rl.inverse_homogeneous, np.eye(3), rl.NotAHomogeneousTransformError,
     ["expected shape (4, 4) or (..., 4, 4), got (3, 3)"]),
    (rl.inverse_homogeneous, np.diag([1.0, 1.0, 1.0, 2.0]), rl.NotAHomogeneousTransformError,
     ["bottom row is not [0, 0, 0, 1]", "max deviation 1"]),
    (rl.transform_points, np.diag([2.0, 1.0, 1.0, 1.0]), rl.NotAHomogeneousTransformError,
     ["upper-left 3x3 block", "not orthonormal", "= 3"]),
    (rl.transform_vectors, np.diag([1.0, 1.0, -1.0, 1.0]), rl.NotAHomogeneousTransformError,
     ["determinant is -1", "reflection"]),
    (rl.homogeneous_parts, np.full((2, 4, 4), np.nan), rl.NotAHomogeneousTransformError,
     ["non-finite", "at index (0,)", "16 of 16"]),
    (rl.inverse_homogeneous, np.stack([np.eye(4), np.diag([1.0, 1, 1, 3])]),
     rl.NotAHomogeneousTransformError, ["at index (1,)", "bottom row"]),
    (rl.inverse_homogeneous, np.eye(4) * (1 + 0j), TypeError, ["complex"]),
]


@pytest.mark.parametrize("f, H, error, words", BAD, ids=range(len(BAD)))
def test_bad_transforms_are_named(f, H, error, words):
    args = (H,) if f in (rl.inverse_homogeneous, rl.homogeneous_parts) else (H, [1.0, 2.0, 3.0])
    with pytest.raises(error) as info:
        f(*args)
    assert isinstance(info.value, ValueError)
    for word in words:
        assert word in str(info.value), (word, str(info.value))


def test_bad_parts_are_named():
    with pytest.raises(rl.NotARotationError, match="not orthonormal"):
        rl.homogeneous(2 * np.eye(3), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"translation d must have shape \(3,\)"):
        rl.homogeneous(np.eye(3), [1.0, 2.0])
    with pytest.raises(ValueError, match="translation d must be finite"):
        rl.homogeneous(np.eye(3), [1.0, np.inf, 0.0])
    with pytest.raises(ValueError, match=r"points p must have shape"):
        rl.transform_points(np.eye(4), [1.0, 2.0, 3.0, 1.0])
    with pytest.raises(ValueError, match="do not broadcast"):
        rl.transform_points(np.stack([np.eye(4)] * 2), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="axis must be one of"):
        rl.homogeneous_translation("w", 1.0)
    with pytest.raises(ValueError, match="distance must be finite"):
        rl.homogeneous_translation("x", np.nan)
    with pytest.raises(ValueError, match="step 2: kind must be 'rot' or 'trans'"):
        rl.compose_homogeneous([("rot", "x", 1.0, "fixed"), ("shift", "x", 1.0, "fixed")])
    with pytest.raises(ValueError, match="step 1: frame must be 'current' or 'fixed'"):
        rl.compose_homogeneous([("trans", "x", 1.0, "world")])
    with pytest.raises(ValueError, match=r"step 1: expected \(kind, axis, value, frame\)"):
        rl.compose_homogeneous([("x", 1.0, "fixed")])
    with pytest.raises(ValueError, match="got a string"):
        rl.compose_homogeneous("rot")


# ---- the symbolic twins, checked against the numbers ----

def numeric(M, values):
    return np.array(M.subs(values).evalf(), dtype=float)


SYMBOLIC_STEPS = [("rot", "x", "alpha", "current"), ("trans", "x", "b", "current"),
                  ("trans", "z", "d", "fixed"), ("rot", "z", "theta", "fixed")]
VALUES = {"alpha": 0.4, "b": 1.5, "d": -0.7, "theta": 2.1}


def test_symbolic_compose_matches_numeric():
    H = rs.compose_homogeneous(SYMBOLIC_STEPS)
    values = {sp.Symbol(k): v for k, v in VALUES.items()}
    steps = [(k, a, VALUES[v], f) for k, a, v, f in SYMBOLIC_STEPS]
    assert np.allclose(numeric(H, values), rl.compose_homogeneous(steps), atol=1e-12)
    assert np.allclose(numeric(rs.compose_homogeneous([("rot", "y", 30, "fixed")], True), {}),
                       rl.compose_homogeneous([("rot", "y", 30, "fixed")], True), atol=1e-12)


def test_symbolic_twins_match_numeric():
    a, b, c, t = sp.symbols("a b c t")
    values = {a: 0.3, b: -1.2, c: 2.0, t: 0.8}
    H = rs.homogeneous(rs.roty(t), [a, b, c])
    Hn = rl.homogeneous(rl.roty(0.8), [0.3, -1.2, 2.0])
    assert np.allclose(numeric(H, values), Hn)
    assert np.allclose(numeric(rs.inverse_homogeneous(H), values), rl.inverse_homogeneous(Hn))
    p = [1.0, 2.0, -3.0]
    assert np.allclose(numeric(rs.transform_points(H, p), values).ravel(),
                       rl.transform_points(Hn, p))
    assert np.allclose(numeric(rs.transform_vectors(H, p), values).ravel(),
                       rl.transform_vectors(Hn, p))
    for axis in AXES:
        assert np.allclose(numeric(rs.homogeneous_rotation(axis, t), values),
                           rl.homogeneous_rotation(axis, 0.8))
        assert np.allclose(numeric(rs.homogeneous_translation(axis, a), values),
                           rl.homogeneous_translation(axis, 0.3))
    R, d = rs.homogeneous_parts(H)
    assert R == rs.roty(t) and list(d) == [a, b, c]


def test_symbolic_inverse_is_exact():
    H = rs.homogeneous(rs.rotz("phi") * rs.rotx("psi"), ["a", "b", "c"])
    product = (rs.inverse_homogeneous(H) * H).applyfunc(lambda e: sp.trigsimp(sp.expand(e)))
    assert product == sp.eye(4)
