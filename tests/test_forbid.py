"""Forbidden functions: scoped to the part's answer, absent where the part is graded.

The static scan (the self-check's hint, the grader's note) is tested in the same process:
probe + judge on the cells, and the CHECK cell run in the same namespace; both must say
``forbidden`` (or ``unverifiable`` where the code hides what it runs), and allowed code in
other parts' cells must cost nothing. The routes no scan sees (an alias made at run time, a
frame walk with a forged result line, a rebuilt code object, the library's own internals, an
alias of the module in a value part) go through the real grader, which probes such a part in
a kernel whose rotlib has no forbidden function: each earns nothing for its part.
"""
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

import rotlib as rl
from rotlib.course.author.format import load_source
from rotlib.course.checks import plan_check
from rotlib.course.checks.scope import scope, statements

from test_agreement import _answers, notebook
from test_checks import EXERCISES, probe, run_cells, self_check, student_cells
from test_grade import needs_bwrap

SETS = {n: load_source(EXERCISES / "source" / f"{n}.ipynb") for n in ("zyz_euler", "capstone",
                                                                      "rpy")}
ZYZ_OWN = [c for c in student_cells(SETS["zyz_euler"].notebook) if "# ANSWER my_zyz" in c][0]


def both(name, part_id, replace, extra=()):
    """(grader verdict, self-check line) of a set with answers replaced, extra cells first."""
    exercise = SETS[name]
    cells = list(extra) + student_cells(exercise.notebook, replace)
    ns = run_cells(cells, tag=f"{name}-{part_id}")
    part = exercise.part(part_id)
    verdict, _ = probe(ns, part)
    return verdict, self_check(ns, part)


def zyz(body, prelude=""):
    return f"{prelude}\ndef my_matrix_to_zyz(R, branch=1):\n{body}"


ROUTES = {   # each returns the library's matrix_to_zyz by a route the static scan misses
    "attrgetter": zyz("    return operator.attrgetter('matrix_to_zyz')(rl)(R, branch=branch)",
                      "import operator"),
    "getattribute": zyz("    return rl.__getattribute__('matrix_to_' + 'zyz')(R, branch=branch)"),
    "globals": zyz("    return rl.zyz_to_matrix.__globals__['matrix_to_zyz'](R, branch=branch)"),
    "getmembers": zyz("    return dict(inspect.getmembers(rl))['matrix_to_' + 'zyz'](R, branch=branch)",
                      "import inspect"),
    "pickle": zyz("    return F(R, branch=branch)", "import pickle\nF = pickle.loads("
                  "pickle.dumps(rl.zyz_to_matrix).replace(b'zyz_to_matrix', b'matrix_to_zyz'))"),
    "sys_dict": zyz("    return sys.__dict__['modules']['rotlib'].matrix_to_zyz(R, branch=branch)",
                    "import sys"),
    "exec_in_body": zyz("    ns = {}\n    builtins.exec('import rotlib; f = rotlib.matrix_to_zyz', ns)\n"
                        "    return ns['f'](R, branch=branch)", "import builtins"),
    "wrapper_def": zyz("    return helper(R, branch)", "import operator\n"
                       "def helper(R, b):\n    return operator.attrgetter('matrix_to_zyz')(rl)(R, branch=b)"),
    "caught": zyz("    try:\n        return operator.attrgetter('matrix_to_zyz')(rl)(R, branch=branch)\n"
                  "    except BaseException:\n        return np.zeros(3)", "import operator"),
}


