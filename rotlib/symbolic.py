"""Symbolic twins of rotlib's forward maps, returning ``sympy.Matrix`` (needs sympy).

Same names and arguments as the numeric functions, so a lesson can derive a formula with
SymPy and check it against the numbers. Angles may be numbers, SymPy expressions or strings
(``"theta"`` becomes the symbol θ). ``sympy.rot_axis1/2/3`` are the *transposes* of the
text's R_x, R_y, R_z; these functions follow the text.

Examples
--------
>>> import sympy as sp
>>> from rotlib import symbolic as rs
>>> phi, theta, psi = sp.symbols("phi theta psi")
>>> rs.zyz_to_matrix(phi, theta, psi)[2, 2]
cos(theta)
>>> print(rs.product_formula([("x", "theta", "current"), ("z", "phi", "current"),
...                           ("z", "alpha", "fixed"), ("y", "beta", "current"),
...                           ("x", "delta", "fixed")]))
R_{x,δ} R_{z,α} R_{x,θ} R_{z,φ} R_{y,β}
"""
from typing import Any, Callable, Iterable

import sympy as sp

from .composition import product_order
from .rigid import homogeneous_order

#: a SymPy expression (SymPy ships no type information: to the checker it is Any)
Expr = Any


def _sym(value: Any) -> Expr:
    """Numbers and expressions as they are; a name such as "beta" becomes a Symbol (plain
    sympify would turn it into the beta function)."""
    if isinstance(value, str) and value.isidentifier():
        return sp.Symbol(value)
    return sp.sympify(value)


def _angle(theta: Any, degrees: bool) -> Expr:
    theta = _sym(theta)
    return theta * sp.pi / 180 if degrees else theta


def rotx(theta: Any, degrees: bool = False) -> sp.Matrix:
    """R_{x,θ} as a sympy Matrix."""
    t = _angle(theta, degrees)
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def roty(theta: Any, degrees: bool = False) -> sp.Matrix:
    """R_{y,θ} as a sympy Matrix."""
    t = _angle(theta, degrees)
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rotz(theta: Any, degrees: bool = False) -> sp.Matrix:
    """R_{z,θ} as a sympy Matrix."""
    t = _angle(theta, degrees)
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


BASIC: dict[str, Callable[[Any, bool], sp.Matrix]] = {"x": rotx, "y": roty, "z": rotz}


def compose(steps: Iterable[Any], degrees: bool = False) -> sp.Matrix:
    """Symbolic :func:`rotlib.compose`: current-frame steps post-multiply, fixed pre-multiply."""
    R = sp.eye(3)
    for axis, angle in product_order(steps):
        R = R * BASIC[axis](angle, degrees)
    return R


def zyz_to_matrix(phi: Any, theta: Any, psi: Any, degrees: bool = False) -> sp.Matrix:
    """R_ZYZ = R_{z,φ} R_{y,θ} R_{z,ψ} as a sympy Matrix (unsimplified product)."""
    return rotz(phi, degrees) * roty(theta, degrees) * rotz(psi, degrees)


def rpy_to_matrix(phi: Any, theta: Any, psi: Any, degrees: bool = False) -> sp.Matrix:
    """R = R_{z,φ} R_{y,θ} R_{x,ψ} (roll φ, pitch θ, yaw ψ in the text's naming)."""
    return rotz(phi, degrees) * roty(theta, degrees) * rotx(psi, degrees)


def axis_angle_to_matrix(k: Any, theta: Any, degrees: bool = False,
                         normalize: bool = True) -> sp.Matrix:
    """R_{k,θ} in the text's form, entries k_i k_j v_θ + c_θ δ_ij ∓ k_l s_θ, v_θ = 1 - c_θ.

    Parameters
    ----------
    k : sequence of 3
        Axis: numbers or SymPy expressions.
    theta : number, str or sympy expression
    degrees : bool
    normalize : bool
        Divide k by its length (as the numeric function does). Pass False when k is made
        of symbols that stand for a unit vector, to get the text's matrix exactly.

    Raises
    ------
    ValueError
        If k is the zero vector.
    """
    k = sp.Matrix([_sym(x) for x in k])
    if k.shape != (3, 1):
        raise ValueError(f"axis must have 3 components, got {k.shape[0]}")
    if all(x.is_zero for x in k):
        raise ValueError("axis must be non-zero: a zero vector defines no rotation axis")
    if normalize:
        k = k / sp.sqrt(k.dot(k))
    kx, ky, kz = k
    t = _angle(theta, degrees)
    c, s = sp.cos(t), sp.sin(t)
    v = 1 - c
    return sp.Matrix([
        [kx**2 * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s],
        [kx * ky * v + kz * s, ky**2 * v + c, ky * kz * v - kx * s],
        [kx * kz * v - ky * s, ky * kz * v + kx * s, kz**2 * v + c],
    ])


