"""Where a student's kernel runs: its own namespaces and user (bubblewrap), else Landlock alone.

With bubblewrap (``bwrap``, the sandbox of Flatpak) each kernel gets its own PID, network, IPC,
mount, UTS and cgroup namespaces, a new session, and dies with its parent. Its filesystem is a
minimal view: the Python installation and rotlib's package folder read-only, its scratch folder
the only writable place, a private ``/proc``, ``/dev`` and ``/tmp``. So it sees no other process
(no signal, ``ptrace``, ``prlimit``, ``setpriority`` or ``/proc/<pid>/environ`` of the grader or
of another student), reaches no network (not even localhost: the grader talks to it over unix
sockets in its scratch folder), and whatever it starts dies with it. Two ways to get there:

``"bwrap"`` (the grader is root: CI, Gradescope, Docker)
    bwrap runs without a user namespace; the kernel then drops to an unprivileged uid of its
    own (:func:`kernel_uid`, one per grading worker, so that process-count limits are not
    shared between students running at the same time) before any student code runs.
``"bwrap-userns"`` (the grader is an ordinary user)
    bwrap also makes a user namespace, in which the kernel is ``nobody`` (65534) with no
    capabilities; outside it is the grader's own uid, which it cannot use: it sees nothing.

Where neither works (no bwrap, user namespaces refused, ``ROTLIB_NO_BWRAP=1`` to rehearse it)
the kernel runs beside the grader under the Landlock rules of :mod:`.sandbox` (``"landlock"``),
or unconfined (``"none"``); :func:`weaker` says what is lost. ``ROTLIB_BWRAP_USERNS=1`` makes
a root grader use ``"bwrap-userns"``, to rehearse an unprivileged one.
"""
import functools
import os
import shutil
import subprocess
import sys
import tempfile

from . import sandbox, seccomp

