"""The course as a learner sees it: JupyterLab in headless Chromium, opened as the README says.

JupyterLab is started with ``run.py``'s own lab command line (fresh Jupyter config, data and
runtime folders, so every notebook is untrusted, as in a fresh clone; a free port; a token) on a
copy of the course, and driven by Playwright on Debian's ``/usr/bin/chromium``. The checks are
plain functions that take the page and a notebook path and return the problems they see, so the
same functions are run on deliberately broken notebooks (``test_the_checks_see_...``) to show
that they can fail, and on lesson 1 patched with an image animation, to show that it can pass.

Playwright rather than Chromium's DevTools protocol by hand: its locators wait for what a
learner would wait for, it types and presses keys as a keyboard does, and it collects console
messages and uncaught errors; by hand, each of these would be a websocket message loop of our
own. It drives the system's Chromium (``executable_path``): it cannot download its own here.

Screenshots of every page go to a temporary folder (``rotlib-browser-screenshots-*``); their
paths are listed at the end of the pytest run ("browser screenshots"). Without Chromium these
tests are skipped, except in CI (``CI`` set), where that is a failure.
"""
import base64
import contextlib
import hashlib
import importlib.util
import io
import json
import os
import pathlib
import re
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

import pytest

import run  # the README's two commands (conftest puts the course folder on sys.path)

ROOT = pathlib.Path(__file__).resolve().parents[1]

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("no_machine_load")]

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
# Chromium as this machine needs it: root (no sandbox), no GPU, and none of the background
# connections that a closed network refuses; Playwright adds a fresh --user-data-dir itself.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-quic", "--no-first-run", "--disable-component-update",
                  "--disable-sync"]
LESSONS = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "notebooks").glob("*.ipynb"))
RELEASED = sorted(p.relative_to(ROOT).as_posix()
                  for p in (ROOT / "exercises" / "release").glob("*.ipynb"))
SERVER_START = 60  # s; JupyterLab starts in 2-5 s here
TIMEOUT = 60_000  # ms, the longest wait for one thing on the page (a loaded machine is slow)

# the current notebook tab in JupyterLab's main area, and its parts
PANEL = ".jp-NotebookPanel:not(.lm-mod-hidden)"
CURRENT_TAB = ".lm-DockPanel-tabBar .lm-TabBar-tab.lm-mod-current"


def _require_browser():
    """Skip without Chromium or Playwright; in CI their absence is a failure."""
    missing = [what for what, ok in (
        (f"chromium ({CHROMIUM})", os.access(CHROMIUM, os.X_OK)),
        ("the playwright package", importlib.util.find_spec("playwright") is not None)) if not ok]
    if missing:
        message = f"browser tests need {' and '.join(missing)} (.ci/run installs them)"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must run them", pytrace=False)
        pytest.skip(message)


