"""Per-student numbers: determinism, release per student, grading and copy detection."""
import csv
import json
import shutil
from pathlib import Path

import nbformat
import pytest
import rotlib as rl
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from rotlib.course import __main__ as course_cli
from rotlib.course.author import variants

SETUP = ("import numpy as np\nimport rotlib as rl\n"
         "from rotlib.course.checks import check_matrix\n"
         "from rotlib.course.author.variants import variant_rng\n"
         "pi = np.pi\nrng = variant_rng('tiny')")
VARIANT = "# VARIANT\nalpha = round(float(rng.uniform(0.3, 1.2)), 3)\naxis = str(rng.choice(['x', 'y']))"
ANSWER = ("# ANSWER fixed\nR_a = None  # replace None\n### BEGIN SOLUTION\n"
          "R_a = rl.rotz(alpha) @ {'x': rl.rotx, 'y': rl.roty}[axis](0.4)\n### END SOLUTION")
CHECK = '# CHECK fixed 2\ncheck_matrix(R_a, steps=[(axis, 0.4, "current"), ("z", alpha, "fixed")])'
ROSTER = ["alice", "bob", "carol", "dave", "erin"]


def source():
    cells = [new_markdown_cell("# Tiny set with variants"), new_code_cell(SETUP),
             new_code_cell(VARIANT), new_code_cell(ANSWER), new_code_cell(CHECK)]
    for i, c in enumerate(cells):
        c["id"] = f"tiny-{i}"
    return new_notebook(cells=cells)


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("variants")
    root = tmp / "exercises"
    (root / "source").mkdir(parents=True)
    nbformat.write(source(), root / "source" / "tiny.ipynb")
    secret = tmp / "secret.txt"
    secret.write_text("class of 2027, keep it dark\n")
    roster = tmp / "roster.csv"
    roster.write_text("student\n" + "\n".join(ROSTER) + "\n")
    assert course_cli.main(["release", "--root", str(root), "--roster", str(roster),
                            "--secret", str(secret)]) == 0
    return {"tmp": tmp, "root": root, "secret": secret, "roster": roster}


def test_same_id_and_secret_same_numbers_and_different_ids_differ():
    src = VARIANT.split("\n", 1)[1]
    a1 = variants.draw(src, "tiny", "alice", b"k")
    assert a1 == variants.draw(src, "tiny", "alice", b"k")
    others = [variants.draw(src, "tiny", s, b"k") for s in ROSTER[1:]]
    assert all(o != a1 for o in others)
    assert variants.draw(src, "tiny", "alice", b"other secret") != a1
    assert variants.draw(src, "tiny") == variants.draw(src, "tiny", secret=None)
    assert variants.draw(src, "other_set", "alice", b"k") != a1


def test_hidden_inputs_from_the_secret_are_not_in_the_public_source():
    hidden = "HIDDEN = [rl.rotz(float(a)) for a in rng.uniform(-pi, pi, 3)]"
    public = variants.hidden_inputs_source(hidden, "tiny")
    classy = variants.hidden_inputs_source(hidden, "tiny", b"k")
    assert public.startswith("HIDDEN = [np.array(") and classy != public
    assert variants.hidden_inputs_source("HIDDEN = [rl.rotz(1.0)]", "tiny", b"k") == \
        "HIDDEN = [rl.rotz(1.0)]"


def test_secret_inside_the_repository_is_refused(tmp_path):
    inside = Path(variants.__file__).resolve().parents[3] / "secret-test.txt"
    with pytest.raises(ValueError, match="inside the course repository"):
        variants.read_secret(inside, project=inside.parent)


def _numbers(nb):
    cell = next(c for c in nb.cells if c.source.startswith("# Your numbers"))
    ns = {}
    exec(cell.source, ns)
    return ns["alpha"], ns["axis"]


def test_release_writes_one_notebook_per_student_and_a_generic_copy(course):
    folder = course["root"] / "release" / "tiny"
    assert sorted(p.stem for p in folder.glob("*.ipynb")) == sorted(ROSTER)
    numbers = {s: _numbers(nbformat.read(folder / f"{s}.ipynb", as_version=4)) for s in ROSTER}
    assert len(set(numbers.values())) == len(ROSTER)
    generic = nbformat.read(course["root"] / "release" / "tiny.ipynb", as_version=4)
    assert "generic copy" in generic.cells[2].source
    assert "alice" in (folder / "alice.ipynb").read_text()
    assert "BEGIN SOLUTION" not in (folder / "alice.ipynb").read_text()


def _solve(nb, code):
    nb = nbformat.from_dict(json.loads(json.dumps(nb)))
    cell = next(c for c in nb.cells if c.source.startswith("# ANSWER fixed"))
    cell.source = f"# ANSWER fixed\n{code}"
    return nb


