"""rotlib.symbolic: the SymPy twins agree with the numeric functions; product formulas."""

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

import rotlib as rl                                   # noqa: E402
import rotlib.symbolic as rs                          # noqa: E402
from strategies import AXES, PI, ref_rot              # noqa: E402

RNG = np.random.default_rng(11)
a, b, c = sp.symbols("a b c", real=True)
kx, ky, kz = sp.symbols("k_x k_y k_z", real=True)


def evaluate(M, symbols, values):
    """The sympy matrix M at numeric values of the symbols, as a float array."""
    return np.array(sp.lambdify(symbols, M, "numpy")(*values), dtype=float)


def random_angles(n):
    return RNG.uniform(-PI, PI, n)


@pytest.mark.parametrize("axis", AXES)
def test_basic_twins_match_numeric(axis):
    M = getattr(rs, "rot" + axis)(a)
    assert isinstance(M, sp.MatrixBase) and M.shape == (3, 3)
    for t in random_angles(5):
        np.testing.assert_allclose(evaluate(M, [a], [t]), getattr(rl, "rot" + axis)(t),
                                   atol=1e-15)


@pytest.mark.parametrize("axis, sympys", [("x", "rot_ccw_axis1"), ("y", "rot_ccw_axis2"),
                                          ("z", "rot_ccw_axis3")])
def test_basic_twins_are_sympys_counterclockwise_rotations(axis, sympys):
    # and not rot_axis1/2/3, which are the transposes (passive rotations)
    twin = getattr(rs, "rot" + axis)(a)
    assert sp.simplify(twin - getattr(sp, sympys)(a)) == sp.zeros(3, 3)
    assert sp.simplify(twin - getattr(sp, sympys.replace("_ccw", ""))(a)) != sp.zeros(3, 3)


def test_exact_values_stay_exact():
    assert rs.rotx(sp.pi / 2) == sp.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    assert rs.rotz(90, degrees=True) == sp.Matrix([[0, -1, 0], [1, 0, 0], [0, 0, 1]])


@pytest.mark.parametrize("axis", AXES)
def test_degrees_twins(axis):
    M = getattr(rs, "rot" + axis)(a, degrees=True)
    for deg in RNG.uniform(-360, 360, 3):
        np.testing.assert_allclose(evaluate(M, [a], [deg]),
                                   getattr(rl, "rot" + axis)(deg, degrees=True), atol=1e-14)


@pytest.mark.parametrize("name", ["zyz_to_matrix", "rpy_to_matrix"])
def test_euler_twins_match_numeric(name):
    M = getattr(rs, name)(a, b, c)
    assert isinstance(M, sp.MatrixBase)
    for values in RNG.uniform(-PI, PI, (5, 3)):
        np.testing.assert_allclose(evaluate(M, [a, b, c], values),
                                   getattr(rl, name)(*values), atol=1e-14)


def test_axis_angle_twin_with_symbolic_unit_axis():
    M = rs.axis_angle_to_matrix(sp.Matrix([kx, ky, kz]), a)
    for _ in range(5):
        k = RNG.normal(size=3)
        k /= np.linalg.norm(k)
        theta = RNG.uniform(-PI, PI)
        np.testing.assert_allclose(evaluate(M, [kx, ky, kz, a], [*k, theta]),
                                   rl.axis_angle_to_matrix(k, theta), atol=1e-14)


def test_axis_angle_twin_normalises_a_numeric_axis():
    M = rs.axis_angle_to_matrix([1, 2, 2], a)              # |k| = 3
    for theta in random_angles(3):
        np.testing.assert_allclose(evaluate(M, [a], [theta]),
                                   rl.axis_angle_to_matrix([1, 2, 2], theta), atol=1e-14)


def test_axis_angle_twin_of_a_coordinate_axis_is_the_basic_rotation():
    assert sp.simplify(rs.axis_angle_to_matrix([0, 0, 1], a) - rs.rotz(a)) == sp.zeros(3, 3)


def random_steps(n, symbols):
    axes = RNG.choice(list(AXES), n)
    frames = RNG.choice(["current", "fixed"], n)
    return [(str(ax), s, str(fr)) for ax, s, fr in zip(axes, symbols, frames)]


@pytest.mark.parametrize("n", [1, 3, 5])
def test_compose_twin_matches_numeric(n):
    symbols = sp.symbols(f"t0:{n}", real=True)
    steps = random_steps(n, symbols)
    M = rs.compose(steps)
    for values in RNG.uniform(-PI, PI, (4, n)):
        numeric = rl.compose([(ax, v, fr) for (ax, _, fr), v in zip(steps, values)])
        np.testing.assert_allclose(evaluate(M, symbols, values), numeric, atol=1e-14)


def test_compose_twin_in_degrees_is_exact():
    M = rs.compose([("z", 90, "current"), ("x", 90, "current")], degrees=True)
    assert M == sp.Matrix([[0, 0, 1], [1, 0, 0], [0, 1, 0]])


def test_compose_twin_of_nothing_is_the_identity():
    assert rs.compose([]) == sp.eye(3)


def test_compose_twin_rejects_unknown_names():
    with pytest.raises(ValueError):
        rs.compose([("w", a, "current")])
    with pytest.raises(ValueError):
        rs.compose([("x", a, "moving")])


# --- product formula: the text's five-step example --------------------------------------------

theta, phi, alpha, beta, delta = sp.symbols("θ φ α β δ", real=True)
FIVE_STEPS = [("x", theta, "current"), ("z", phi, "current"), ("z", alpha, "fixed"),
              ("y", beta, "current"), ("x", delta, "fixed")]


def test_product_formula_of_the_text_example():
    assert str(rs.product_formula(FIVE_STEPS)) == "R_{x,δ} R_{z,α} R_{x,θ} R_{z,φ} R_{y,β}"


def test_product_formula_orders():
    assert str(rs.product_formula([("x", a, "current"), ("y", b, "current")])) == \
        "R_{x,a} R_{y,b}"
    assert str(rs.product_formula([("x", a, "fixed"), ("y", b, "fixed")])) == \
        "R_{y,b} R_{x,a}"


def test_product_formula_latex():
    latex = rs.product_formula(FIVE_STEPS)._repr_latex_()
    assert isinstance(latex, str) and latex.startswith("$") and latex.endswith("$")
    assert latex.count("R_{") == 5
    for symbol, name in zip((delta, alpha, theta, phi, beta),
                            ("delta", "alpha", "theta", "phi", "beta")):
        assert "\\" + name in latex or str(symbol) in latex


def test_product_formula_matrix_is_the_composition():
    M = rs.product_formula(FIVE_STEPS).matrix
    symbols = [theta, phi, alpha, beta, delta]
    values = RNG.uniform(-PI, PI, 5)
    expected = (ref_rot("x", values[4]) @ ref_rot("z", values[2]) @ ref_rot("x", values[0])
                @ ref_rot("z", values[1]) @ ref_rot("y", values[3]))
    np.testing.assert_allclose(evaluate(M, symbols, values), expected, atol=1e-14)