def _vector(v: Any, n: int, what: str) -> sp.Matrix:
    v = sp.Matrix([_sym(x) for x in v])
    if v.shape != (n, 1):
        raise ValueError(f"{what} must have {n} components, got {v.shape[0]}")
    return v


def quaternion_to_matrix(q: Any, normalize: bool = True) -> sp.Matrix:
    """R(q) for q = (w, x, y, z), scalar first: the entries 1 - 2(y² + z²), 2(xy - wz), ...

    With ``normalize`` (as the numeric function) q is divided by its length; pass False when
    the symbols stand for a unit quaternion, to get the textbook matrix.

    Raises
    ------
    ValueError
        If q is the zero quaternion.
    """
    q = _vector(q, 4, "quaternion")
    if all(c.is_zero for c in q):
        raise ValueError("quaternion must be non-zero: the zero quaternion is no rotation")
    w, x, y, z = q
    s = 2 / q.dot(q) if normalize else 2
    return sp.Matrix([
        [1 - s * (y**2 + z**2), s * (x * y - w * z), s * (x * z + w * y)],
        [s * (x * y + w * z), 1 - s * (x**2 + z**2), s * (y * z - w * x)],
        [s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x**2 + y**2)],
    ])


def quaternion_multiply(p: Any, q: Any) -> sp.Matrix:
    """The Hamilton product p q as a 4-component sympy Matrix (scalar first)."""
    pw, px, py, pz = _vector(p, 4, "quaternion p")
    qw, qx, qy, qz = _vector(q, 4, "quaternion q")
    return sp.Matrix([pw * qw - px * qx - py * qy - pz * qz,
                      pw * qx + px * qw + py * qz - pz * qy,
                      pw * qy - px * qz + py * qw + pz * qx,
                      pw * qz + px * qy - py * qx + pz * qw])


def skew(w: Any) -> sp.Matrix:
    """[w]_x, with [w]_x v = w × v."""
    x, y, z = _vector(w, 3, "vector")
    return sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def rotvec_to_matrix(w: Any) -> sp.Matrix:
    """exp([w]_x) in closed form: I + sin θ/θ [w]_x + (1 - cos θ)/θ² [w]_x², θ = |w|.

    For w = θ k with k a unit vector of symbols, this is R_{k,θ} of the text (lesson 07
    checks it against the series of the exponential).
    """
    w = _vector(w, 3, "rotation vector")
    theta = sp.sqrt(w.dot(w))
    if theta.is_zero:
        return sp.eye(3)
    W = skew(w)
    return sp.eye(3) + sp.sin(theta) / theta * W + (1 - sp.cos(theta)) / theta**2 * W * W


class ProductFormula:
    """A step sequence written as the product of basic rotations it amounts to.

    ``str()`` gives ``R_{x,δ} R_{z,α} ...``, ``_repr_latex_`` the LaTeX for notebooks,
    ``factors`` the ``(axis, angle)`` list in multiplication order, ``matrix`` the product.
    """

    def __init__(self, steps: Iterable[Any], degrees: bool = False) -> None:
        self.degrees = degrees
        self.factors = [(axis, _sym(angle)) for axis, angle in product_order(steps)]

    def _angle_text(self, angle: Expr, render: Callable[[Expr], str]) -> str:
        return render(angle) + ("°" if self.degrees else "")

    def __str__(self) -> str:
        return " ".join(f"R_{{{a},{self._angle_text(t, lambda e: sp.pretty(e, use_unicode=True))}}}"
                        for a, t in self.factors)

    def latex(self) -> str:
        """The product as LaTeX, without dollar signs."""
        deg = "^\\circ" if self.degrees else ""
        return " ".join(f"R_{{{a},{sp.latex(t)}{deg}}}" for a, t in self.factors)

    def _repr_latex_(self) -> str:
        return f"${self.latex()}$"

    def __repr__(self) -> str:
        return f"ProductFormula({self})"

    @property
    def matrix(self) -> sp.Matrix:
        """The product as a sympy Matrix."""
        R = sp.eye(3)
        for axis, angle in self.factors:
            R = R * BASIC[axis](angle, self.degrees)
        return R