# ---------------------------------------------------------------------------------------------
# the course served as a newcomer gets it


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tree_digest(folder):
    """{relative path: sha256} of every file under ``folder`` but Jupyter's checkpoints."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*"))
            if p.is_file() and ".ipynb_checkpoints" not in p.parts}


class Lab:
    """JupyterLab started by ``run.py``'s lab command line, as a fresh user, on ``root_dir``.

    Stopped with everything it started: its kernels run in sessions of their own, so a process
    group kill would miss them; its whole process tree is ended instead.
    """

    def __init__(self, root_dir, home):
        self.root_dir, self.port, self.token = root_dir, free_port(), secrets.token_hex(16)
        env = {k: v for k, v in os.environ.items() if not k.startswith(("JUPYTER", "IPYTHON"))}
        for name in ("JUPYTER_CONFIG_DIR", "JUPYTER_DATA_DIR", "JUPYTER_RUNTIME_DIR", "IPYTHONDIR"):
            env[name] = str(home / name.lower())
        self.log_path = home / "jupyterlab.log"
        line = run.command("lab", ["--no-browser", f"--ServerApp.port={self.port}",
                                   "--ServerApp.port_retries=0",
                                   f"--IdentityProvider.token={self.token}",
                                   f"--ServerApp.root_dir={root_dir}"], python=sys.executable)
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(line, cwd=ROOT, env=env, stdin=subprocess.DEVNULL,
                                            stdout=log, stderr=subprocess.STDOUT,
                                            start_new_session=True)
        try:
            self._wait_until_up()
        except BaseException:
            self.stop()
            raise

    def url(self, path=""):
        return f"http://127.0.0.1:{self.port}/{path}"

    def log(self):
        return self.log_path.read_text(errors="replace")

    def _api(self, path):
        request = urllib.request.Request(self.url(path),
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=5) as response:
            return response.read()

    def _wait_until_up(self):
        deadline = time.monotonic() + SERVER_START
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"JupyterLab exited with {self.process.returncode}:\n{self.log()}")
            try:
                self._api("api/status")
                return
            except OSError:
                time.sleep(0.2)
        raise RuntimeError(f"JupyterLab not up after {SERVER_START} s:\n{self.log()}")

    def stop(self):
        """End the server and its kernels (collected first: they outlive a killed parent)."""
        import psutil  # ipykernel's dependency, so always in the course environment

        try:
            server = psutil.Process(self.process.pid)
            tree = [server, *server.children(recursive=True)]
        except psutil.NoSuchProcess:
            tree = []
        for process in tree:
            with contextlib.suppress(psutil.NoSuchProcess):
                process.terminate()
        _, alive = psutil.wait_procs(tree, timeout=5)
        for process in alive:
            with contextlib.suppress(psutil.NoSuchProcess):
                process.kill()
        psutil.wait_procs(alive, timeout=5)
        self.process.wait()


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A copy of what a learner opens: lessons, released sets, and the README."""
    _require_browser()
    root = tmp_path_factory.mktemp("course")
    for folder in ("notebooks", "exercises/release"):
        shutil.copytree(ROOT / folder, root / folder)
    shutil.copy(ROOT / "README.md", root)
    write_broken_notebooks(root / "broken")
    return root


@pytest.fixture(scope="module")
def course_digest(course):
    return tree_digest(course)


@pytest.fixture(scope="module")
def lab(course, course_digest, tmp_path_factory):
    server = Lab(course, tmp_path_factory.mktemp("jupyter-home"))
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser():
    _require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:  # closes Chromium and Playwright's driver, always
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def shots():
    """A folder of its own, outside pytest's temporary folders (which later runs delete)."""
    return pathlib.Path(tempfile.mkdtemp(prefix="rotlib-browser-screenshots-"))


@pytest.fixture(scope="module")
def page(browser, lab):
    """One JupyterLab page for all the tests, opened at the README's start address.

    ``page.errors`` collects the JavaScript errors (each check takes and clears them).
    """
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    context.set_default_timeout(TIMEOUT)
    page = context.new_page()
    page.errors = []
    page.on("console", lambda m: m.type == "error" and page.errors.append(m.text))
    page.on("pageerror", lambda e: page.errors.append(f"uncaught: {e}"))
    page.goto(lab.url(f"{run.START_PATH.lstrip('/')}?token={lab.token}"))
    yield page
    context.close()


@pytest.fixture
def shot(request, shots, record_property):
    """``shot(name, element=None)``: a screenshot of the page, or of an element or another page,
    in the screenshots folder; its path is reported."""
    def take(name, element=None):
        path = shots / f"{name}.png"
        (element or request.getfixturevalue("page")).screenshot(path=path)
        record_property("screenshot", str(path))
        print("screenshot:", path)
    return take


# ---------------------------------------------------------------------------------------------
# what a learner does: open, look, run, close


def open_notebook(page, course, path):
    """Open ``path`` the way a learner does, from the file browser folder by folder, and wait
    until JupyterLab has shown all its cells, typeset the maths and started the kernel."""
    page.click(".jp-BreadCrumbs-home")
    for name in path.split("/"):
        page.locator(".jp-DirListing-item").filter(has=page.locator(
            ".jp-DirListing-itemText", has_text=re.compile(f"^{re.escape(name)}$"))).dblclick()
    page.wait_for_selector(f'{CURRENT_TAB}:has-text("{path.rsplit("/", 1)[-1]}")')
    wait_until_settled(page, len(stored_cells(course, path)))


