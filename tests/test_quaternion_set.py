"""The quaternions set end to end: every named mistake is named by the self-check (the set's
own CHECK cells, run on the mistaken value), -q is always accepted, the release holds no
solution, and the grader (the CLI, as a teacher runs it) gives the points the mistakes
deserve and names them in the feedback."""
import contextlib
import csv
import inspect
import io
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

import rotlib as rl
from rotlib.course import __main__ as course_cli
from rotlib.course.report.escape import escape
from rotlib.course.checks import (MISTAKES, check_quaternion, check_quaternion_function,
                                  check_slerp)

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "exercises" / "source" / "quaternions.ipynb"
RELEASE = ROOT / "exercises" / "release" / "quaternions.ipynb"
POINTS = {"from_axis_angle": 2, "compose_fixed": 2, "compose_current": 2, "to_scalar_last": 1,
          "to_scalar_first": 1, "my_quaternion": 4, "slerp": 2}


def role_cells(path, role):
    """{part: source} of the cells of `path` whose first line is ``# ROLE part ...``."""
    found = {}
    for cell in nbformat.read(path, 4).cells:
        m = re.match(rf"# {role} (\w+)", cell.source)
        if cell.cell_type == "code" and m:
            found[m.group(1)] = cell.source
    return found


CHECKS = role_cells(SOURCE, "CHECK")


def said(code):
    """The fixed start of the sentence that names mistake `code`."""
    return MISTAKES[code][0].split("{")[0]


def self_check(part, answer):
    """The line the set's CHECK cell of `part` prints for `answer`."""
    source = CHECKS[part]
    name = re.search(r"check_\w+\((\w+)", source).group(1)
    ns = {"np": np, "rl": rl, "pi": np.pi, "check_quaternion": check_quaternion,
          "check_quaternion_function": check_quaternion_function, "check_slerp": check_slerp,
          name: answer}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(source, ns)
    return out.getvalue().strip()


# the problem data of the set, computed with the library
K = np.array([2.0, -1.0, 2.0]) / 3
Q_K = rl.matrix_to_quaternion(rl.axis_angle_to_matrix(K, 2.1))
WHOLE_ANGLE = np.array([np.cos(2.1), *(np.sin(2.1) * K)])
QZ, QX = rl.matrix_to_quaternion(rl.rotz(np.pi / 3)), rl.matrix_to_quaternion(rl.rotx(np.pi / 4))
FIXED, CURRENT = rl.quaternion_multiply(QX, QZ), rl.quaternion_multiply(QZ, QX)
Q_C = rl.matrix_to_quaternion(rl.rotx(0.9) @ rl.rotz(-0.6))
Q_SCIPY = np.append(np.sin(np.radians(65)) * np.array([1.0, 2.0, -2.0]) / 3, np.cos(np.radians(65)))
Q_FIRST = Q_SCIPY[[3, 0, 1, 2]]
R0, R1 = rl.rotz(2.5) @ rl.rotx(0.4), rl.rotz(-2.6) @ rl.roty(0.3)
LAST, FIRST = [1, 2, 3, 0], [3, 0, 1, 2]


def long_arc(t):
    w = rl.matrix_to_rotvec(R0.T @ R1)
    theta = np.linalg.norm(w)
    return R0 @ rl.rotvec_to_matrix(-t * (2 * np.pi - theta) * w / theta)


def euler_lerp(t):
    return rl.zyz_to_matrix(*((1 - t) * rl.matrix_to_zyz(R0) + t * rl.matrix_to_zyz(R1)))


