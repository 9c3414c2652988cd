"""Hint ladders: the hint of a mistake grows more specific each time the self-check sees it
again, so that a student who tried what the first hint says is led on to the method.

The first rung is the hint of the verdict on both paths (the grader's feedback too); the
self-check, which a student runs again and again in one kernel, climbs one rung each time it
gives the same mistake for the same checker (:func:`climb`). No rung holds code or a number
of the answer: the last one names the lesson section that works the method out.
"""
from dataclasses import replace

LADDERS = {
    ("check_inverse_function", "zyz", "inaccurate"): (
        "near theta = 0 or pi the entries r13, r23, r31 and r32 are as small as sin(theta), so "
        "their rounding errors (about 1e-16) become large errors in any angle read from "
        "them; r33 and the block r11, r12, r21, r22 stay of size 1. Which of your angles "
        "come from the small entries?",
        "use the method of lesson 03, section 6: take phi from the third column, then take "
        "R_{z,phi} off: R_{z,-phi} R = R_{y,theta} R_{z,psi}, whose second row is (sin psi, "
        "cos psi, 0) whatever theta is. Read psi from that row, and theta from Atan2 of r33 "
        "and hypot(r13, r23).",
        "read lesson 03, section 6 (near the singularity) again and compare each angle of "
        "your function with the method there, on both branches; the singular case then needs "
        "no formula of its own (phi = 0 where hypot(r13, r23) is 0).",
    ),
}

_TOLD = {}
"""(checker, convention, mistake) -> how many times this kernel's self-check has told it."""


def _ladder(checker, convention, mistake):
    return LADDERS.get((checker, convention or "zyz", mistake))


def with_hint(verdict, hint):
    """``verdict`` with the text after its last "Hint: " replaced by ``hint``."""
    head, sep, _ = verdict.message.rpartition(" Hint: ")
    return replace(verdict, message=f"{head}{sep}{hint}") if sep else verdict


def first_rung(verdict, checker, convention):
    """``verdict`` with the first hint of its ladder, if its mistake has one (both paths).

    Examples
    --------
    >>> from rotlib.course.checks._core import wrong
    >>> first_rung(wrong("inaccurate", "6e-07"), "check_inverse_function", "zyz").message[-49:]
    'Which of your angles come from the small entries?'
    """
    ladder = _ladder(checker, convention, verdict.mistake)
    return with_hint(verdict, ladder[0]) if ladder else verdict


def climb(verdict, checker, convention):
    """The self-check's verdict: one rung higher each time the same mistake comes back."""
    ladder = _ladder(checker, convention, verdict.mistake)
    if not ladder:
        return verdict
    key = (checker, convention or "zyz", verdict.mistake)
    step = _TOLD.get(key, 0)
    _TOLD[key] = step + 1
    return with_hint(verdict, ladder[min(step, len(ladder) - 1)])