def wait_until_settled(page, cells):
    """All ``cells`` are attached (JupyterLab adds them in idle time), the maths is typeset, and
    the kernel has started and answered its info request, upon which JupyterLab updates the
    notebook's metadata (the toolbar's debugger button is enabled by that same answer; the
    kernel status reads "idle" before there is a kernel at all)."""
    page.wait_for_function(f"""() => document.querySelectorAll(
        '{PANEL} .jp-Cell').length >= {cells}""", timeout=2 * TIMEOUT)
    page.wait_for_selector(f'{PANEL} [data-jp-item-name="debugger-icon"] '
                           '[aria-disabled="false"]', timeout=2 * TIMEOUT)
    page.wait_for_selector(f'{PANEL} .jp-Notebook-ExecutionIndicator[data-status="idle"]')
    typeset = page.locator(f"{PANEL} mjx-container")
    counts = [-1]
    while counts[-1] != typeset.count():  # MathJax typesets asynchronously, cell by cell
        counts.append(typeset.count())
        page.wait_for_timeout(300)


def is_modified(page):
    """Whether the current tab is marked modified."""
    return page.locator(f"{CURRENT_TAB}.jp-mod-dirty").count() > 0


def close_notebook(page):
    """Close the current tab, discarding changes. True if JupyterLab asked to save it."""
    page.click(f"{CURRENT_TAB} .lm-TabBar-tabCloseIcon")
    dialog = page.locator(".jp-Dialog")
    try:
        dialog.wait_for(timeout=1000)
    except PlaywrightTimeout():
        return False
    dialog.locator("button", has_text=re.compile("Discard|Don't Save")).click()
    dialog.wait_for(state="detached")
    return True


def PlaywrightTimeout():
    from playwright.sync_api import TimeoutError

    return TimeoutError


def cell(page, number):
    """The ``number``-th cell (from 0) of the current notebook."""
    return page.locator(f"{PANEL} .jp-Cell").nth(number)


def stored_cells(course, path):
    return json.loads((course / path).read_text())["cells"]


def rich_mime_types(output):
    """The MIME types of a stored output beyond its text/plain fallback."""
    return sorted(set(output.get("data", {})) - {"text/plain"})


# ---------------------------------------------------------------------------------------------
# the checks: each returns the problems it sees (empty: fine)


def problems_on_page(page, course, path):
    """What is wrong with the open notebook ``path`` before anything has run: JavaScript
    errors, images not loaded, maths not typeset, outputs shown as their text fallback."""
    problems = [f"JavaScript error: {e}" for e in page.errors]
    page.errors.clear()
    problems += page.locator(PANEL).evaluate("""panel => {
        const found = [];
        panel.querySelectorAll('img').forEach((img, i) => {
            if (!img.complete || img.naturalWidth === 0)
                found.push(`image ${i + 1} not loaded (src ${(img.getAttribute('src') || 'missing')
                    .slice(0, 40)})`);
        });
        panel.querySelectorAll('.jp-RenderedMarkdown, .jp-RenderedLatex').forEach(el => {
            const text = el.cloneNode(true);
            text.querySelectorAll('code, pre, mjx-container').forEach(c => c.remove());
            const raw = text.textContent.match(/\\$\\$|\\$[^$\\s][^$]*\\$|\\\\begin\\{/);
            if (raw) found.push(`maths not typeset: ${JSON.stringify(raw[0].slice(0, 60))}`);
        });
        panel.querySelectorAll('mjx-merror').forEach(e => found.push(
            `MathJax error: ${e.getAttribute('data-mjx-error') || e.textContent}`));
        return found;
    }""")
    shown = page.locator(f"{PANEL} .jp-Cell").evaluate_all("""cells => cells.map(c => Array.from(
        c.querySelectorAll('.jp-OutputArea-output')).map(o => o.dataset.mimeType || ''))""")
    for number, (stored, mime_types) in enumerate(zip(stored_cells(course, path), shown), 1):
        displays = [o for o in stored.get("outputs", [])
                    if o["output_type"] in ("display_data", "execute_result")]
        rendered = [m for m in mime_types if not m.startswith("application/vnd.jupyter.std")]
        for output, mime in zip(displays, rendered):
            if rich_mime_types(output) and mime == "text/plain":
                problems.append(f"cell {number} shows the text fallback of its "
                                f"{', '.join(rich_mime_types(output))} output (it needs "
                                "JavaScript or a trusted notebook)")
        for output in displays:
            html = output.get("data", {}).get("text/html", "")
            if "<script" in ("".join(html) if isinstance(html, list) else html):
                problems.append(f"cell {number}: its HTML output needs a script, which an "
                                "untrusted notebook (a fresh clone, GitHub) does not run")
    return problems