VALUE_CASES = [   # (part, answer, mistake named; None: accepted)
    ("from_axis_angle", Q_K, None),
    ("from_axis_angle", -Q_K, None),
    ("from_axis_angle", Q_K[LAST], "scalar_last"),
    ("from_axis_angle", WHOLE_ANGLE, "half_angle"),
    ("from_axis_angle", -WHOLE_ANGLE, "half_angle"),
    ("from_axis_angle", 2 * Q_K, "not_unit_quaternion"),
    ("compose_fixed", FIXED, None),
    ("compose_fixed", -FIXED, None),
    ("compose_fixed", CURRENT, "product_order"),
    ("compose_fixed", FIXED[LAST], "scalar_last"),
    ("compose_current", CURRENT, None),
    ("compose_current", -CURRENT, None),
    ("compose_current", FIXED, "product_order"),
    ("compose_current", 0.5 * CURRENT, "not_unit_quaternion"),
    ("to_scalar_last", Q_C[LAST], None),
    ("to_scalar_last", -Q_C[LAST], None),
    ("to_scalar_last", Q_C, "scalar_first"),
    ("to_scalar_first", Q_SCIPY[FIRST], None),
    ("to_scalar_first", -Q_SCIPY[FIRST], None),
    ("to_scalar_first", Q_SCIPY, "scalar_last"),
    ("to_scalar_first", Q_SCIPY[::-1], "scalar_reversed"),   # x != z: reversing is no reorder
    ("to_scalar_last", Q_C[::-1], "scalar_reversed"),
    ("to_scalar_first", Q_FIRST * [1, -1, -1, -1], "conjugate"),
    ("from_axis_angle", Q_K * [1, -1, -1, -1], "conjugate"),
    ("compose_fixed", FIXED * [1, -1, -1, -1], "conjugate"),
    ("to_scalar_first", np.append(np.cos(np.radians(65)), np.sin(np.radians(65)) * np.array([1.0, 2, -2])),
     "quaternion_axis_raw"),
    ("from_axis_angle", np.append(np.cos(1.05), np.sin(1.05) * np.array([2.0, -1, 2])),
     "quaternion_axis_raw"),
    ("to_scalar_first", np.append(np.cos(65), np.sin(65) * np.array([1.0, 2, -2]) / 3),
     "trig_of_degrees"),
    ("compose_fixed", QX * QZ, "elementwise_product"),
    ("compose_current", QZ * QX, "elementwise_product"),
    ("from_axis_angle", np.round(Q_K, 3), "rounded"),
    ("from_axis_angle", np.round(Q_K, 2), "rounded"),
    ("compose_fixed", np.round(FIXED, 4), "rounded"),
    ("slerp", rl.slerp(R0, R1, 0.3), None),
    ("slerp", long_arc(0.3), "long_arc"),
    ("slerp", 0.7 * R0 + 0.3 * R1, "linear_interpolation"),
    ("slerp", rl.slerp(R0, R1, 0.7), "t_reversed"),
    ("slerp", euler_lerp(0.3), "euler_interpolation"),
    ("slerp", None, "not_answered"),
]


@pytest.mark.parametrize("part, answer, mistake", VALUE_CASES,
                         ids=[f"{c[0]}-{c[2] or 'ok'}-{i}" for i, c in enumerate(VALUE_CASES)])
def test_self_check_names_the_mistake(part, answer, mistake):
    printed = self_check(part, answer)
    if mistake is None:
        assert printed.startswith("✔ Correct."), printed
    else:
        assert printed.startswith("✘ " + said(mistake)), (mistake, printed)


def test_the_long_arc_trap_is_live():
    # the set's slerp part is only a test of the sign if the library's q0, q1 (w >= 0) are
    # on opposite sides: q0 . q1 < 0
    assert rl.matrix_to_quaternion(R0) @ rl.matrix_to_quaternion(R1) < -0.5


# function parts: a student's function in each classic form

def naive_quaternion(R):
    """The textbook extraction: w from the trace, then divide by 4w (fails at half turns)."""
    w = np.sqrt(1 + np.trace(R)) / 2
    return np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                     (R[1, 0] - R[0, 1]) / (4 * w)])


def naive_scalar_last(R):
    """The same, returned as scipy would store it."""
    return naive_quaternion(R)[LAST]


def library_quaternion(R):
    return rl.matrix_to_quaternion(R)


