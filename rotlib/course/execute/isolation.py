"""Where a student's kernel runs: bubblewrap, a declared container, or (trusted notebooks) as is.

Three modes, chosen once per grading run (:func:`choose`) and recorded in every result:

``"bwrap"`` (the default where bubblewrap runs)
    Each kernel gets its own PID, network, IPC, mount, UTS and cgroup namespaces, a new
    session, and dies with its parent. Its filesystem is a minimal read-only view (the system,
    the Python installation, rotlib's package folder); its only writable space is a tmpfs of
    :data:`KERNEL_SPACE` bytes at ``/kernel`` (bubblewrap's ``--size`` with ``--tmpfs``), so
    filling the disk stops with ENOSPC and nothing it writes outlives it. The grader reaches
    the kernel's unix sockets (ZMQ's ``ipc`` transport) through ``/proc/PID/root`` of the
    sandbox, so no folder of the host is writable inside. A root grader starts bwrap without
    a user namespace and the kernel drops to an unprivileged uid of its own
    (:func:`kernel_uid`); an ordinary user's bwrap makes a user namespace in which the kernel
    is ``nobody`` without capabilities.
``"container"`` (declared with ``--sandbox container``, as Gradescope's ``run_autograder`` does)
    One container per submission is the boundary. Inside it the kernel still runs as an
    unprivileged uid with hard limits, in a folder of its own, and cannot write the grader's
    files; where it could not (the grader is not root, or that uid cannot start this
    Python), :func:`choose` refuses.
``"none"`` (``--unsafe``)
    The kernel runs as the grader's user with hard limits only: for notebooks you trust.

Without a working bubblewrap and without one of those flags, :func:`choose` refuses
(:class:`Unavailable`, one line naming the three ways out). Memory and process count are per
process (hard rlimits, :mod:`.sandbox`): this machine has no cgroup v2 delegation, so a kernel
that forks may hold :data:`~.sandbox.MAX_MEMORY` in each of its processes, at most
:data:`~.sandbox.MAX_PROCESSES` of them.
"""
import fcntl
import functools
import os
import shutil
import stat
import subprocess
import sys
import tempfile

from . import nofork, sandbox

