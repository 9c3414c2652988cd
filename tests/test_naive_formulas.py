"""The text's naive formulas lose points where the sets say they fail, graded by the real
grader (``python -m rotlib.course grade``): notebooks whose answers are arccos of the trace
divided by 2 sin(theta) (axis-angle), ZYZ with a loose |s_theta| < 1e-6 threshold, and the
Atan2 formulas without their singular branch lose the singular and accuracy parts, keep every
other part, and the instructor's solutions keep full marks."""
import csv

import nbformat
import pytest

from rotlib.course import __main__ as course_cli
from rotlib.course.author.format import cell_role
from rotlib.course.release.write import ROOT

from test_mistakes import LOOSE_ZYZ, NAIVE_AXIS_ANGLE, NAIVE_RPY, NAIVE_ZYZ, RPY, ZYZ

ATAN2_RPY = '''def my_matrix_to_rpy(R):
    """The text's Atan2 formulas, without the gimbal-lock branch."""
    return np.array([np.arctan2(R[1, 0], R[0, 0]), np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])),
                     np.arctan2(R[2, 1], R[2, 2])])'''

TEXT_AT_PI = ("t = np.arccos((np.trace(R_pi) - 1) / 2)\n"
              "kt_pi = (np.array([R_pi[2, 1] - R_pi[1, 2], R_pi[0, 2] - R_pi[2, 0], "
              "R_pi[1, 0] - R_pi[0, 1]]) / (2 * np.sin(t)), t)")

# set -> {student: {part: naive answer}}; the parts named lose points, the others keep them
NAIVE = {
    "zyz_euler": {"atan2_no_branch": {"my_zyz": NAIVE_ZYZ, "angles_s": ZYZ + "angles_s = zyz(R_s)"},
                  "loose_threshold": {"my_zyz": LOOSE_ZYZ}},
    "rpy": {"arcsin": {"my_rpy": NAIVE_RPY, "gimbal": RPY.replace("R_b", "R_g") + "rpy_g = rpy"},
            "atan2_no_branch": {"my_rpy": ATAN2_RPY}},
    "axis_angle": {"arccos_trace": {"my_axis_angle": NAIVE_AXIS_ANGLE, "at_pi": TEXT_AT_PI}},
}


def _with_answers(source, answers, target):
    """A student's copy: the instructor's notebook without its HIDDEN cells (a student never
    has them), the ANSWER cells of ``answers`` replaced."""
    nb = nbformat.read(source, as_version=4)
    nb.cells = [c for c in nb.cells if getattr(cell_role(c), "role", None) != "HIDDEN"]
    for cell in nb.cells:
        role = cell_role(cell)
        if role and role.role == "ANSWER" and role.part in answers:
            cell.source = f"# ANSWER {role.part}\n{answers[role.part]}"
            cell.outputs = []
    nbformat.write(nb, target)


@pytest.mark.parametrize("name", sorted(NAIVE))
def test_naive_formulas_lose_the_singular_parts(name, tmp_path):
    source = ROOT / "source" / f"{name}.ipynb"
    subs, out = tmp_path / "subs", tmp_path / "out"
    subs.mkdir()
    _with_answers(source, {}, subs / "solutions.ipynb")
    for student, answers in NAIVE[name].items():
        _with_answers(source, answers, subs / f"{student}.ipynb")
    assert course_cli.main(["grade", name, str(subs), "--out", str(out), "--jobs", "2"]) == 0
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    solutions = rows["solutions"]
    assert solutions["status"] == "ok" and solutions["total"] == solutions["max"], solutions
    for student, answers in NAIVE[name].items():
        row = rows[student]
        assert row["status"] == "ok", row
        for part, full in solutions.items():
            if part in ("student", "total", "max", "status"):
                continue
            if part in answers:
                assert float(row[part]) < float(full), (student, part, row[part])
            else:
                assert row[part] == full, (student, part, row[part])
