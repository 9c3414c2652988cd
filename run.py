"""The course's two commands: ``python3 run.py lab`` opens it, ``python3 run.py test`` tests it.

Both first make sure ``.venv/`` holds what ``environment.txt`` pins for them (``lab``: its
[course] section; ``test``: [course] and [test]): the environment is created and installed on
the first run, and again only when ``environment.txt``, ``pyproject.toml``, ``setup.py`` or
rotlib's C loop changed since the last successful install (their hash is kept in
``.venv/environment.sha256``). A relaunch therefore starts JupyterLab in seconds instead of
re-running pip. Everything after the command word is passed on, to ``jupyter lab`` or to
``pytest`` (``python3 run.py test tests/test_basic.py -n 0``).

Standard library only: this file runs with any Python 3 before the environment exists.
"""
import hashlib
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent
VENV = ROOT / ".venv"
STAMP = "environment.sha256"  # in the environment folder
# what the installed environment is made of: the pins, and rotlib's own metadata (``-e .``)
ENVIRONMENT_FILES = ("environment.txt", "pyproject.toml", "setup.py", "rotlib/_kernel.c")
FIRST_LESSON = "notebooks/01_fixed_vs_current_frame.ipynb"
# JupyterLab's address of lesson 1 with its file browser at the course folder. It holds a query,
# which Jupyter's printed "copy and paste this URL" lines would break by appending "?token=";
# so the server's default URL is a plain path that redirects here (see the extension below).
LESSON_URL = f"/lab/tree/{FIRST_LESSON}?file-browser-path=/"
START_PATH = "/course"
EXTENSION = pathlib.Path(__file__).stem  # this file, imported by the server from the course folder
# JupyterLab settings of the course's lab, as defaults of the environment (not the user's home):
# no "Would you like to get notified about official Jupyter news?" over every lesson
LAB_SETTINGS = {"@jupyterlab/apputils-extension:notification": {"fetchNews": "false",
                                                                  "checkForUpdates": False}}


def venv_python(venv=VENV):
    """The interpreter of the course's virtual environment."""
    scripts = "Scripts" if os.name == "nt" else "bin"
    return venv / scripts / ("python.exe" if os.name == "nt" else "python")


SECTIONS = {"lab": ("course",), "test": ("course", "test")}
"""The sections of ``environment.txt`` each command needs: a learner's first start installs the
course alone; the test tools come with the first ``run.py test``."""


def requirements(sections, root=ROOT):
    """The lines of ``environment.txt`` in `sections` (``# [name]`` starts a section)."""
    chosen, section = [], None
    for line in (root / "environment.txt").read_text().splitlines():
        header = line.strip()
        if header.startswith("# [") and header.endswith("]"):
            section = header[3:-1]
        elif section in sections and line.split("#", 1)[0].strip():
            requirement = line.split("#", 1)[0].strip()
            # the list is read from inside the environment: the checkout by its full path
            chosen.append(f"-e {root}" if requirement == "-e ." else requirement)
    return chosen


def environment_hash(root=ROOT, sections=SECTIONS["test"]):
    """SHA-256 of what decides what is installed: the files, and the sections asked for."""
    digest = hashlib.sha256(" ".join(sections).encode() + b"\0")
    for name in ENVIRONMENT_FILES:
        digest.update(name.encode() + b"\0" + (root / name).read_bytes() + b"\0")
    return digest.hexdigest()


def environment_is_current(root=ROOT, venv=VENV, sections=SECTIONS["test"]):
    """True when ``venv`` was installed, completely, from the current environment files, with
    at least `sections` (an environment with the test tools serves the lab too)."""
    stamp = venv / STAMP
    if not (venv_python(venv).is_file() and stamp.is_file()):
        return False
    installed = stamp.read_text().split()
    return any(environment_hash(root, SECTIONS[name]) in installed
               for name in SECTIONS if set(sections) <= set(SECTIONS[name]))


