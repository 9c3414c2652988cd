"""The project's promises to a newcomer: the README's commands are the ones CI runs, and
environment.txt pins every version."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_commands():
    text = (ROOT / "README.md").read_text()
    block = text.split("## The two commands", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line and not line.startswith("#")]


def test_readme_has_two_commands_lab_and_tests():
    lab, tests = readme_commands()
    # served from the project folder (a folder argument would hide exercises/ from the
    # file browser and break the lessons' links to the sets), opening an existing lesson
    assert "-m jupyter lab --LabApp.default_url=/lab/tree/" in lab
    lesson = lab.split("/lab/tree/", 1)[1].split()[0]
    assert (ROOT / lesson).is_file(), lesson
    assert tests.endswith("-m pytest")


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    assert readme_commands()[1] in ci.splitlines()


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
