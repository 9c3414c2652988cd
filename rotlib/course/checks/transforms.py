"""Checkers of lesson 08 and the transforms set: points in two frames, homogeneous
transformations, their inverse.

The problem data are rotation ``steps`` (as ``rl.compose``) with a translation ``d``, or
``steps`` of basic transformations (as ``rl.compose_homogeneous``). The classic mistakes
named: R^T where R was asked (and the reverse), -d where -R^T d belongs, the translation
forgotten for a point or applied to a free vector, pre- and post-multiplication confused,
a bottom row other than [0, 0, 0, 1], degrees read as radians.
"""
import itertools

import numpy as np

import rotlib as rl

from ._core import MISTAKES, as_array, close, correct, wrong
from ._rounding import rounded
from ._kinds import function_checker, value_checker
from .matrices import FLIP, _compose

MISTAKES.update({
    "minus_d": ("Your inverse translates by -d: that undoes the translation as if it came "
                "after the rotation's inverse.",
                "from p0 = R p1 + d, p1 = R^T (p0 - d) = R^T p0 - R^T d: the inverse is "
                "[[R^T, -R^T d], [0, 1]]."),
    "translation_missing": ("Your answer rotates the point but does not translate it.",
                            "a point moves with the frame's origin too: p0 = R p1 + d."),
    "translation_on_vector": ("Your answer translates a free vector: {detail}.",
                              "a free vector (a direction, a velocity, a difference of two "
                              "points) has homogeneous coordinates (v, 0): only R acts on it."),
    "bottom_row": ("The bottom row of your matrix is not [0, 0, 0, 1] ({detail}).",
                   "H = [[R, d], [0, 1]]: d is the last column, the last row is 0 0 0 1."),
})

HINT = "write H as the product of the basic transformations Rot and Trans, in the order the " \
       "rules give (fixed: pre-multiply, current: post-multiply)."
INVERSE_HINT = ("build H first (its blocks R and d), then its inverse from p1 = R^T (p0 - d): "
                "the rotation block and the translation both change.")


def _transform(steps, degrees, frames=None):
    """``rl.compose_homogeneous`` with every frame replaced by ``frames(frame)`` if given."""
    return rl.compose_homogeneous([(k, a, v, frames(f) if frames else f)
                                   for k, a, v, f in steps], degrees=degrees)


def _as_4x4(value):
    """``(matrix, None)``, or ``(_, verdict)`` for an answer that is no finite 4x4 matrix."""
    M, bad = as_array(value, (4, 4), "a 4x4 matrix")
    if not bad and not np.all(np.isfinite(M)):
        bad = wrong("not_finite")
    return M, bad


def _invert(H):
    return rl.inverse_homogeneous(H)


def _minus_d(H):
    """[[R^T, -d], [0, 1]]: the classic wrong inverse."""
    W = np.eye(4)
    W[:3, :3], W[:3, 3] = H[:3, :3].T, -H[:3, 3]
    return W


def _flipped_sentence(steps, subset):
    """What multiplying the steps at ``subset`` on the wrong side means, as a sentence."""
    numbers = " and ".join(str(i + 1) for i in subset)
    which = ("every step" if len(subset) == len(steps) - 1 else
             f"steps {numbers}" if len(subset) > 1 else f"step {numbers}")
    frames = {steps[i][3] for i in subset}
    if frames == {"fixed"}:
        return f"post-multiplied {which} about or along a fixed axis, which needs " \
               "pre-multiplication"
    if frames == {"current"}:
        return f"pre-multiplied {which} about or along a current axis, which needs " \
               "post-multiplication"
    return f"swapped pre- and post-multiplication ({which})"