def animation_cell(course, path):
    """The number (from 0) of the first cell that makes an animation."""
    return next((i for i, c in enumerate(stored_cells(course, path))
                 if c["cell_type"] == "code" and "animate_sequence" in "".join(c["source"])), None)


def animation_problems(page, course, path):
    """The animation cell shows a picture, loaded, before anything is run."""
    number = animation_cell(course, path)
    if number is None:
        return [f"no cell of {path} calls animate_sequence"]
    sizes = cell(page, number).locator(".jp-OutputArea-output img").evaluate_all(
        "imgs => imgs.map(i => i.complete ? i.naturalWidth : 0)")
    if not sizes:
        return [f"cell {number + 1} (the animation) shows no picture"]
    return [f"cell {number + 1} (the animation): image {k + 1} of {len(sizes)} is broken"
            for k, width in enumerate(sizes) if width == 0]


# ---------------------------------------------------------------------------------------------
# the tests (in this order: they share one JupyterLab page)


def test_lab_opens_lesson_1_with_the_file_browser_at_the_course_folder(page, course, shot):
    page.wait_for_selector(f'{CURRENT_TAB}:has-text("{pathlib.Path(LESSONS[0]).name}")')
    wait_until_settled(page, len(stored_cells(course, LESSONS[0])))
    home = page.locator(".jp-DirListing-itemText", has_text=re.compile("^exercises$"))
    try:  # JupyterLab first goes to the lesson's folder, then to the one the URL asks for
        home.wait_for(timeout=5000)
    except PlaywrightTimeout():
        pass
    shot("lab-start")
    trust = page.get_attribute(".jp-StatusItem-trust", "title")
    assert trust.startswith("Notebook not trusted"), f"not a newcomer's JupyterLab: {trust}"
    listing = page.locator(".jp-DirListing-itemText").all_inner_texts()
    assert {"notebooks", "exercises", "README.md"} <= set(listing), (
        f"the file browser shows {listing}, not the course folder")


def test_lesson_1_animation_shows_a_picture_before_anything_is_run(page, course, shot):
    open_notebook(page, course, LESSONS[0])  # already open: this only brings it to the front
    number = animation_cell(course, LESSONS[0])
    if number is not None:
        cell(page, number).scroll_into_view_if_needed()
        shot("01-animation", cell(page, number))
    problems = animation_problems(page, course, LESSONS[0])
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("notebook", LESSONS + RELEASED)
def test_notebook_shows_everything_and_opens_unmodified(page, course, notebook, shot):
    """Every lesson and released set, opened untrusted: everything shows before anything runs,
    and opening then closing it marks nothing modified."""
    open_notebook(page, course, notebook)
    shot(notebook.replace("/", "-").removesuffix(".ipynb"))
    problems = problems_on_page(page, course, notebook)
    if is_modified(page) | close_notebook(page):  # both, to close it
        problems.append("marked modified as soon as it opens (JupyterLab rewrote its metadata: "
                        "a kernelspec or language_info other than ipykernel's own)")
    assert not problems, f"{notebook} in an untrusted JupyterLab:\n" + "\n".join(problems)


# the student's part: a wrong answer (post-multiplied, where fixed axes pre-multiply), then
# the right one, both in the numbers a1, a2, a3 that the set draws for each student
STUDENT_SET = "exercises/release/composition.ipynb"
STUDENT_PART = "compose_fixed"
WRONG = "R_fixed = rl.rotz(a1, degrees=True) @ rl.roty(a2, degrees=True) @ rl.rotx(a3, degrees=True)"
RIGHT = "R_fixed = rl.rotx(a3, degrees=True) @ rl.roty(a2, degrees=True) @ rl.rotz(a1, degrees=True)"


