"""A stand-in for a grading container (Gradescope's) on a host where it differs from one.

Container mode runs the kernel as an unprivileged uid, which must be able to start the
grader's Python; on a machine whose Python lives under a folder only root may enter (a pyenv
under ``/root``, mode 0700) the grader refuses that mode. A real container installs Python
where every user may run it. :func:`prefix` gives the command prefix that makes such a view
with bubblewrap: the host's own tree, with that folder replaced by an empty one that others
may cross and the Python bound back into it. The grader inside is still root, adds no
namespaces of its own and drops the kernel's uid, as in a container.
"""
import contextlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

COURSE = pathlib.Path(__file__).resolve().parents[1]

def _closed_ancestor(path):
    """The first folder above `path` that others may not cross, or None."""
    parts = os.path.realpath(path).split(os.sep)
    for k in range(2, len(parts)):
        folder = os.sep.join(parts[:k])
        if not os.stat(folder).st_mode & 0o001:
            return folder
    return None


def _crossable(folder):
    return bool(os.stat(folder).st_mode & 0o001)


def prefix():
    """The command prefix (a list, empty if the host is already like a container), or None
    if no such view can be made here (not root, or no bubblewrap). A ``/tmp`` others may not
    enter (mode 1700, as on some hosts) is replaced by a container's own, mode 1777."""
    base = os.path.realpath(sys.base_prefix)
    closed = _closed_ancestor(os.path.join(base, "bin"))
    if closed is None and _crossable("/tmp"):
        return []
    if os.geteuid() != 0 or not shutil.which("bwrap"):
        return None
    argv = ["bwrap", "--bind", "/", "/"]
    if closed is not None:
        top = os.path.join(closed, os.path.relpath(base, closed).split(os.sep)[0])
        argv += ["--tmpfs", closed, "--ro-bind", top, top]
    if not _crossable("/tmp"):
        argv += ["--perms", "1777", "--tmpfs", "/tmp"]
        for keep in sorted({os.path.realpath(sys.prefix), str(COURSE)}):
            if keep.startswith("/tmp/"):   # a checkout or venv under /tmp stays in view
                argv += ["--bind", keep, keep]
    argv += ["--dev-bind", "/dev", "/dev", "--proc", "/proc", "--"]
    probe = subprocess.run(argv + ["true"], capture_output=True)
    return argv if probe.returncode == 0 else None


@contextlib.contextmanager
def open_folder():
    """A fresh folder every user may cross (pytest's own are 0700), outside any ``/tmp``
    :func:`prefix` replaces: in a container, the kernel's uid reaches its scratch folder and
    the autograder's venv."""
    base = next((d for d in (tempfile.gettempdir(), "/tmp", "/var/tmp") if _crossable(d)), None)
    path = tempfile.mkdtemp(prefix="rotlib-container-", dir=base)
    os.chmod(path, 0o711)
    try:
        yield pathlib.Path(path)
    finally:
        subprocess.run(["rm", "-rf", "--one-file-system", path], check=False)