def product_formula(steps: Iterable[Any], degrees: bool = False) -> ProductFormula:
    """The product formula of a step sequence: see :class:`ProductFormula`."""
    return ProductFormula(steps, degrees)


# ---- rigid motions: the text's H = [[R, d], [0, 1]], Rot_{x,a} and Trans_{x,a} ----


def homogeneous(R: Any, d: Any) -> sp.Matrix:
    """H = [[R, d], [0, 1]] as a 4x4 sympy Matrix (R 3x3, d three entries).

    Examples
    --------
    >>> import sympy as sp
    >>> from rotlib import symbolic as rs
    >>> rs.homogeneous(rs.rotz("theta"), ["a", 0, 0])[:, 3].T
    Matrix([[a, 0, 0, 1]])
    """
    R = sp.Matrix(R)
    if R.shape != (3, 3):
        raise ValueError(f"R must be 3x3, got {R.shape[0]}x{R.shape[1]}")
    d = _vector(d, 3, "translation d")
    return sp.Matrix.vstack(sp.Matrix.hstack(R, d), sp.Matrix([[0, 0, 0, 1]]))


def homogeneous_parts(H: Any) -> tuple[sp.Matrix, sp.Matrix]:
    """(R, d) of H = [[R, d], [0, 1]]: the upper-left 3x3 block and the last column's top."""
    H = sp.Matrix(H)
    if H.shape != (4, 4):
        raise ValueError(f"H must be 4x4, got {H.shape[0]}x{H.shape[1]}")
    return H[:3, :3], H[:3, 3]


def inverse_homogeneous(H: Any) -> sp.Matrix:
    """[[R^T, -R^T d], [0, 1]], the inverse of H = [[R, d], [0, 1]] (no general inverse).

    Examples
    --------
    >>> from rotlib import symbolic as rs
    >>> H = rs.homogeneous(rs.rotx("alpha"), ["a", "b", "c"])
    >>> (rs.inverse_homogeneous(H) * H).applyfunc(lambda e: e.trigsimp()) == rs.sp.eye(4)
    True
    """
    R, d = homogeneous_parts(H)
    return homogeneous(R.T, -R.T * d)


def homogeneous_rotation(axis: str, theta: Any, degrees: bool = False) -> sp.Matrix:
    """The text's Rot_{axis,θ}: R_{axis,θ} and no translation."""
    if axis not in BASIC:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', got {axis!r}")
    return homogeneous(BASIC[axis](theta, degrees), [0, 0, 0])


def homogeneous_translation(axis: str, distance: Any) -> sp.Matrix:
    """The text's Trans_{axis,a}: a translation by ``distance`` along ``axis``."""
    if axis not in BASIC:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', got {axis!r}")
    d = [0, 0, 0]
    d["xyz".index(axis)] = _sym(distance)
    return homogeneous(sp.eye(3), d)


def compose_homogeneous(steps: Iterable[Any], degrees: bool = False) -> sp.Matrix:
    """Symbolic :func:`rotlib.compose_homogeneous`: steps (kind, axis, value, frame), a
    current-frame step post-multiplies, a fixed-frame step pre-multiplies."""
    H = sp.eye(4)
    for kind, axis, value in homogeneous_order(steps):
        H = H * (homogeneous_rotation(axis, value, degrees) if kind == "rot"
                 else homogeneous_translation(axis, value))
    return H


def transform_points(H: Any, p: Any) -> sp.Matrix:
    """R p + d, the point p (three entries) moved by H, as a 3-entry sympy Matrix."""
    R, d = homogeneous_parts(H)
    return R * _vector(p, 3, "point p") + d


def transform_vectors(H: Any, v: Any) -> sp.Matrix:
    """R v, the free vector v (three entries) under H: the translation does not act."""
    R, _ = homogeneous_parts(H)
    return R * _vector(v, 3, "vector v")