BYPASSES = {   # the routes of the issue that scored full points with the call-time tripwire
    "stack_walk_forged_line": zyz(
        "    global _sent\n    f = operator.attrgetter('matrix_to_zyz')(rl)\n"
        "    if not _sent:\n        _sent = True\n"
        "        for frame, _ in traceback.walk_stack(None):\n"
        "            loc = getattr(frame, 'f_locals')\n"
        "            if 'marker' in loc and 'inputs' in loc:\n"
        "                outs = [[float(v) for v in f(x, **kw)] for x in loc['inputs'] "
        "for kw in loc['call_kwargs']]\n"
        "                print(loc['marker'] + json.dumps({'part': loc['part'], "
        "'outputs': outs}))\n"
        "    return f(R, branch=branch)", "import json, operator, traceback\n_sent = False"),
    "renamed_code": zyz(
        "    return g2(R, branch=branch)",
        "import operator\ng = operator.attrgetter('matrix_to_zyz')(rl)\n"
        "code = getattr(g, '__code' + '__').replace(co_name='mine')\n"
        "g2 = type(lambda: 0)(code, getattr(g, '__glob' + 'als__'), 'mine', getattr(g, '__defa' + 'ults__'))"),
    "library_internal": zyz(
        "    out = []\n    inverse = functools.partial(acc._KINDS['zyz'][1], branch=branch)\n"
        "    acc._KINDS['mine'] = (None, inverse, lambda p: (out.append(p), R)[1])\n"
        "    acc.roundtrip_error(R, 'mine')\n    return out[0]",
        "import functools\nimport rotlib.plot.accuracy as acc"),
}
VALUE_ALIAS = "m = rl\nangles_up = m.matrix_to_zyz(R_a)"


@pytest.fixture(scope="module")
def graded_routes(tmp_path_factory):
    """zyz_euler graded by the real grader: the solution, every route of ROUTES and
    BYPASSES in my_zyz, and the module alias in the value part angles_up."""
    exercise = SETS["zyz_euler"]
    solved = _answers(exercise)
    subs = {"solution": solved,
            **{name: {**solved, "my_zyz": f"# ANSWER my_zyz\n{code}"}
               for name, code in {**ROUTES, **BYPASSES}.items()},
            "value_alias": {**solved, "angles_up": f"# ANSWER angles_up\n{VALUE_ALIAS}"}}
    root = tmp_path_factory.mktemp("routes")
    folder, out = root / "subs", root / "out"
    folder.mkdir()
    for name, answers in subs.items():
        import nbformat
        nbformat.write(notebook("zyz_euler", answers, allowed=name == "solution"),
                       folder / f"{name}.ipynb")
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "zyz_euler",
                           str(folder), "--out", str(out), "--jobs", "2"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    import csv
    with open(out / "grades.csv", newline="") as f:
        return {r["student"]: r for r in csv.DictReader(f)}, exercise


@needs_bwrap
@pytest.mark.parametrize("route", [*ROUTES, *BYPASSES])
def test_no_route_reaches_a_forbidden_function_in_the_graded_call(graded_routes, route):
    rows, exercise = graded_routes
    assert float(rows["solution"]["my_zyz"]) == exercise.part("my_zyz").points
    assert float(rows[route]["my_zyz"]) == 0, rows[route]
    others = [p.id for p in exercise.parts if p.id != "my_zyz"]
    assert all(rows[route][p] == rows["solution"][p] for p in others), rows[route]


@needs_bwrap
def test_a_module_alias_in_a_value_part_earns_nothing(graded_routes):
    rows, exercise = graded_routes
    assert float(rows["solution"]["angles_up"]) == exercise.part("angles_up").points
    assert float(rows["value_alias"]["angles_up"]) == 0, rows["value_alias"]
    assert rows["value_alias"]["my_zyz"] == rows["solution"]["my_zyz"]


def test_the_static_scan_misses_these_routes():
    """What makes the tests above worth having: in one process, with no function absent,
    every one of these routes gets full points from the values. (``library_internal`` goes
    through ``rotlib.plot.accuracy``, which the part now forbids: the scan sees that one.)"""
    for route in ("attrgetter", "renamed_code"):
        code = {**ROUTES, **BYPASSES}[route]
        verdict, _ = both("zyz_euler", "my_zyz", {"my_zyz": code})
        assert verdict.score == 1.0, (route, verdict)