MODES = ("bwrap", "container", "none")
KERNEL_UID_BASE = 61000
"""Kernels of grading worker k run as uid ``KERNEL_UID_BASE + RUN_BLOCK * run + k`` (root)."""
RUN_BLOCK = 256
"""uids per grading run: two runs on one machine never share a uid (nor a process limit)."""
SANDBOX_UID = 65534
"""The kernel's uid inside bwrap's user namespace (unprivileged grader)."""
KERNEL_SPACE = 512 << 20
"""Bytes of the tmpfs that is the kernel's only writable space in bwrap mode."""
KERNEL_DIR = "/kernel"
"""Where that tmpfs is, inside the sandbox (short: ZMQ's socket paths are at most 107 bytes)."""
CONNECTION = "/connection.json"
"""The kernel's connection file, bound read-only inside the sandbox."""
_SYSTEM = ["/usr", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"]
_TMP_SIZE = 64 << 20  # the private /tmp and /dev/shm (RAM)
ETC_FILES = ["ld.so.cache", "ld.so.conf", "ld.so.conf.d", "localtime", "nsswitch.conf"]
"""What of ``/etc`` a kernel may read (the dynamic loader's cache, the time zone)."""

FIXES = ("install bubblewrap (apt-get install bubblewrap), run each submission in a container "
         "with --sandbox container, or pass --unsafe for notebooks you trust")


class Unavailable(Exception):
    """No isolation mode can be used as asked; the message is one line for the terminal."""


_chosen = {}


def choose(sandbox_flag=None, unsafe=False):
    """Decide this run's mode: ``"none"`` with `unsafe`, ``"container"`` with
    ``sandbox_flag == "container"``, else ``"bwrap"`` if it works here.

    Raises
    ------
    Unavailable
        If bubblewrap was wanted but cannot run (the message names the three fixes).
    """
    if unsafe:
        how = "none"
    elif sandbox_flag == "container":
        problem = why_not_container()
        if problem:
            raise Unavailable(f"cannot grade in container mode: {problem}")
        how = "container"
    else:
        problem = why_not_bwrap()
        if problem:
            raise Unavailable(f"cannot isolate the kernels: {problem}; {FIXES}")
        how = "bwrap"
    _chosen["mode"] = how
    return how


def mode():
    """The mode chosen by :func:`choose` (``"bwrap"`` if none was chosen and it works)."""
    if "mode" not in _chosen:
        choose()
    return _chosen["mode"]


def describe():
    """One line for the terminal: the mode and what it holds."""
    how = mode()
    if how == "bwrap":
        user = "as nobody in a user namespace" if _userns() else "as its own unprivileged uid"
        return (f"isolation: bwrap (each kernel in its own namespaces, {user}, with hard "
                f"limits and a {KERNEL_SPACE >> 20} MB tmpfs as its only writable space; "
                "memory and processes limited per process: no cgroup v2 here; "
                f"{_forking()})")
    if how == "container":
        return ("isolation: container (declared: the container is the boundary; the kernel "
                f"runs with hard limits as its own unprivileged uid; {_forking()})")
    return ("isolation: none (--unsafe: kernels run as the grader's user, with hard limits "
            "only; for notebooks you trust)")


def forks_refused():
    """Does this run's kernel load :mod:`.nofork`'s filter (a sandboxed mode, libseccomp
    here)?"""
    return mode() in ("bwrap", "container") and nofork.available()


def why_not_bwrap():
    """Why bubblewrap cannot isolate kernels here (a few words), or None if it can."""
    return _probe()


@functools.cache
def _probe():
    if not sys.platform.startswith("linux"):
        return "not Linux"
    if not shutil.which("bwrap"):
        return "bubblewrap is not installed"
    with tempfile.TemporaryDirectory(prefix="rotlib-probe-") as scratch:
        conn = os.path.join(scratch, "c.json")
        with open(conn, "w") as f:
            f.write("{}")
        code = ("import os\nif os.getuid() == 0:\n    os.setgroups([]); "
                f"os.setresgid(*[{kernel_uid(0)}]*3); os.setresuid(*[{kernel_uid(0)}]*3)\n"
                f"open('{KERNEL_DIR}/x', 'w').write('x')")
        argv = bwrap_argv(conn, [os.path.abspath(sys.executable), "-S", "-c", code], {})
        try:
            proc = subprocess.run(argv, capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return f"bwrap failed here ({str(exc)[:120]})"
    if proc.returncode == 0:
        return None
    last = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
    return f"bwrap failed here ({last[:120]})"


def _forking():
    return ("new processes refused (seccomp)" if forks_refused() else
            "the kernel may start processes, whose CPU the budgets may miss: install "
            "python3-seccomp")


def why_not_container():
    """Why container mode cannot keep the kernel from the grader's files here, or None: the
    kernel must run as an unprivileged uid of its own, so the grader must be root and that
    uid able to start this Python."""
    if os.geteuid() != 0:
        return ("the grader is not root, so the kernel would run as the grader's user and "
                "could write its results; run the grader as root in the container")
    problem = why_no_kernel_uid()
    if problem:
        return (f"{problem}, so the kernel would run as root and could write the grader's "
                "results; install Python where every user may run it (as in /usr or /opt)")
    return None


def _userns():
    """Does bwrap make a user namespace (the grader is not root, or rehearses it with
    ``ROTLIB_BWRAP_USERNS=1``)?"""
    return os.geteuid() != 0 or bool(os.environ.get("ROTLIB_BWRAP_USERNS"))


def uid_for(slot):
    """The uid the kernels of worker `slot` drop to, or None (they keep the grader's, or
    bubblewrap's user namespace makes them nobody)."""
    how = mode()
    if os.geteuid() != 0 or how == "none" or (how == "bwrap" and _userns()):
        return None
    return kernel_uid(slot)


@functools.cache
def why_no_kernel_uid():
    """Why a kernel cannot run as its own uid without bubblewrap (container mode), or None:
    that uid must be able to start this Python (not so when it lives under a folder only
    root may enter, such as ``/root``)."""
    uid = kernel_uid(0)
    with tempfile.TemporaryDirectory(prefix="rotlib-probe-") as scratch:
        os.chmod(scratch, 0o711)
        os.mkdir(os.path.join(scratch, "k"), 0o700)
        os.chown(os.path.join(scratch, "k"), uid, uid)
        code = f"import os; os.chdir({os.path.join(scratch, 'k')!r})"
        try:
            proc = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True,
                                  timeout=30, cwd="/", user=uid, group=uid, extra_groups=[])
        except (OSError, subprocess.SubprocessError) as exc:
            return f"uid {uid} cannot start {sys.executable} ({str(exc)[:80]})"
    return None if proc.returncode == 0 else f"uid {uid} cannot start {sys.executable}"


_run = {}


def kernel_uid(slot):
    """The unprivileged uid of the kernels of grading worker `slot` (0, 1, ...) of this run,
    in a block of uids this grading process holds (a lock file) while it lives."""
    if "block" not in _run:
        _run["block"] = _hold_uid_block()
    return KERNEL_UID_BASE + RUN_BLOCK * _run["block"] + slot


def private_folder(name):
    """``TMP/name``: a folder owned by this user, mode 0700, made if missing. One that is
    not ours, not a folder, or open to others (planted on a shared /tmp) is not used: a
    fresh private folder is made instead."""
    path = os.path.join(tempfile.gettempdir(), name)
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return tempfile.mkdtemp(prefix=name + "-")
    info = os.lstat(path)
    if (not stat.S_ISDIR(info.st_mode) or info.st_uid != os.geteuid()
            or info.st_mode & 0o077):
        return tempfile.mkdtemp(prefix=name + "-")
    return path


def _hold_uid_block(blocks=64):
    """The first block of kernel uids no other grading process holds; its lock stays open
    (held) until this process ends. An entry that is not a plain file of ours is skipped."""
    folder = private_folder("rotlib-kernel-uids")
    for block in range(blocks):
        try:
            fd = os.open(os.path.join(folder, f"{block}.lock"),
                         os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
        except OSError:
            continue
        info = os.fstat(fd)
        try:
            if not stat.S_ISREG(info.st_mode) or info.st_uid != os.geteuid():
                raise OSError("not our lock")
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _run["fd"] = fd
        return block
    return 0


def rotlib_dir():
    """The folder of the rotlib package (the kernel imports it)."""
    import importlib.util
    return os.path.realpath(importlib.util.find_spec("rotlib").submodule_search_locations[0])


def _binds():
    """The folders the kernel needs to see, read-only: Python's prefixes, rotlib's package."""
    prefixes = {os.path.realpath(p) for p in (sys.prefix, sys.base_prefix,
                                              os.path.dirname(os.path.dirname(
                                                  os.path.realpath(sys.executable))))}
    paths = sorted(p for p in prefixes | {rotlib_dir()}
                   if not any(p == s or p.startswith(s + os.sep) for s in _SYSTEM))
    return [p for p in paths if not any(p != q and p.startswith(q + os.sep) for q in paths)]


def bwrap_argv(connection_file, command, env, overlays=()):
    """The ``bwrap`` command line running `command` in the sandbox of this module.

    Parameters
    ----------
    connection_file : str
        The kernel's connection file (host path), seen read-only at :data:`CONNECTION`.
    command : list of str
        What runs inside (``sys.executable`` is visible at its own path).
    env : dict
        The whole environment inside (nothing else is inherited).
    overlays : sequence of (str, str)
        ``(host path, path inside)`` bound read-only over what is there (the stripped copy of
        rotlib of a part with ``forbid=``).

    As root, `command` starts as root of no user namespace with CAP_SETUID and CAP_SETGID
    only, to drop to its uid (:func:`~.sandbox.drop_privileges`).
    """
    argv = ["bwrap", "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
            "--unshare-cgroup-try", "--die-with-parent", "--new-session", "--hostname", "grader",
            "--clearenv"]
    if _userns():
        argv += ["--unshare-user", "--disable-userns", "--uid", str(SANDBOX_UID),
                 "--gid", str(SANDBOX_UID)]
    else:
        argv += ["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
    for path in _SYSTEM:
        if os.path.islink(path):
            argv += ["--symlink", os.readlink(path), path]
        elif os.path.isdir(path):
            argv += ["--ro-bind", path, path]
    for name in ETC_FILES:
        argv += ["--ro-bind-try", f"/etc/{name}", f"/etc/{name}"]
    argv += ["--proc", "/proc", "--dev", "/dev",
             "--size", str(_TMP_SIZE), "--perms", "1777", "--tmpfs", "/tmp",
             "--size", str(_TMP_SIZE), "--perms", "1777", "--tmpfs", "/dev/shm",
             "--size", str(KERNEL_SPACE), "--perms", "1777", "--tmpfs", KERNEL_DIR]
    binds = _binds()
    made = {"/", "/tmp", "/dev", "/proc", KERNEL_DIR, *_SYSTEM}
    for path in binds:  # parent folders readable by the kernel's user (bwrap makes 0700)
        for parent in _ancestors(path):
            if parent not in made:
                made.add(parent)
                argv += ["--perms", "0755", "--dir", parent]
    for path in binds:
        argv += ["--ro-bind", path, path]
    for host, inside in overlays:
        argv += ["--ro-bind", host, inside]
    argv += ["--ro-bind", connection_file, CONNECTION]
    for key, value in sorted(env.items()):
        argv += ["--setenv", key, value]
    argv += ["--chdir", KERNEL_DIR, "--"]
    return argv + list(command)


def _ancestors(path):
    """'/a/b/c' -> ['/a', '/a/b']."""
    parts = path.strip("/").split("/")[:-1]
    return ["/" + "/".join(parts[:i]) for i in range(1, len(parts) + 1)]


def sandbox_root(bwrap_pid, timeout=10.0):
    """``/proc/PID/root`` of the sandbox started by the ``bwrap`` process `bwrap_pid` (its
    child, the namespace's init, holds the sandbox's mounts), once that child exists."""
    import time
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        children = sandbox.children(bwrap_pid)
        if children:
            return f"/proc/{children[0]}/root"
        if not sandbox.is_alive(bwrap_pid):
            break
        time.sleep(0.005)
    return None