def _frame_mistake(H, steps, degrees, transform=lambda M: M):
    """The pre/post-multiplication mistake ``H`` matches (fewest steps on the wrong side; the
    first step's side does not matter), as a sentence, or None."""
    for size in range(1, len(steps)):
        for subset in itertools.combinations(range(1, len(steps)), size):
            flipped = [(k, a, v, FLIP[f] if i in subset else f)
                       for i, (k, a, v, f) in enumerate(steps)]
            if close(H, transform(_transform(flipped, degrees))):
                return _flipped_sentence(steps, subset)
    return None


def _bottom_row(H):
    """What is wrong with the bottom row of ``H`` (text, no number: a transposed H would show
    the expected translation), or None."""
    if close(H[3], [0.0, 0.0, 0.0, 1.0]):
        return None
    if close(H[:3, 3], np.zeros(3)) and not close(H[3, :3], np.zeros(3)):
        return "the translation sits in the bottom row: your matrix is transposed"
    return "it must read 0, 0, 0, 1 whatever R and d are"


def _diagnose_transform(H, target, build, steps, degrees, inverse, frame_names=True):
    """The verdict on a 4x4 answer ``H`` against ``target``; ``build(degrees)`` rebuilds
    the target with the other reading of the angles."""
    if close(H, target):
        return correct()
    looks_rounded = rounded(H, lambda tol: close(H, target, tol))
    if looks_rounded:
        return looks_rounded
    row = _bottom_row(H)
    if row:
        return wrong("bottom_row", row)
    forward = _invert(target) if inverse else target
    if inverse:
        if close(H, forward):
            return wrong("not_inverted")
        if close(H, _minus_d(forward)):
            return wrong("minus_d")
    if close(H[:3, :3], target[:3, :3].T):   # of an inverse, the target's block is R^T
        return wrong("transpose", "the rotation part of your inverse is R where R^T belongs"
                     if inverse else "the rotation part of your matrix is R^T where R belongs")
    if close(H, build(not degrees)):
        return wrong("degrees_for_radians", "the rotation functions take radians unless "
                                            "given degrees=True") if degrees \
            else wrong("radians_as_degrees")
    sentence = _frame_mistake(H, steps, degrees, _invert if inverse else (lambda M: M))
    if sentence:
        return wrong("pre_post_swapped", sentence if frame_names else sentence.split(" (")[0])
    return wrong("wrong", INVERSE_HINT if inverse else HINT)


@value_checker
def diagnose_transform(value, steps, inverse=False, degrees=False):
    """A 4x4 homogeneous transformation given by ``steps`` of basic transformations
    (``(kind, axis, value, frame)`` as ``rl.compose_homogeneous``); ``inverse=True`` asks
    for its inverse."""
    H, bad = _as_4x4(value)
    if bad:
        return bad

    def build(deg):
        M = _transform(steps, deg)
        return _invert(M) if inverse else M

    return _diagnose_transform(H, build(degrees), build, steps, degrees, inverse)


def _point_mistake(x, R, d, p, inverse, vector):
    """The mistake that the coordinates ``x`` show, for the rotation R and translation d of
    frame 1 in frame 0 and the given coordinates ``p``, or None."""
    if vector:
        if close(x, (R.T @ p - R.T @ d) if inverse else (R @ p + d)):
            return "translation_on_vector", ("you used p0 = R p1 + d, the rule for a point" if not
                                             inverse else "you subtracted d as for a point")
        if close(x, (R @ p) if inverse else (R.T @ p)):
            return "transpose", "you used R where R^T was asked" if inverse else \
                "you used R^T where R was asked"
        return None
    if inverse:
        candidates = [(R.T @ p - d, "minus_d", ""), (R.T @ p, "translation_missing", ""),
                      (R @ (p - d), "transpose", "you used R where R^T was asked"),
                      (R @ p - d, "transpose", "you used R where R^T was asked")]
    else:
        candidates = [(R @ p, "translation_missing", ""),
                      (R.T @ p + d, "transpose", "you used R^T where R was asked"),
                      (R.T @ (p - d), "transpose", "you used the inverse: p1 from p0")]
    return next(((code, detail) for y, code, detail in candidates if close(x, y)), None)