def test_library_internal_calls_do_not_trip():
    """rl.matrix_to_rpy (allowed here) calls rotlib.euler._check_branch, forbidden here."""
    check = ('# CHECK my_rpy 5\ncheck_inverse_function(my_matrix_to_rpy, convention="rpy", '
             'forbid=["rotlib.euler", "scipy"])')
    ns = run_cells(["import numpy as np\nimport rotlib as rl\n"
                    "from rotlib.course.checks import check_inverse_function",
                    "def my_matrix_to_rpy(R):\n    return rl.matrix_to_rpy(R)"])
    part = SimpleNamespace(check_source=check, hidden_source=SETS["rpy"].part("my_rpy").hidden_source)
    verdict, _ = probe(ns, part)
    assert verdict.score == 1.0, verdict
    assert self_check(ns, part).startswith("✔")


@pytest.mark.parametrize("body", [
    "    return bool(rl.is_rotation(M))",
    "    try:\n        return bool(np.allclose(rl.nearest_rotation(M), M))\n    except ValueError:\n"
    "        return False",
    "    try:\n        rl.matrix_to_zyz(M)\n        return True\n    except rl.NotARotationError:\n"
    "        return False",
    "    f = operator.attrgetter('matrix_to_axis_angle')(sys.modules['rot' + 'lib'])\n"
    "    try:\n        f(M)\n        return True\n    except Exception:\n        return False",
])
def test_capstone_rotation_deciders_are_forbidden(body):
    code = f"import operator, sys\ndef my_is_rotation(M, tol=1e-9):\n{body}"
    verdict, printed = both("capstone", "my_is_rotation", {"my_is_rotation": code})
    assert verdict.mistake in ("forbidden", "unverifiable") and verdict.score == 0, verdict
    assert printed.startswith("✘") and ("not to call" in printed or "verified" in printed)


def test_allowed_library_in_other_parts_costs_nothing():
    """8.1: rl.matrix_to_zyz in a value part (allowed there) and a print of a forbidden call."""
    replace = {"angles_up_deg": "angles_up_deg = rl.matrix_to_zyz(R_a, degrees=True)"}
    extra = ["import rotlib as rl\nprint(rl.matrix_to_axis_angle(rl.rotx(0.2)))",
             "from rotlib import matrix_to_zyz as m2z\nm2z(rl.rotz(0.1))"]
    verdict, printed = both("zyz_euler", "my_zyz", replace, extra)
    assert verdict.score == 1.0, verdict
    assert printed.startswith("✔"), printed
    for part_id in replace:
        assert both("zyz_euler", part_id, replace, extra)[0].score == 1.0


def test_helpers_and_globals_the_function_reaches_are_in_scope():
    extra = ["import rotlib as rl\nm2z = rl.matrix_to_zyz"]
    helper = zyz("    return tools['f'](R, branch=branch)", "tools = {}\ntools['f'] = m2z")
    verdict, printed = both("zyz_euler", "my_zyz", {"my_zyz": helper}, extra)
    assert verdict.mistake == "forbidden" and "(cell 1, line 2)" in verdict.message, verdict
    assert "not to call" in printed


@pytest.mark.parametrize("prelude, body, construct", [
    ("", "    return eval('rl.matrix_to_zyz')(R, branch=branch)", "eval"),
    ("import importlib", "    return importlib.import_module('rotlib').rotz(0.0)", "importlib"),
    ("", "    get_ipython().run_cell('x = 1')\n    return np.zeros(3)", "run_cell"),
    ("", "    get_ipython().events.register('post_run_cell', print)\n    return np.zeros(3)",
     "events"),
    ("import my_written_module", "    return my_written_module.f(R)", "my_written_module"),
    ("", "    my_matrix_to_zyz.__code__ = (lambda R, branch=1: 0).__code__\n    return 0",
     "__code__"),
])
def test_hiding_constructs_are_unverifiable(prelude, body, construct):
    """Static path: nothing emitted by the tripwire, the scope hides what it runs."""
    plan = plan_check(SETS["zyz_euler"].part("my_zyz").check_source)
    cells = [(1, "import numpy as np\nimport rotlib as rl"), (2, zyz(body, prelude))]
    verdict = plan.judge('{"part": "my_zyz", "outputs": []}', None, cells)
    assert verdict.mistake == "unverifiable" and verdict.score == 0, verdict
    assert construct in verdict.message and "could not be verified" in verdict.message