def ensure_environment(root=ROOT, venv=VENV, sections=SECTIONS["test"]):
    """Create ``venv`` and install `sections` of ``environment.txt`` into it, unless it is
    already current.

    The stamp is written only after pip succeeded, so an interrupted install is redone.
    """
    if environment_is_current(root, venv, sections):
        return
    print(f"run.py: installing [{'] ['.join(sections)}] of environment.txt into {venv.name}/ "
          "(first run or changed pins: a few minutes)", flush=True)
    if not venv_python(venv).is_file():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    wanted = venv / "requirements.txt"  # inside the environment: the checkout stays clean
    wanted.write_text("\n".join(requirements(sections, root)) + "\n")
    subprocess.run([str(venv_python(venv)), "-m", "pip", "install", "--disable-pip-version-check",
                    "-r", str(wanted)], check=True, cwd=root, stdin=subprocess.DEVNULL)
    (venv / STAMP).write_text(environment_hash(root, sections) + "\n")


def install_lab_settings(venv=VENV):
    """Write ``LAB_SETTINGS`` into the environment's JupyterLab ``overrides.json``.

    JupyterLab reads ``{prefix}/share/jupyter/lab/settings/overrides.json`` as the defaults of
    every user of that environment; a setting a user changes still wins. Other plugins' entries
    already there are kept.
    """
    path = venv / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    try:
        settings = json.loads(path.read_text())
    except (OSError, ValueError):
        settings = {}
    for plugin, values in LAB_SETTINGS.items():
        settings[plugin] = {**settings.get(plugin, {}), **values}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(settings, indent=2) + "\n")


def is_root():
    """Whether this process runs as root (Docker and CI do), where Jupyter wants consent."""
    return hasattr(os, "geteuid") and os.geteuid() == 0


def lab_arguments():
    """The ``jupyter lab`` options of the course.

    - opens lesson 1, with the file browser at the course folder, not in ``notebooks/``;
    - ``--allow-root`` only as root: without it, JupyterLab refuses to start there;
    - kernels get CurveZMQ keys from the server (ipykernel's kernelspec declares support), so
      their sockets are encrypted; on plain TCP the kernel warns at every start.
    """
    arguments = [f"--ServerApp.jpserver_extensions={EXTENSION}=True",
                 f"--LabApp.default_url={START_PATH}",
                 "--KernelManager.transport_encryption=auto"]
    if is_root():
        arguments.append("--allow-root")
    return arguments


def command(name, extra=(), python=None):
    """The command line that ``run.py NAME`` runs once the environment is current.

    An option of ``lab_arguments`` that ``extra`` sets too is left out: the user's wins (Jupyter
    refuses an option given twice).
    """
    python = str(python or venv_python())
    if name == "lab":
        given = {option.split("=", 1)[0] for option in extra}
        ours = [option for option in lab_arguments() if option.split("=", 1)[0] not in given]
        return [python, "-m", "jupyterlab", *ours, *extra]
    if name == "test":
        return [python, "-m", "pytest", *extra]
    raise SystemExit(f"run.py: unknown command {name!r}; use 'lab' or 'test'")


def _jupyter_server_extension_points():
    """This file is also a Jupyter server extension (loaded by ``lab_arguments``)."""
    return [{"module": EXTENSION}]


def _load_jupyter_server_extension(serverapp):
    """Serve ``/course``: a redirect to lesson 1 that keeps the query (the login token)."""
    from jupyter_server.base.handlers import RedirectWithParams
    from jupyter_server.utils import url_path_join

    base = serverapp.web_app.settings["base_url"]
    serverapp.web_app.add_handlers(".*$", [(url_path_join(base, START_PATH), RedirectWithParams,
                                            {"url": url_path_join(base, LESSON_URL),
                                             "permanent": False})])


def main(argv):
    if not argv or argv[0] not in ("lab", "test"):
        raise SystemExit(__doc__.split("\n\n", 1)[0] + "\nusage: python3 run.py lab|test [ARGS...]")
    name, extra = argv[0], argv[1:]
    ensure_environment(sections=SECTIONS[name])
    install_lab_settings()   # the browser tests start the lab from this environment too
    os.chdir(ROOT)  # JupyterLab serves, and pytest collects, the course folder
    line = command(name, extra)
    if os.name == "nt":  # no exec on Windows: wait and pass the exit status on
        raise SystemExit(subprocess.call(line))
    os.execv(line[0], line)


if __name__ == "__main__":
    main(sys.argv[1:])