SOLUTION = {}
exec(role_cells(SOURCE, "ANSWER")["my_quaternion"], {"np": np, "rl": rl, "pi": np.pi,
                                                      "__name__": "student"}, SOLUTION)


def minus_solution(R):
    return -SOLUTION["my_matrix_to_quaternion"](R)


@pytest.mark.parametrize("function, words", [
    (SOLUTION["my_matrix_to_quaternion"], ["✔ Correct.", "singular ones included"]),
    (minus_solution, ["✔ Correct."]),
    (naive_quaternion, ["✘", said("half_turn_unhandled"), "half turn", "largest of"]),
    (naive_scalar_last, ["✘", said("scalar_last")]),
    (library_quaternion, ["✘", "rotlib.matrix_to_quaternion", "not to call"]),
], ids=["solution", "minus_q", "naive", "scalar_last", "forbidden"])
def test_self_check_of_the_function_part(function, words):
    with np.errstate(all="ignore"):
        printed = self_check("my_quaternion", function)
    for word in words:
        assert word in printed, (word, printed)


def test_release_holds_no_solution_and_is_up_to_date():
    assert course_cli.main(["release", "--check"]) == 0
    text = RELEASE.read_text()
    for secret in ["BEGIN SOLUTION", "# HIDDEN", "HIDDEN =", "hamilton(q_x, q_z)",
                   "q_c[[1, 2, 3, 0]]", "np.argmax(squares)", "q1_short", "default_rng(77)"]:
        assert secret not in text, secret
    released = nbformat.read(RELEASE, 4)
    assert all(not c.get("outputs") for c in released.cells if c.cell_type == "code")
    answers = role_cells(RELEASE, "ANSWER")
    assert set(answers) == set(POINTS) == set(role_cells(RELEASE, "CHECK"))
    assert "...  # YOUR CODE HERE" in answers["my_quaternion"]
    assert all("= None" in src for part, src in answers.items() if part != "my_quaternion")


# grading: the CLI on the source, the release and notebooks with the classic mistakes

SCALAR_LAST_EVERYWHERE = {
    "from_axis_angle": "q_k = np.array([*(np.sin(1.05) * np.array([2, -1, 2]) / 3), np.cos(1.05)])",
    "compose_fixed": "q_fixed = hamilton(q_z, q_x)",                  # q p for p q
    "to_scalar_last": "q_ros = q_c",                                  # left scalar first
    "to_scalar_first": "q_first = q_scipy",                           # left scalar last
}
HALF_ANGLE_NON_UNIT_NAIVE = {
    "from_axis_angle": "q_k = np.array([np.cos(2.1), *(np.sin(2.1) * np.array([2, -1, 2]) / 3)])",
    "compose_current": "q_current = 2 * hamilton(q_z, q_x)",
    "my_quaternion": inspect.getsource(naive_quaternion).replace("naive_quaternion", "my_matrix_to_quaternion"),
    "slerp": "Omega = np.arccos(q0 @ q1)\n"
             "R_t = rl.quaternion_to_matrix((np.sin(0.7 * Omega) * q0 + np.sin(0.3 * Omega) * q1) / np.sin(Omega))",
}
MINUS_Q = {
    "from_axis_angle": "q_k = -np.array([np.cos(1.05), *(np.sin(1.05) * np.array([2, -1, 2]) / 3)])",
    "compose_fixed": "q_fixed = -hamilton(q_x, q_z)",
    "compose_current": "q_current = -hamilton(q_z, q_x)",
    "to_scalar_last": "q_ros = -q_c[[1, 2, 3, 0]]",
    "to_scalar_first": "q_first = -q_scipy[[3, 0, 1, 2]]",
}
LIBRARY = {
    "my_quaternion": inspect.getsource(library_quaternion).replace("library_quaternion", "my_matrix_to_quaternion"),
    "slerp": "R_t = rl.slerp(R0, R1, 0.3)",
}