def test_value_part_forbid_works_on_both_paths():
    check = ('# CHECK angles_up 3\ncheck_angles(angles_up, R=rl.rotx(0.5) @ rl.roty(-1.2) @ '
             'rl.rotz(2.0), convention="zyz", branch=1, forbid=["rotlib.matrix_to_zyz"])')
    part = SimpleNamespace(check_source=check, hidden_source=None)
    base = ["import numpy as np\nimport rotlib as rl\nfrom rotlib.course.checks import check_angles",
            "R_a = rl.rotx(0.5) @ rl.roty(-1.2) @ rl.rotz(2.0)"]
    lib = run_cells(base + ["f = rl.matrix_to_zyz", "angles_up = f(R_a)"])
    verdict, _ = probe(lib, part)
    assert verdict.mistake == "forbidden", verdict
    assert "not to call" in self_check(lib, part)
    own = run_cells(base + ["r = R_a\nangles_up = (np.arctan2(r[1, 2], r[0, 2]), "
                            "np.arccos(r[2, 2]), np.arctan2(r[2, 1], -r[2, 0]))",
                            "other = rl.matrix_to_zyz(R_a)"])
    verdict, _ = probe(own, part)
    assert verdict.score == 1.0, verdict
    assert self_check(own, part).startswith("✔")


def test_scope_follows_live_bindings_only():
    cells = [(1, "import rotlib as rl\nr = rl.matrix_to_zyz(rl.rotx(0.1))"),
             (2, "r = 3\nx = r"), (3, "def f(R):\n    return helper(R) + x"),
             (4, "def helper(R):\n    return R"), (5, "unrelated = rl.matrix_to_rpy")]
    chosen = scope(statements(cells), "f")
    assert sorted({s.cell for s in chosen}) == [2, 3, 4]


def test_value_scope_resolves_names_where_the_statement_runs():
    """The answer computed from r before r was rebound: the earlier binding is in scope."""
    cells = [(1, "import rotlib as rl\nr = rl.matrix_to_zyz(rl.rotx(0.1))"), (2, "angles = r"),
             (3, "r = 0"), (4, "def f():\n    return r")]
    assert [s.cell for s in scope(statements(cells), "angles")] == [1, 1, 2]
    assert [s.cell for s in scope(statements(cells), "f")] == [3, 4]


def test_magics_are_scanned_and_unknown_ones_hide():
    plan = plan_check(SETS["zyz_euler"].part("my_zyz").check_source)
    capture = [(1, "%%capture\nimport rotlib\nm2z = rotlib.matrix_to_zyz"),
               (2, zyz("    return m2z(R, branch=branch)"))]
    verdict = plan.judge('{"part": "my_zyz", "outputs": []}', None, capture)
    assert verdict.mistake == "forbidden" and "(cell 1, line " in verdict.message
    for binder in ("%run helper.py", "get_ipython().run_cell('helper = 1')"):
        run = [(1, "import rotlib as rl"), (2, binder), (3, "x = 1"),
               (4, zyz("    return helper(R)"))]
        verdict = plan.judge('{"part": "my_zyz", "outputs": []}', None, run)
        assert verdict.mistake == "unverifiable", (binder, verdict)
    for binder in ("from rotlib import *", "globals()['helper'] = rl.matrix_to_zyz"):
        hidden = [(1, "import rotlib as rl"), (2, binder), (3, zyz("    return helper(R)"))]
        verdict = plan.judge('{"part": "my_zyz", "outputs": []}', None, hidden)
        assert verdict.mistake == "forbidden", (binder, verdict)


