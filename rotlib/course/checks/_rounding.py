"""Is a wrong answer a right one rounded? At any number of decimals, on any kind of answer.

A number typed from a printout, or passed through ``np.round(x, d)``, lies on the grid of
``d`` decimals, and is within half a unit of its last decimal from the exact value. So an
answer whose numbers all lie on the grid of ``d`` decimals (and not of ``d - 1``), and that is
that close to a right answer, is named ``rounded`` with its ``d``. An answer within
``ROUNDED_TOL`` of a right one, on no grid, is named too (rounded some other way).
"""
import numpy as np

from ._core import ROUNDED_TOL, wrong

MOST_DECIMALS = 5
"""Rounded to 6 decimals an answer is within ``MATRIX_TOL`` already: it is right."""


def decimals(values):
    """The fewest decimals ``d`` (0 to ``MOST_DECIMALS``) on whose grid every number of
    ``values`` lies, or ``None``.

    Examples
    --------
    >>> decimals([0.12, -1.5, 2.0]), decimals(np.round([np.pi, np.e], 3)), decimals([np.pi])
    (2, 3, None)
    """
    x = np.ravel(np.asarray(values, dtype=float))
    for d in range(MOST_DECIMALS + 1):
        scaled = x * 10.0 ** d
        if np.all(np.abs(scaled - np.round(scaled)) <= 1e-6):
            return d
    return None


def rounded(values, within, scale=1.0):
    """``wrong("rounded", d)`` if ``values`` (the answer's numbers) look rounded: on the grid
    of ``d`` >= 1 decimals with ``within(tol)`` true for the error that rounding causes
    (``scale`` times half a unit of the last decimal: ``scale`` counts the numbers that add
    up in the comparison and their units), or within ``ROUNDED_TOL``; else ``None``.
    ``within(tol)``: is the answer within ``tol`` of a right one, as the checker compares?

    Examples
    --------
    >>> right = np.array([0.12345, 0.6789])
    >>> near = lambda answer: lambda tol: bool(np.all(np.abs(answer - right) <= tol))
    >>> rounded(np.round(right, 2), near(np.round(right, 2))).message[:60]
    '✘ Your answer agrees with the right one to about 2 decimals '
    >>> rounded(right + 0.1, near(right + 0.1)) is None
    True
    """
    d = decimals(values)
    if d and within(scale * 0.5 * 10.0 ** -d + 1e-12):
        return wrong("rounded", f"{d} decimal{'s' if d > 1 else ''}")
    if within(ROUNDED_TOL):
        return wrong("rounded", "3 decimals")
    return None
