"""Self-checks for the exercise sets, and the same checks as the grader runs them.

In a student's notebook (the learner's side), a CHECK cell calls one checker::

    check_angles(angles_a, R=rl.rotx(0.5) @ rl.roty(-1.2), convention="zyz", branch=1)

The first argument is the answer (a value, or a function for a function part); the keyword
arguments are the problem data, never the expected value. The call prints one feedback line
(``✔ Correct.`` or ``✘ <what is wrong> Hint: <hint>``), names the classic mistake it
recognises, never shows the expected answer, and never raises. Tolerance: matrices agree
entry-wise within ``MATRIX_TOL`` (1e-6). A function part is tried on built-in public inputs
(singular ones included); the grader uses the instructor's hidden inputs instead.

The grader's side (pure, no kernel needed)::

    plan = plan_check(check_cell_source)      # ast only, ValueError if malformed
    plan.part, plan.points, plan.checker, plan.answer_expr, plan.forbid, plan.is_function
    code = plan.emit_code(hidden_source, marker)
        # run in the student's kernel: prints ONE line marker + JSON of the student's values
        # (a function is called on each hidden input, each call caught and time-limited).
    verdict = plan.judge(emitted_json_or_None, hidden_source, student_source=None)
        # in the grader: scans the part's scope of the student's cells for its forbidden
        # functions (scope.py, forbid.py), spots the error of a removed function, decodes
        # the values, recomputes inputs and expected results, and calls the same diagnosis
        # as the self-check (verify.py). Verdict(score in [0, 1], message, mistake)
    forbidden_uses(source, forbid) -> list[str]

Both paths share the code: in the kernel a checker collects the values exactly as the probe
does (``_collect``), encodes them to JSON, and judges them like ``plan.judge``.

Mistake codes (``Verdict.mistake``): see ``MISTAKES`` (e.g. ``pre_post_swapped``,
``transpose``, ``degrees_for_radians``, ``atan2_swapped``, ``other_branch``,
``singular_unhandled``, ``roll_yaw_swapped``, ``forbidden``, ``unverifiable``, ``too_slow``,
``not_answered``).
"""
from ._core import CHECKERS, MATRIX_TOL, MISTAKES, Verdict
from .angles import (diagnose_angles as check_angles, diagnose_axis_angle as check_axis_angle,
                     diagnose_inverse_function as check_inverse_function,
                     diagnose_rotation_angle as check_rotation_angle)
from .forbid import forbidden_uses
from .matrices import (diagnose_compose_function as check_compose_function,
                       diagnose_determinant as check_determinant,
                       diagnose_is_rotation_function as check_is_rotation_function,
                       diagnose_matrix as check_matrix,
                       diagnose_nearest_rotation as check_nearest_rotation)
from .plan import CheckPlan, plan_check
from .quaternions import (diagnose_quaternion as check_quaternion,
                          diagnose_quaternion_function as check_quaternion_function,
                          diagnose_slerp as check_slerp)
from .transforms import (diagnose_inverse_homogeneous_function as check_inverse_homogeneous_function,
                         diagnose_point as check_point, diagnose_transform as check_transform)
from . import hints

hints.install()   # in a notebook: a hint under a NameError (cells run out of order)

__all__ = ["check_angles", "check_axis_angle", "check_compose_function", "check_determinant",
           "check_inverse_function", "check_is_rotation_function", "check_matrix",
           "check_nearest_rotation", "check_quaternion", "check_quaternion_function",
           "check_rotation_angle", "check_slerp", "plan_check", "CheckPlan",
           "check_point", "check_transform", "check_inverse_homogeneous_function",
           "Verdict", "forbidden_uses", "CHECKERS", "MISTAKES", "MATRIX_TOL"]