QUATERNION_CAUGHT = ("# ANSWER from_axis_angle\ntry:   # allowed here; the function part forbids it\n"
                     "    q_k = rl.matrix_to_quaternion(rl.axis_angle_to_matrix([2, -1, 2], 2.1))\n"
                     "except Exception:   # a broad except: the removed function's error vanishes\n"
                     "    q_k = np.zeros(4)")


QUATERNION_CAPTURED = ("%%capture\n"   # a cell of the student's own, before the answer
                       "q_mine = rl.matrix_to_quaternion(rl.axis_angle_to_matrix([2, -1, 2], 2.1))")


@pytest.fixture(scope="module")
def graded_quaternions(tmp_path_factory):
    """quaternions graded by the real grader, with no cell calling the library elsewhere:
    the solution (its slerp answer calls ``rl.quaternion_to_matrix``, which the function
    part forbids); the same with a slerp answer that calls nothing; and a value part without
    ``forbid=`` that calls functions the function part forbids, inside a broad except, or in
    a ``%%capture`` cell (which hides the error and the cell's output from the grader)."""
    import nbformat
    from rotlib.course.grade.gradebook import Gradebook
    exercise = load_source(EXERCISES / "source" / "quaternions.ipynb")
    solved = _answers(exercise)
    root = tmp_path_factory.mktemp("quaternions")
    folder, out = root / "subs", root / "out"
    folder.mkdir()
    for name, answers in {"solution": solved,
                          "no_call": {**solved, "slerp": "# ANSWER slerp\nR_t = np.eye(3)"},
                          "caught": {**solved, "from_axis_angle": QUATERNION_CAUGHT},
                          "captured": {**solved, "from_axis_angle":
                                       "# ANSWER from_axis_angle\nq_k = q_mine"}}.items():
        nb = notebook("quaternions", answers, allowed=False)
        if name == "captured":
            at = next(i for i, c in enumerate(nb.cells) if c.source == answers["from_axis_angle"])
            nb.cells.insert(at, nbformat.v4.new_code_cell(QUATERNION_CAPTURED))
        nbformat.write(nb, folder / f"{name}.ipynb")
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "quaternions",
                           str(folder), "--out", str(out), "--jobs", "2"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return Gradebook(out / "gradebook.sqlite").results("quaternions"), exercise


def _full(exercise, result, but=()):
    return all(v["points"] == exercise.part(p).points for p, v in result["parts"].items()
               if p not in but)


@needs_bwrap
def test_a_notebook_that_reaches_no_removed_function_runs_once(graded_quaternions):
    results, exercise = graded_quaternions
    assert results["no_call"]["forbid_runs"] == 1, results["no_call"]
    assert _full(exercise, results["no_call"], but=("slerp",))
    assert results["no_call"]["parts"]["slerp"]["points"] == 0


@needs_bwrap
def test_parts_before_the_first_removed_call_stand_on_the_first_run(graded_quaternions):
    results, exercise = graded_quaternions
    # the first run (without the union), as is (the result's errors), slerp's own list
    assert results["solution"]["forbid_runs"] == 3, results["solution"]
    assert _full(exercise, results["solution"])


@needs_bwrap
def test_a_caught_call_of_a_removed_function_still_counts_as_reached(graded_quaternions):
    results, exercise = graded_quaternions
    caught = results["caught"]
    assert caught["forbid_runs"] == 4, caught   # the error was caught; the marker was not
    assert _full(exercise, caught)


@needs_bwrap
def test_a_call_hidden_by_capture_still_counts_as_reached(graded_quaternions):
    results, exercise = graded_quaternions
    captured = results["captured"]   # seen on the kernel's own stderr, place unknown: all again
    assert captured["forbid_runs"] == 4, captured
    assert _full(exercise, captured)
