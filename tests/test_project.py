"""The project's promises to a newcomer: the README's commands are the ones CI runs, they
install only what changed, and environment.txt pins every version."""
import ast
import json
import pathlib
import re

import pytest

import run  # the README's two commands (conftest puts the course folder on sys.path)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_commands():
    text = (ROOT / "README.md").read_text()
    block = text.split("## The two commands", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line and not line.startswith("#")]


def test_readme_has_two_commands_lab_and_tests():
    assert readme_commands() == ["python3 run.py lab", "python3 run.py test"]


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert readme_commands()[1] in ci
    assert ci[-1] == readme_commands()[1], "the test command is not the last thing CI runs"


def test_ci_installs_what_the_browser_and_sandbox_need():
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"apt-get install -y .*\bchromium\b.*\bbubblewrap\b", ci)
    assert "command -v chromium" in ci and "command -v bwrap" in ci


def test_lab_command_opens_lesson_1_with_the_browser_at_the_course_folder():
    # served from the project folder (a folder argument would hide exercises/ from the
    # file browser and break the lessons' links to the sets), opening an existing lesson
    assert (ROOT / run.FIRST_LESSON).is_file()
    assert run.LESSON_URL == f"/lab/tree/{run.FIRST_LESSON}?file-browser-path=/"
    line = run.command("lab", ["--no-browser"], python="python")
    assert line[:3] == ["python", "-m", "jupyterlab"] and line[-1] == "--no-browser"
    assert f"--LabApp.default_url={run.START_PATH}" in line
    assert "--KernelManager.transport_encryption=auto" in line


def test_lab_options_given_by_the_user_replace_the_courses():
    mine = "--KernelManager.transport_encryption=disabled"
    line = run.command("lab", [mine])
    assert line.count(mine) == 1
    assert not any(option.endswith("=auto") for option in line)


@pytest.mark.parametrize("uid, allowed", [(0, True), (1000, False)])
def test_lab_command_allows_root_only_as_root(monkeypatch, uid, allowed):
    monkeypatch.setattr(run.os, "geteuid", lambda: uid, raising=False)
    assert ("--allow-root" in run.command("lab")) is allowed


def fake_course(tmp_path):
    for name in run.ENVIRONMENT_FILES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(f"{name} v1\n")
    venv = tmp_path / ".venv"
    run.venv_python(venv).parent.mkdir(parents=True)
    run.venv_python(venv).write_text("")
    return tmp_path, venv


def test_environment_is_reinstalled_only_when_its_files_change(tmp_path, monkeypatch):
    root, venv = fake_course(tmp_path)
    installs = []
    monkeypatch.setattr(run.subprocess, "run", lambda line, **kw: installs.append(line))
    run.ensure_environment(root, venv)
    assert len(installs) == 1 and installs[0][1:4] == ["-m", "pip", "install"]
    run.ensure_environment(root, venv)  # a relaunch: no pip
    assert len(installs) == 1
    (root / "environment.txt").write_text("numpy==9\n")
    assert not run.environment_is_current(root, venv)
    run.ensure_environment(root, venv)
    assert len(installs) == 2


def test_the_lab_installs_the_course_and_the_tests_add_their_tools(tmp_path, monkeypatch):
    root, venv = fake_course(tmp_path)
    (root / "environment.txt").write_text(
        "# [course]\nnumpy==2  # a note\n-e .\n# [test]\npytest==9\n")
    assert run.requirements(("course",), root) == ["numpy==2", f"-e {root}"]
    assert run.requirements(("course", "test"), root)[-1] == "pytest==9"
    installed = []
    monkeypatch.setattr(run.subprocess, "run", lambda line, **kw: installed.append(
        (venv / "requirements.txt").read_text().split()))
    run.ensure_environment(root, venv, run.SECTIONS["lab"])
    assert installed == [["numpy==2", "-e", str(root)]]        # no test tools for a learner
    assert not run.environment_is_current(root, venv, run.SECTIONS["test"])
    run.ensure_environment(root, venv, run.SECTIONS["test"])
    assert installed[-1][-1] == "pytest==9"
    run.ensure_environment(root, venv, run.SECTIONS["lab"])   # the test environment serves the lab
    assert len(installed) == 2