def test_grading_with_variants_and_copy_detection(course):
    folder, subs = course["root"] / "release" / "tiny", course["tmp"] / "subs"
    subs.mkdir()
    formula = "R_a = rl.rotz(alpha) @ {'x': rl.rotx, 'y': rl.roty}[axis](0.4)"
    for s in ("alice", "bob"):   # solved on their own copies
        nbformat.write(_solve(nbformat.read(folder / f"{s}.ipynb", as_version=4), formula),
                       subs / f"{s}.ipynb")
    alpha, axis = _numbers(nbformat.read(folder / "alice.ipynb", as_version=4))
    alices = rl.rotz(alpha) @ {"x": rl.rotx, "y": rl.roty}[axis](0.4)
    copied = f"R_a = np.array({alices.tolist()!r})"
    nbformat.write(_solve(nbformat.read(folder / "carol.ipynb", as_version=4), copied),
                   subs / "carol.ipynb")  # alice's numbers typed into carol's notebook
    generic = nbformat.read(course["root"] / "release" / "tiny.ipynb", as_version=4)
    nbformat.write(_solve(generic, formula), subs / "dave.ipynb")  # the self-study copy
    out = course["tmp"] / "out"
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source",
                            str(course["root"] / "source" / "tiny.ipynb"),
                            "--secret", str(course["secret"])]) == 0
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["alice"]["fixed"] == "2" and rows["bob"]["fixed"] == "2"
    assert rows["carol"]["fixed"] == "0" and rows["dave"]["fixed"] == "0"
    assert rows["dave"]["status"].startswith("the generic self-study copy")   # told, not hidden
    assert rows["alice"]["status"] == "ok"
    report = (out / "report.md").read_text()
    assert "carol: fixed: the answer is right for alice's numbers" in report
    assert "dave: fixed: the answer is right for the generic copy's numbers" in report
    assert "alice" not in (out / "feedback" / "carol.md").read_text()
    # without the secret everyone has the public numbers: the generic copy is right
    out2 = course["tmp"] / "out2"
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(out2), "--source",
                            str(course["root"] / "source" / "tiny.ipynb")]) == 0
    with open(out2 / "grades.csv", newline="") as f:
        assert {r["student"]: r["fixed"] for r in csv.DictReader(f)}["dave"] == "2"


def test_gradescope_draws_the_student_of_the_submission_metadata(course, tmp_path, capsys):
    folder = course["root"] / "release" / "tiny"
    formula = "R_a = rl.rotz(alpha) @ {'x': rl.rotx, 'y': rl.roty}[axis](0.4)"
    ag = tmp_path / "autograder"
    (ag / "submission").mkdir(parents=True)
    nbformat.write(_solve(nbformat.read(folder / "alice.ipynb", as_version=4), formula),
                   ag / "submission" / "tiny.ipynb")
    common = ["grade", "tiny", "--gradescope", "--submission-dir", str(ag / "submission"),
              "--source", str(course["root"] / "source" / "tiny.ipynb"),
              "--secret", str(course["secret"])]
    (ag / "submission_metadata.json").write_text(json.dumps(
        {"users": [{"email": "alice.x@example.edu", "sid": "alice", "name": "Alice"}]}))
    assert course_cli.main(common + ["--results", str(ag / "r1.json")]) == 0
    assert json.loads((ag / "r1.json").read_text())["score"] == 2
    (ag / "submission_metadata.json").write_text(json.dumps(
        {"users": [{"email": "bob@x", "sid": "bob"}]}))
    assert course_cli.main(common + ["--results", str(ag / "r2.json")]) == 0
    # alice's copy handed in by bob: graded on the numbers of the copy (what the student
    # saw), and the mismatch named for the teacher, never guessed
    assert json.loads((ag / "r2.json").read_text())["score"] == 2
    assert "the copy was released for 'alice', not 'bob'" in capsys.readouterr().err
    # a blank sid: no numbers drawn for the e-mail's name (never released), a grader error
    for users in ([{"email": "alice.x@example.edu", "sid": ""}], [{"email": "a@x"}]):
        (ag / "submission_metadata.json").write_text(json.dumps({"users": users}))
        assert course_cli.main(common + ["--results", str(ag / "r3.json")]) == 3
        data = json.loads((ag / "r3.json").read_text())
        assert data["score"] == 0 and "Student ID in Gradescope's roster" in data["output"]


def test_seeds_of_students_and_hidden_inputs_are_separate():
    """The id ``hidden`` once drew the very stream of the hidden inputs."""
    assert variants.seed("tiny", "hidden", b"k") != variants.seed("tiny", "", b"k",
                                                                 domain="hidden")
    hidden = "HIDDEN = [float(rng.uniform())]"
    drawn = variants.hidden_inputs_source(hidden, "tiny", b"k")
    as_student = variants.draw("x = float(rng.uniform())", "tiny", "hidden", b"k")["x"]
    assert repr(as_student) not in drawn


