"""Containment helpers: hard limits, privilege drop, process trees, scratch folders.

The kernel's own side (:mod:`.kernel`) drops to its uid and sets hard limits it cannot raise
again (:func:`kernel_limits`): memory (:data:`MAX_MEMORY`), file size (:data:`MAX_FILE`),
processes (:data:`MAX_PROCESSES`), CPU time (the notebook's timeout), open files, no core
dumps. The grader's side finds and kills a kernel's whole process tree (:func:`kill_tree`)
and removes scratch folders without recursing in Python (:func:`remove_tree`).

These limits are per process: without cgroup v2 delegation (not available here) a kernel that
forks may use :data:`MAX_MEMORY` in each of its at most :data:`MAX_PROCESSES` processes.
"""
import ctypes
import os
import signal
import subprocess
import sys
import time

_PR_SET_CHILD_SUBREAPER = 36
_PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True)

MAX_MEMORY = 4 << 30
"""Address-space limit of a student's kernel (and of the grading child that reads its
messages): a runaway allocation fails with MemoryError instead of starving the machine."""
MAX_FILE = 256 << 20
"""Largest file a student's kernel may write."""
MAX_PROCESSES = 256
"""Processes and threads a student's kernel may have (its own uid's count)."""
MAX_OPEN_FILES = 1024
"""Open file descriptors of a student's kernel."""


def limit_resources():
    """Cap this process's memory at :data:`MAX_MEMORY` (a grading child: a runaway
    collection of output fails alone)."""
    set_limits({"RLIMIT_AS": MAX_MEMORY}, hard=False)


def kernel_limits(cpu_seconds):
    """The student's kernel's hard limits: memory, file size, processes, open files, no core
    dumps, and `cpu_seconds` of CPU time. Soft and hard values are equal: without
    CAP_SYS_RESOURCE (which a kernel never has) no limit can be raised again."""
    set_limits({"RLIMIT_AS": MAX_MEMORY, "RLIMIT_FSIZE": MAX_FILE, "RLIMIT_CORE": 0,
                "RLIMIT_NPROC": MAX_PROCESSES, "RLIMIT_NOFILE": MAX_OPEN_FILES,
                "RLIMIT_CPU": max(1, int(cpu_seconds))}, hard=True)


def set_limits(limits, hard):
    """Set each ``{name: value}`` resource limit (soft; also hard with `hard`), never above
    a hard limit already in place."""
    import resource
    for name, value in limits.items():
        which = getattr(resource, name)
        _, old_hard = resource.getrlimit(which)
        if old_hard != resource.RLIM_INFINITY:
            value = min(value, old_hard)
        resource.setrlimit(which, (value, value if hard else old_hard))


def drop_privileges(uid):
    """Become `uid` (and gid `uid`, no supplementary groups) for good: every capability goes
    with uid 0. Refuses to go on if any id is still 0 afterwards."""
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
    if 0 in os.getresuid() + os.getresgid() or os.getgroups():
        raise OSError(f"could not drop to uid {uid}")


def on_parent_death(signum):
    """Have `signum` sent to this process when its parent dies (and at once if it has)."""
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        _libc.prctl(_PR_SET_PDEATHSIG, signum, 0, 0, 0)
    if os.getppid() != parent:
        os.kill(os.getpid(), signum)


def become_subreaper():
    """Make orphaned descendants of this process re-parent to it (so they can be found)."""
    if sys.platform.startswith("linux"):
        _libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)


def _parents():
    """Map pid -> parent pid of every process visible in /proc."""
    parents = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat", "rb") as f:
                    stat = f.read()
            except OSError:
                continue
            # the command name is in parentheses and may contain spaces: split after it
            parents[int(name)] = int(stat[stat.rindex(b")") + 2:].split()[1])
    return parents


def descendants(pid):
    """Every process below `pid` in the process tree (children, grandchildren, ...)."""
    parents, found, frontier = _parents(), [], {pid}
    while frontier:
        children = [p for p, pp in parents.items() if pp in frontier and p not in found]
        found += children
        frontier = set(children)
    return found


def children(pid):
    """The children of `pid`, oldest first."""
    return sorted(p for p, pp in _parents().items() if pp == pid)


def kill_tree(pid, include_self=True, reap=True):
    """SIGKILL `pid` (unless `include_self` is False) and all its descendants, repeatedly.

    Repeats until none is left, so that a fork bomb racing the kill is caught too. With
    `reap`, this process collects its exited children (right for a child subreaper,
    :func:`become_subreaper`; wrong where other code waits for its own children).
    """
    for _ in range(50):
        victims = descendants(pid) + ([pid] if include_self else [])
        alive = [p for p in victims if _is_alive(p)]
        if not alive:
            return
        for p in alive:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        if reap:
            _reap()
        time.sleep(0.01)


def tree_cpu_seconds(pid):
    """CPU seconds `pid`, its descendants and the children they have reaped have used."""
    total = 0.0
    for p in [pid] + descendants(pid):
        try:
            with open(f"/proc/{p}/stat", "rb") as f:
                fields = f.read().rsplit(b")", 1)[1].split()
        except (OSError, IndexError):
            continue
        total += sum(int(v) for v in fields[11:15])   # utime stime cutime cstime
    return total / os.sysconf("SC_CLK_TCK")


def no_new_privileges():
    """No setuid program can give this process (and what it starts) more rights."""
    _libc.prctl(38, 1, 0, 0, 0)  # PR_SET_NO_NEW_PRIVS


def is_alive(pid):
    """True if `pid` runs and is not a zombie."""
    return _is_alive(pid)


def _is_alive(pid):
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read()
    except OSError:
        return False
    return stat[stat.rindex(b")") + 2:][:1] not in (b"Z", b"X")


def _reap():
    """Collect every exited child of this process without blocking."""
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            return


def scratch_folder():
    """A context manager: a fresh folder under the system temp folder (a ``Path``), removed
    with :func:`remove_tree` afterwards."""
    import contextlib
    import tempfile
    from pathlib import Path

    @contextlib.contextmanager
    def folder():
        path = tempfile.mkdtemp(prefix="rotlib-grade-")
        try:
            yield Path(path)
        finally:
            remove_tree(path)

    return folder()


def remove_tree(path):
    """Remove the folder `path` and everything in it; never raises, never follows a link.

    ``rm -rf --one-file-system`` walks the tree without recursion (any depth) and does not
    cross into another mount. In bubblewrap mode nothing of the kernel is in there (its space
    is a tmpfs that goes with the sandbox); in container mode a kernel running as its own uid
    may leave mode-000 folders, which ``rm`` as root removes, and, as root, immutable files:
    their flag is cleared first (``chattr -R -i``, when ``rm`` left something).
    """
    for attempt in range(2):
        try:
            subprocess.run(["rm", "-rf", "--one-file-system", "--", str(path)],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=600)
        except (OSError, subprocess.TimeoutExpired):
            pass
        if not os.path.lexists(path) or attempt:
            return
        _make_writable(path)


def _make_writable(path):
    """Give back what a kernel may have taken from the tree at `path`: its folders' modes
    (``chmod -R u+rwx``, links never followed) and the immutable and append-only flags."""
    for cmd in (["chmod", "-R", "u+rwx", "--", str(path)],
                ["chattr", "-R", "-f", "-i", "-a", "--", str(path)]):
        try:
            subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=600)
        except (OSError, subprocess.TimeoutExpired):
            pass