def test_a_student_works_an_exercise_set_with_the_keyboard(page, course, shot):
    from playwright.sync_api import expect

    cells = stored_cells(course, STUDENT_SET)
    first = lambda prefix: next(i for i, c in enumerate(cells)  # noqa: E731
                                if "".join(c["source"]).startswith(prefix))
    setup, answer = first("import "), first(f"# ANSWER {STUDENT_PART}")
    check = first(f"# CHECK {STUDENT_PART}")
    open_notebook(page, course, STUDENT_SET)
    cell(page, setup).locator(".jp-InputPrompt").click()  # select it, in command mode
    for _ in range(setup, answer):  # run it and what follows (the student's numbers)
        page.keyboard.press("Shift+Enter")
    expect(cell(page, setup).locator(".jp-InputPrompt")).to_contain_text("[1]")
    for typed, mark in ((WRONG, "✘"), (RIGHT, "✔")):
        cell(page, answer).locator(".cm-content").click()
        page.keyboard.press("ControlOrMeta+a")
        page.keyboard.type(f"# ANSWER {STUDENT_PART}\n{typed}")
        page.keyboard.press("Shift+Enter")  # runs the answer, selects the check below it
        page.keyboard.press("Shift+Enter")
        line = cell(page, check).locator(".jp-OutputArea")
        expect(line).to_contain_text(mark)
        shot(f"student-{'wrong' if mark == '✘' else 'right'}", cell(page, check))
        print(f"{mark} answer {typed!r}: {line.inner_text().strip()}")
    assert line.inner_text().strip().startswith("✔ Correct")
    problems = [f"JavaScript error: {e}" for e in page.errors]
    page.errors.clear()
    assert close_notebook(page), "the worked notebook was not marked modified"
    assert not problems, problems


def test_a_graded_class_report_opens_with_its_plots(browser, tmp_path, shot):
    """``report.html`` of a graded class, opened from disk, shows its plots
    (images loaded, inline SVG drawn) without a JavaScript error."""
    submissions = tmp_path / "submissions"
    submissions.mkdir()
    shutil.copy(ROOT / STUDENT_SET, submissions / "blank.ipynb")
    shutil.copy(ROOT / "exercises" / "source" / "composition.ipynb", submissions / "perfect.ipynb")
    out = tmp_path / "grades"
    subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "composition",
                    str(submissions), "--out", str(out)], check=True, cwd=ROOT,
                   stdin=subprocess.DEVNULL, capture_output=True)
    assert (out / "report.html").is_file(), f"grading wrote no report.html in {out}"
    report = browser.new_page()
    errors = []
    report.on("console", lambda m: m.type == "error" and errors.append(m.text))
    report.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
    report.goto((out / "report.html").as_uri())
    plots = report.evaluate("""() => [
        ...Array.from(document.images, i => ['img', i.complete ? i.naturalWidth : 0]),
        ...Array.from(document.querySelectorAll('svg'), s => ['svg',
            s.childElementCount && s.getBoundingClientRect().width])]""")
    shot("report", report)
    report.close()
    assert plots, "report.html has no plot"
    assert all(size > 0 for _, size in plots), f"plots not drawn ([kind, width]): {plots}"
    assert not errors, errors


# ---------------------------------------------------------------------------------------------
# the checks can fail: the same functions on deliberately broken notebooks


