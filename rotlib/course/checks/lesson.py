"""The self-check of a lesson's "your turn" task: a check cell that is the checker call alone.

A lesson's check cell has no ``# CHECK part points`` line (a lesson is not graded), but it
may name a forbidden shortcut like a set does::

    check_matrix(R_d, steps=numeric_steps, degrees=True, forbid=["rotlib.compose"])

The self-check then scans the cells that computed ``R_d`` (the kernel's input history) as it
does in a set, and says "Your code uses rotlib.compose, which this exercise asks you not to
call" if the answer came from it, with a hint that says what the task asks for instead
(:data:`FORBIDDEN_HINTS`).
"""
from .ladders import with_hint
from .plan import plan_check

FORBIDDEN_HINTS = {
    "check_matrix": "this task asks for your own product: write it with rl.rotx, rl.roty and "
                    "rl.rotz, factor by factor, in the order the rules give.",
    "check_angles": "this task asks for the angles from the entries of R, with the lesson's "
                    "formulas (the text's Atan2(x, y) is np.arctan2(y, x)).",
    "check_axis_angle": "this task asks for k and theta from the entries of R, with the "
                        "lesson's formulas.",
    "check_quaternion": "this task asks for the quaternion from its formula, "
                        "q = (cos(theta/2), k sin(theta/2)), or from the product it names.",
}
"""What a lesson's task asks for instead of the shortcut it forbids, per checker."""

LESSON_ROLE = "# CHECK lesson 1"
"""The role line a lesson's check cell is read with: its part and points mean nothing."""


def answer_of_call(cell_source):
    """The answer's expression in a lesson's check cell (the first argument of its one
    checker call), or ``None`` if the cell is not one checker call.

    Examples
    --------
    >>> answer_of_call('check_matrix(R_d, steps=numeric_steps, forbid=["rotlib.compose"])')
    'R_d'
    >>> answer_of_call("print(R_d)") is None
    True
    """
    try:
        return plan_check(f"{LESSON_ROLE}\n{cell_source}", lenient=True).answer_expr
    except ValueError:
        return None


def lesson_verdict(verdict, checker, cell_source):
    """The verdict of a lesson's check cell (not a ``# CHECK`` cell): a forbidden shortcut
    gets the hint of what the task asks for. A set's verdicts are left as they are.

    Examples
    --------
    >>> from rotlib.course.checks._core import wrong
    >>> v = wrong("forbidden", "rotlib.compose")
    >>> lesson_verdict(v, "check_matrix", "check_matrix(R_d, forbid=[...])").message[-33:]
    'tor, in the order the rules give.'
    """
    if verdict.mistake != "forbidden" or cell_source.lstrip().startswith("# CHECK"):
        return verdict
    hint = FORBIDDEN_HINTS.get(checker)
    return with_hint(verdict, hint) if hint else verdict