@value_checker
def diagnose_point(value, steps, d, p, inverse=False, vector=False, degrees=False):
    """The coordinates in frame 0 of the point (``vector=True``: the free vector) whose
    coordinates in frame 1 are ``p``, frame 1 being rotated by R_1^0 = ``rl.compose(steps)``
    and its origin at ``d`` = d_1^0; ``inverse=True``: ``p`` is in frame 0, the answer in
    frame 1."""
    x, bad = as_array(value, (3,), "3 coordinates")
    if bad:
        return bad
    if not np.all(np.isfinite(x)):
        return wrong("not_finite")
    d, p = np.asarray(d, dtype=float), np.asarray(p, dtype=float)

    def build(deg):
        H = rl.homogeneous(_compose(steps, deg), d)
        H = _invert(H) if inverse else H
        return rl.transform_vectors(H, p) if vector else rl.transform_points(H, p)

    if close(x, build(degrees)):
        return correct()
    looks_rounded = rounded(x, lambda tol: close(x, build(degrees), tol))
    if looks_rounded:
        return looks_rounded
    found = _point_mistake(x, _compose(steps, degrees), d, p, inverse, vector)
    if found:
        return wrong(*found)
    if close(x, build(not degrees)):
        return wrong("degrees_for_radians", "the rotation functions take radians unless "
                                            "given degrees=True") if degrees \
            else wrong("radians_as_degrees")
    flipped = _compose(steps, degrees, FLIP.get)
    if len(steps) > 1 and close(x, flipped @ p + (0 if vector else d)) and not inverse:
        return wrong("pre_post_swapped", "multiplied the rotations of R_1^0 on the wrong side")
    rule = "p1 = R^T (p0 - d)" if inverse else "p0 = R p1 + d"
    return wrong("wrong", f"{rule} for a point, R v for a free vector (R = R_1^0, d = d_1^0).")


def public_transforms():
    """The self-check's inputs for an inverse function: general transforms, a pure rotation,
    a pure translation, the identity, one far from the origin."""
    rng = np.random.default_rng(8)
    general = [rl.homogeneous(rl.rpy_to_matrix(*rng.uniform(-np.pi, np.pi, 3)),
                              rng.uniform(-3, 3, 3)) for _ in range(5)]
    return general + [rl.homogeneous_rotation("y", 2.5), rl.homogeneous_translation("z", -1.5),
                      np.eye(4), rl.homogeneous(rl.rotx(0.3) @ rl.rotz(1.2), [1e3, -2e3, 5e2])]


def describe_transform(H):
    """``(text, category)`` of a test input of an inverse function."""
    rotation, translation = not close(H[:3, :3], np.eye(3)), not close(H[:3, 3], np.zeros(3))
    text = {(True, True): "a general transform", (True, False): "a pure rotation",
            (False, True): "a pure translation", (False, False): "the identity"}
    return text[rotation, translation], None


@function_checker(public_inputs=lambda **p: public_transforms(),
                  describe_case=lambda H, kw, **p: describe_transform(np.asarray(H)))
def diagnose_inverse_homogeneous_function(output, H, kw):
    """A function ``f(H)`` returning the inverse [[R^T, -R^T d], [0, 1]] of the 4x4
    homogeneous transformation H."""
    M, bad = _as_4x4(output)
    if bad:
        return bad
    H = np.asarray(H, dtype=float)
    target = _invert(H)
    if close(M, target):
        return correct()
    row = _bottom_row(M)
    if row:
        return wrong("bottom_row", row)
    if close(M, H):
        return wrong("not_inverted")
    if close(M, _minus_d(H)):
        return wrong("minus_d")
    if close(M[:3, :3], H[:3, :3]) and not close(H[:3, :3], H[:3, :3].T):
        return wrong("transpose", "the rotation part of your inverse is R, not R^T")
    return wrong("wrong", "from p0 = R p1 + d solve for p1: p1 = R^T p0 - R^T d.")