def write_broken_notebooks(folder):
    """Notebooks that each break one promise, to show that the checks see it, and lesson 1
    with its animation stored as an animated GIF, on which they pass."""
    folder.mkdir()
    lesson = json.loads((ROOT / LESSONS[0]).read_text())
    animation = lesson["cells"][animation_cell(ROOT, LESSONS[0])]
    lesson["metadata"]["kernelspec"]["display_name"] = "Python 3 (ipykernel)"
    animation["outputs"] = [{"output_type": "display_data", "metadata": {}, "data": {
        "text/plain": ["<Animation>"], "image/gif": tiny_gif()}}]
    (folder / "animated_gif.ipynb").write_text(json.dumps(lesson))
    # an output that only a script fills in (what matplotlib's to_jshtml does)
    animation["outputs"] = [{"output_type": "display_data", "metadata": {}, "data": {
        "text/plain": ["<Animation>"],
        "text/html": ['<img id="frame"><script>document.getElementById("frame").src = '
                      f'"data:image/gif;base64,{tiny_gif()}";</script>']}}]
    write_notebook(folder / "needs_javascript.ipynb", [animation])
    # a widget (only its text fallback shows without its JavaScript and state), maths MathJax
    # cannot typeset, and a kernelspec that JupyterLab rewrites to ipykernel's own
    widget = {"cell_type": "code", "execution_count": 1, "id": "widget", "metadata": {},
              "source": ["slider"], "outputs": [{
                  "output_type": "execute_result", "execution_count": 1, "metadata": {},
                  "data": {"text/plain": ["IntSlider(value=0)"],
                           "application/vnd.jupyter.widget-view+json": {
                               "model_id": "0123", "version_major": 2, "version_minor": 0}}}]}
    raw_maths = {"cell_type": "markdown", "id": "maths", "metadata": {},
                 "source": ["An unclosed $$R_{z,\\theta}"]}
    write_notebook(folder / "kernelspec_maths_widget.ipynb", [raw_maths, widget],
                   kernelspec={"display_name": "Python 3", "language": "python",
                               "name": "python3"})


def write_notebook(path, cells, kernelspec=None):
    """A notebook of ``cells`` with lesson 1's metadata, or another ``kernelspec``."""
    metadata = json.loads((ROOT / LESSONS[0]).read_text())["metadata"]
    metadata["kernelspec"] = kernelspec or metadata["kernelspec"]
    path.write_text(json.dumps({"cells": cells, "metadata": metadata, "nbformat": 4,
                                "nbformat_minor": 5}))


def tiny_gif():
    """A two-frame 8x8 animated GIF, base64."""
    from PIL import Image

    frames = [Image.new("P", (8, 8), color) for color in (1, 2)]
    buffer = io.BytesIO()
    frames[0].save(buffer, "GIF", save_all=True, append_images=frames[1:], duration=100, loop=0)
    return base64.b64encode(buffer.getvalue()).decode()


def test_the_checks_see_an_output_that_needs_javascript(page, course):
    path = "broken/needs_javascript.ipynb"
    open_notebook(page, course, path)
    problems = problems_on_page(page, course, path)
    assert any("not loaded" in p for p in problems), problems
    assert any("needs a script" in p for p in problems), problems
    assert animation_problems(page, course, path)
    close_notebook(page)


def test_the_checks_pass_lesson_1_once_its_animation_is_an_image(page, course):
    path = "broken/animated_gif.ipynb"
    open_notebook(page, course, path)
    assert animation_problems(page, course, path) == []
    assert problems_on_page(page, course, path) == []
    assert not is_modified(page) | close_notebook(page)  # its kernelspec is ipykernel's


def test_the_checks_see_a_rewritten_kernelspec_raw_maths_and_a_bare_widget(page, course):
    path = "broken/kernelspec_maths_widget.ipynb"
    open_notebook(page, course, path)
    problems = problems_on_page(page, course, path)
    assert any("text fallback" in p and "widget" in p for p in problems), problems
    assert any("maths not typeset" in p for p in problems), problems
    assert is_modified(page)
    assert close_notebook(page)


def test_no_course_file_changed_on_disk(lab, course, course_digest):
    """Opening, running and closing without saving changed no file (after the tests above)."""
    assert tree_digest(course) == course_digest


def test_kernels_ran_without_the_plain_tcp_warning(lab):
    """run.py's lab command provisions CurveZMQ keys, so no kernel warns that it talks over
    plain TCP (ipykernel prints that at every kernel start otherwise)."""
    log = lab.log()
    assert "Kernel started" in log
    assert "without encryption" not in log, "a kernel warned that it runs over plain TCP"