def test_a_copy_is_graded_on_the_numbers_it_was_released_for(course, tmp_path, monkeypatch):
    """Alice hands in under another name (a renamed LMS account): graded on her copy's
    numbers, the mismatch named; and `grade --secret` works with a fresh temporary folder
    (the source is validated on its own numbers, the cache keyed by the secret)."""
    import os
    import tempfile
    # a fresh /tmp: open to every user (the kernels run as their own), outside pytest's own
    fresh = Path(tempfile.mkdtemp(prefix="rotlib-fresh-tmp-", dir="/tmp"))
    os.chmod(fresh, 0o1777)
    monkeypatch.setattr(tempfile, "tempdir", str(fresh))
    request_cleanup = lambda: shutil.rmtree(fresh, ignore_errors=True)  # noqa: E731
    folder, subs = course["root"] / "release" / "tiny", tmp_path / "subs"
    subs.mkdir()
    formula = "R_a = rl.rotz(alpha) @ {'x': rl.rotx, 'y': rl.roty}[axis](0.4)"
    nbformat.write(_solve(nbformat.read(folder / "alice.ipynb", as_version=4), formula),
                   subs / "alicedoe.ipynb")
    out = tmp_path / "out"
    assert course_cli.main(["grade", "tiny", str(subs), "--out", str(out), "--source",
                            str(course["root"] / "source" / "tiny.ipynb"),
                            "--secret", str(course["secret"])]) == 0
    with open(out / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["alicedoe"]["fixed"] == "2"
    assert "the copy was released for 'alice', not 'alicedoe'" in (out / "report.md").read_text()
    assert any(fresh.iterdir())     # the source's marks were cached there
    request_cleanup()


def test_the_validation_cache_ignores_planted_and_edited_entries(tmp_path, monkeypatch):
    import os
    import tempfile
    from rotlib.course.grade import trust
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    trust._save("k1", {"fixed": [2.0, 2.0, ""]})
    assert trust._load("k1") == {"fixed": (2.0, 2.0, "")}
    entry = trust.cache_folder() / "k1.json"
    entry.write_text(entry.read_text().replace("2.0, 2.0", "0.0, 2.0"))   # edited
    assert trust._load("k1") is None
    (trust.cache_folder() / "k2.json").write_text(json.dumps(
        {"marks": json.dumps({"fixed": [2.0, 2.0, ""]}), "mac": "0" * 64}))   # planted
    assert trust._load("k2") is None
    os.chmod(trust.cache_folder(), 0o777)     # others may write there: not used at all
    assert trust.cache_folder() is None and trust._load("k1") is None


def test_a_merge_finds_copies_across_shards(course, tmp_path):
    """alice (shard 1) and carol (shard 2, alice's numbers typed in) were graded on two
    machines: each shard alone cannot see the copy; the merge, with the recorded source and
    secret, notes it, as one run does."""
    folder, subs = course["root"] / "release" / "tiny", tmp_path / "subs"
    subs.mkdir()
    formula = "R_a = rl.rotz(alpha) @ {'x': rl.rotx, 'y': rl.roty}[axis](0.4)"
    nbformat.write(_solve(nbformat.read(folder / "alice.ipynb", as_version=4), formula),
                   subs / "alice.ipynb")
    alpha, axis = _numbers(nbformat.read(folder / "alice.ipynb", as_version=4))
    alices = rl.rotz(alpha) @ {"x": rl.rotx, "y": rl.roty}[axis](0.4)
    nbformat.write(_solve(nbformat.read(folder / "carol.ipynb", as_version=4),
                          f"R_a = np.array({alices.tolist()!r})"), subs / "carol.ipynb")
    common = ["--source", str(course["root"] / "source" / "tiny.ipynb"), "--secret",
              str(course["secret"]), "--roster", str(course["roster"])]
    for k in (1, 2):
        assert course_cli.main(["grade", "tiny", str(subs), "--out", str(tmp_path / f"m{k}"),
                                "--shard", f"{k}/2", *common]) == 0
    assert "right for alice's numbers" not in (tmp_path / "m2" / "report.md").read_text()
    assert course_cli.main(["merge", str(tmp_path / "m1"), str(tmp_path / "m2"),
                            "--out", str(tmp_path / "all")]) == 0
    report = (tmp_path / "all" / "report.md").read_text()
    assert "carol: fixed: the answer is right for alice's numbers" in report
    with open(tmp_path / "all" / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert len(rows) == len(ROSTER) and rows["bob"]["status"] == "no submission"
    assert (rows["alice"]["fixed"], rows["carol"]["fixed"]) == ("2", "0")


def test_no_copy_notes_without_a_secret():
    # everyone then has the public numbers: an answer "right for alice's numbers" would be an
    # accusation with no basis (a teacher trial saw one for a student who used a forbidden call)
    from rotlib.course.grade.copies import copy_notes
    from rotlib.course.grade.exercise import load_set
    exercise = load_set("composition")
    assert exercise.has_variants and exercise.secret is None
    part = exercise.parts[0].id
    wrong = {"parts": {part: {"points": 0, "max": 2, "mistake": "forbidden"}},
             "emitted": {part: "[]"}}
    assert copy_notes(exercise, {"ivan": wrong, "alice": wrong}) == {}