def test_the_course_section_holds_what_the_lessons_import():
    course = {r.split("==")[0].lower() for r in run.requirements(("course",))}
    for name in ("numpy", "sympy", "matplotlib", "jupyterlab", "ipykernel", "ipywidgets",
                 "nbformat", "nbclient"):
        assert name in course, name
    for name in ("pytest", "hypothesis", "playwright", "nbval"):
        assert name not in course, name
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        for n, tree in _code_cells(path):
            for node, guarded in _imports(tree):
                top = (node.module if isinstance(node, ast.ImportFrom) else
                       node.names[0].name).split(".")[0]
                assert top not in TEST_ONLY or guarded, (
                    f"{path.name} cell {n}: `{top}` is not installed by `run.py lab`; import it "
                    "in a try whose except ImportError says how to get it")


TEST_ONLY = {"scipy", "transforms3d", "pytest", "hypothesis", "nbval", "playwright"}


def _code_cells(path):
    """(index, AST) of each code cell, IPython's % and ! lines left out."""
    for n, cell in enumerate(json.loads(path.read_text())["cells"]):
        if cell["cell_type"] == "code":
            lines = "".join(cell["source"]).splitlines()
            yield n, ast.parse("\n".join(l for l in lines if not l.lstrip().startswith(("%", "!"))))


def _imports(tree, guarded=False):
    """Every import statement under `tree`, and whether a try catching ImportError holds it."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, guarded
        inside = guarded
        if isinstance(node, ast.Try):
            names = {ast.unparse(h.type) for h in node.handlers if h.type is not None}
            if names & {"ImportError", "ModuleNotFoundError"}:
                for child in node.body:
                    yield from _imports(ast.Module(body=[child], type_ignores=[]), True)
                for part in (*node.handlers, *node.orelse, *node.finalbody):
                    yield from _imports(ast.Module(body=[part], type_ignores=[]), guarded)
                continue
        yield from _imports(node, inside)


def test_the_guarded_lesson_cells_are_found():
    tree = ast.parse("try:\n    import scipy\nexcept ImportError:\n    pass\nimport transforms3d\n")
    assert [(type(n).__name__, g) for n, g in _imports(tree)] == [("Import", True), ("Import", False)]


def test_the_repository_tracks_no_link_that_leaves_it():
    import subprocess
    listed = subprocess.run(["git", "ls-files", "-s"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.splitlines()
    for line in listed:
        mode, _, _, path = line.split(None, 3)
        if mode == "120000":
            target = (ROOT / path).parent / (ROOT / path).readlink()
            assert ROOT.resolve() in target.resolve().parents, f"{path} -> {target}"


def test_a_failed_install_is_redone(tmp_path, monkeypatch):
    root, venv = fake_course(tmp_path)

    def failing_pip(line, **kw):
        raise run.subprocess.CalledProcessError(1, line)

    monkeypatch.setattr(run.subprocess, "run", failing_pip)
    with pytest.raises(run.subprocess.CalledProcessError):
        run.ensure_environment(root, venv)
    assert not run.environment_is_current(root, venv)


def test_environment_pins_every_requirement():
    for line in (ROOT / "environment.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or line == "-e .":
            continue
        assert re.fullmatch(r"[A-Za-z0-9_.\-\[\]]+==[0-9][0-9A-Za-z.]*", line), line


def test_every_lesson_is_on_the_course_map():
    text = (ROOT / "README.md").read_text()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert f"notebooks/{nb.name}" in text, f"{nb.name} missing from the README's course map"


NOTEBOOKS = sorted([*ROOT.glob("notebooks/*.ipynb"), *ROOT.glob("exercises/*/*.ipynb")])


def test_notebooks_store_no_timings_paths_or_addresses():
    # stored outputs are part of the product: nbval compares them on any machine
    leaks = re.compile(r"/work/|/root/|/tmp/|/home/|0x[0-9a-f]{8,}|iopub\.execute_input")
    for path in NOTEBOOKS:
        text = path.read_text()
        # images are base64 data, not text a reader sees
        text = re.sub(r'"image/png": "[^"]*"', "", text)
        found = leaks.search(text)
        assert found is None, f"{path.name}: {found.group(0)!r}"


def test_links_between_lessons_and_sets_resolve():
    link = re.compile(r"\]\(([^)#\s]+\.ipynb)\)")
    n = 0
    for path in NOTEBOOKS:
        for target in link.findall(path.read_text()):
            n += 1
            assert (path.parent / target).resolve().is_file(), f"{path.name} -> {target}"
    assert n >= 10   # every lesson points to its set, every set to its lesson