def submission(path, replace):
    """The source with the answer cells of `replace` rewritten, outputs cleared."""
    nb = nbformat.read(SOURCE, 4)
    for cell in nb.cells:
        m = re.match(r"# ANSWER (\w+)", cell.source)
        if cell.cell_type == "code" and m and m.group(1) in replace:
            cell.source = f"# ANSWER {m.group(1)}\n{replace[m.group(1)]}"
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    nbformat.write(nb, path)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    subs, out = tmp_path_factory.mktemp("subs"), tmp_path_factory.mktemp("graded")
    (subs / "handed_out.ipynb").write_bytes(RELEASE.read_bytes())
    for name, replace in [("solutions", {}), ("scalar_last_everywhere", SCALAR_LAST_EVERYWHERE),
                          ("half_angle_non_unit_naive", HALF_ANGLE_NON_UNIT_NAIVE),
                          ("minus_q", MINUS_Q), ("library", LIBRARY)]:
        submission(subs / f"{name}.ipynb", replace)
    assert course_cli.main(["grade", "quaternions", str(subs), "--out", str(out / "o"),
                            "--jobs", "2"]) == 0
    with open(out / "o" / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    return rows, out / "o" / "feedback"


def points(row):
    return {part: float(row[part]) for part in POINTS}


def test_full_marks_for_the_solutions_and_for_minus_q(graded):
    rows, _ = graded
    for student in ["solutions", "minus_q"]:
        assert rows[student]["status"] == "ok"
        assert points(rows[student]) == {p: float(v) for p, v in POINTS.items()}, student
        assert float(rows[student]["total"]) == float(rows[student]["max"]) == 14


def test_the_handed_out_notebook_earns_nothing(graded):
    rows, feedback = graded
    assert rows["handed_out"]["status"] == "ok" and float(rows["handed_out"]["total"]) == 0
    assert "Not answered" in (feedback / "handed_out.md").read_text()


@pytest.mark.parametrize("student, replace, mistakes", [
    ("scalar_last_everywhere", SCALAR_LAST_EVERYWHERE,
     ["scalar_last", "product_order", "scalar_first"]),
    ("half_angle_non_unit_naive", HALF_ANGLE_NON_UNIT_NAIVE,
     ["half_angle", "not_unit_quaternion", "half_turn_unhandled", "long_arc"]),
    ("library", LIBRARY, ["forbidden"]),
])
def test_mistakes_cost_their_parts_and_are_named(graded, student, replace, mistakes):
    rows, feedback = graded
    got = points(rows[student])
    assert rows[student]["status"] == "ok"
    for part, full in POINTS.items():
        if part not in replace:
            assert got[part] == full, (student, part, got[part])
        elif part == "my_quaternion" and student != "library":
            assert 0 < got[part] < full, got[part]      # right away from the half turns only
        else:
            assert got[part] == 0, (student, part, got[part])
    assert float(rows[student]["total"]) == sum(got.values())
    text = (feedback / f"{student}.md").read_text()
    for code in mistakes:
        assert escape(said(code)) in text, (code, text)   # feedback is Markdown-escaped
    assert "Traceback" not in text


def test_the_half_turn_hint_does_not_send_the_student_to_the_text():
    # the lecture text has no quaternions: its singular-case advice is not this hint
    with np.errstate(all="ignore"):
        printed = self_check("my_quaternion", naive_quaternion)
    assert "as the text does" not in printed and "w = 0" in printed, printed


@pytest.mark.parametrize("part, right", [("to_scalar_last", Q_C[LAST]),
                                         ("to_scalar_first", Q_FIRST)])
def test_reversing_is_never_the_reorder_in_the_set(part, right):
    # on a turn about y (x = z = 0) q[::-1] equals the real reorder and would earn the tick
    reordered = right[FIRST] if part == "to_scalar_last" else right[LAST]
    assert not np.allclose(np.abs(reordered[::-1]), np.abs(right), atol=1e-3)
    assert self_check(part, reordered[::-1]).startswith("✘ " + said("scalar_reversed"))