KERNEL_UID_BASE = 61000
"""Kernels of grading worker k run as uid ``KERNEL_UID_BASE + k`` (root grader only)."""
SANDBOX_UID = 65534
"""The kernel's uid inside bwrap's user namespace (unprivileged grader)."""
_SYSTEM = ["/usr", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"]
_TMP_SIZE = 64 << 20  # the private /tmp and /dev/shm (RAM): the scratch folder is for files


RUN_BLOCK = 256
"""uids per grading run: two runs on one machine (shards, two sets at once) never share a
uid, so one run's kernels cannot use up another's process limit."""
_run = {}


def kernel_uid(slot):
    """The unprivileged uid of the kernels of grading worker `slot` (0, 1, ...) of this run:
    ``KERNEL_UID_BASE + RUN_BLOCK * run + slot``, with `run` a block of uids this grading
    process holds (a lock file under the system temp folder) while it lives."""
    if "block" not in _run:
        _run["block"] = _hold_uid_block()
    return KERNEL_UID_BASE + RUN_BLOCK * _run["block"] + slot


def _hold_uid_block(blocks=64):
    """The first block of kernel uids no other grading process holds (its lock is kept open
    until this process ends); block 0 if every lock is taken."""
    import fcntl
    import tempfile
    folder = os.path.join(tempfile.gettempdir(), "rotlib-kernel-uids")
    os.makedirs(folder, mode=0o700, exist_ok=True)
    for block in range(blocks):
        fd = os.open(os.path.join(folder, f"{block}.lock"), os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _run["fd"] = fd   # held, not closed: the lock lasts as long as this process
        return block
    return 0


@functools.cache
def mode():
    """How kernels are isolated on this machine: ``"bwrap"``, ``"bwrap-userns"``,
    ``"landlock"`` or ``"none"`` (tried once per process, by starting a sandboxed Python)."""
    return _probe()[0]


def why_not_bwrap():
    """Why bubblewrap is not used (a few words), or None if it is."""
    return _probe()[1]


@functools.cache
def _probe():
    fallback = "landlock" if sandbox.landlock_abi() else "none"
    if not sys.platform.startswith("linux"):
        return fallback, "not Linux"
    if os.environ.get("ROTLIB_NO_BWRAP"):
        return fallback, "ROTLIB_NO_BWRAP is set"
    if not shutil.which("bwrap"):
        return fallback, "bwrap is not installed (apt-get install bubblewrap)"
    # ROTLIB_BWRAP_USERNS=1: rehearse, as root, the mode of a grader without root
    root = os.geteuid() == 0 and not os.environ.get("ROTLIB_BWRAP_USERNS")
    tried = ["bwrap", "bwrap-userns"] if root else ["bwrap-userns"]
    errors = []
    with tempfile.TemporaryDirectory(prefix="rotlib-probe-") as scratch:
        for candidate in tried:
            error = _try(candidate, scratch)
            if error is None:
                return candidate, None
            errors.append(error)
    return fallback, "bwrap failed here: " + "; ".join(e[:120] for e in errors)


def _try(candidate, scratch):
    """None if a Python starts in the sandbox `candidate`, else why not."""
    test = "import os; os.setgroups([]); os.setresgid(*[{0}]*3); os.setresuid(*[{0}]*3)"
    code = test.format(kernel_uid(0)) if candidate == "bwrap" else "pass"
    argv = bwrap_argv(candidate, scratch, [sys.executable, "-S", "-c", code], {})
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    if proc.returncode == 0:
        return None
    return (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]


def weaker():
    """What is weaker than with bubblewrap, in one sentence (None with bubblewrap)."""
    if mode().startswith("bwrap"):
        return None
    what = ("Landlock alone" if mode() == "landlock"
            else "no confinement at all (no bubblewrap, no Landlock)")
    return (f"kernels run with {what} ({why_not_bwrap()}): they share the grader's user, "
            "process and network namespaces, so a kernel may see other processes in /proc "
            "(their command lines)"
            + ("" if mode() == "landlock" else ", and read and write any file the grader can")
            + ("; a seccomp filter still keeps it from changing their limits or priority"
               if seccomp.supported() else
               ", and change their priority or resource limits (no seccomp filter here)")
            + (", and as root it keeps uid 0 without capabilities" if os.geteuid() == 0
               else ""))


def rotlib_dir():
    """The folder of the rotlib package (the kernel imports it)."""
    import importlib.util
    return os.path.realpath(importlib.util.find_spec("rotlib").submodule_search_locations[0])


def cgroup_note():
    """Why kernels get no cgroup of their own here (memory and process count are capped by
    hard rlimits instead), in a few words."""
    try:
        with open("/sys/fs/cgroup/cgroup.controllers") as f:
            controllers = set(f.read().split())
    except OSError:
        return "no cgroup v2 hierarchy at /sys/fs/cgroup (v1 or hybrid)"
    missing = {"memory", "pids"} - controllers
    if missing:
        return "cgroup v2 has no " + " or ".join(sorted(missing)) + " controller here"
    return "cgroups are not used yet"


def _binds():
    """The folders the kernel needs to see, read-only: Python's prefixes, rotlib's package."""
    prefixes = {os.path.realpath(p) for p in (sys.prefix, sys.base_prefix,
                                              os.path.dirname(os.path.dirname(
                                                  os.path.realpath(sys.executable))))}
    paths = sorted(p for p in prefixes | {rotlib_dir()}
                   if not any(p == s or p.startswith(s + os.sep) for s in _SYSTEM))
    # a folder inside another needs no bind of its own (and must not hide its files)
    return [p for p in paths if not any(p != q and p.startswith(q + os.sep) for q in paths)]


def bwrap_argv(how, scratch, command, env):
    """The ``bwrap`` command line running `command` confined to `scratch`.

    Parameters
    ----------
    how : {"bwrap", "bwrap-userns"}
        See the module docstring.
    scratch : str
        The only writable folder, seen at its own path inside.
    command : list of str
        What runs inside (``sys.executable`` is visible at its own path).
    env : dict
        The whole environment inside (nothing else is inherited).

    With ``"bwrap"`` the command starts as root of no user namespace with CAP_SETUID and
    CAP_SETGID only, to drop to its uid (:func:`~.sandbox.drop_privileges`).
    """
    argv = ["bwrap", "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
            "--unshare-cgroup-try", "--die-with-parent", "--new-session", "--hostname", "grader",
            "--clearenv"]
    if how == "bwrap-userns":
        argv += ["--unshare-user", "--disable-userns", "--uid", str(SANDBOX_UID),
                 "--gid", str(SANDBOX_UID)]
    else:
        argv += ["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
    for path in _SYSTEM:
        if os.path.islink(path):
            argv += ["--symlink", os.readlink(path), path]
        elif os.path.isdir(path):
            argv += ["--ro-bind", path, path]
    for name in sandbox.ETC_FILES:
        argv += ["--ro-bind-try", f"/etc/{name}", f"/etc/{name}"]
    argv += ["--proc", "/proc", "--dev", "/dev",
             "--size", str(_TMP_SIZE), "--perms", "1777", "--tmpfs", "/tmp",
             "--size", str(_TMP_SIZE), "--perms", "1777", "--tmpfs", "/dev/shm"]
    binds = [(p, "--ro-bind") for p in _binds()] + [(os.path.realpath(scratch), "--bind")]
    made = {"/", "/tmp", "/dev", "/proc"} | {p for p in _SYSTEM}
    for path, _ in binds:  # parent folders readable by the kernel's user (bwrap makes 0700)
        for parent in _ancestors(path):
            if parent not in made:
                made.add(parent)
                argv += ["--perms", "0755", "--dir", parent]
    for path, flag in binds:
        argv += [flag, path, path]
    for key, value in sorted(env.items()):
        argv += ["--setenv", key, value]
    argv += ["--chdir", os.path.realpath(scratch), "--"]
    return argv + list(command)


def _ancestors(path):
    """'/a/b/c' -> ['/a', '/a/b']."""
    parts = path.strip("/").split("/")[:-1]
    return ["/" + "/".join(parts[:i]) for i in range(1, len(parts) + 1)]
