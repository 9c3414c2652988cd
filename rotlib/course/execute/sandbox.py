"""Containment for a student's kernel: limits, Landlock, process-tree kill.

The grader runs every submission in a fresh scratch folder under the system temp folder. The
student's kernel is started by :func:`kernel_main` (the ``argv`` of the kernelspec the grader
writes), inside bubblewrap's namespaces where :mod:`.isolation` found them usable. Before
ipykernel starts, and before any student code, it

- drops to its own unprivileged uid (:func:`drop_privileges`, root grader with bubblewrap);
- sets hard resource limits it cannot raise again (:func:`kernel_limits`): memory
  (:data:`MAX_MEMORY`), file size (:data:`MAX_FILE`), processes (:data:`MAX_PROCESSES`), CPU
  time (the notebook's timeout), open files, no core dumps;
- confines itself with Landlock: it may write only inside its own scratch folder (and
  ``/dev/null``), create no device node, read only what Python, numpy and rotlib need (the
  interpreter's prefix, system libraries, a few files of ``/etc``, ``/proc``, ``/sys``, the
  rotlib package) and its scratch folder, may not signal processes outside its sandbox
  (ABI >= 6) nor use TCP (ABI >= 4: the grader speaks to it over unix sockets);
- installs the seccomp filter of :mod:`.seccomp`: no ``prlimit``, ``setpriority``,
  ``sched_set*`` on any other process, no limit raised (and, still root, no capability).

Inside bubblewrap Landlock is a second wall; without it, Landlock is the only one. Landlock is
a Linux security module usable without privileges; where it is missing the kernel runs
unconfined and the grader says so (:func:`landlock_abi` tells in advance).
"""
import ctypes
import os
import signal
import sys
import time

from . import seccomp

# x86_64 and aarch64 share these numbers (they were added after the syscall tables merged).
_SYS_CREATE_RULESET, _SYS_ADD_RULE, _SYS_RESTRICT_SELF = 444, 445, 446
_CREATE_RULESET_VERSION = 1
_RULE_PATH_BENEATH = 1
_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_CHILD_SUBREAPER = 36
_PR_SET_PDEATHSIG = 1

_EXECUTE, _WRITE_FILE, _READ_FILE, _READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
_READ = _READ_FILE | _READ_DIR
_MAKE_CHAR, _MAKE_BLOCK = 1 << 6, 1 << 11
_SCOPE_SIGNAL = 1 << 1  # ABI 6: no signals to processes outside the domain
_SCOPE_ABSTRACT_UNIX = 1 << 0  # ABI 6: no abstract unix sockets outside the domain
_NET_TCP = (1 << 0) | (1 << 1)  # ABI 4: bind and connect TCP (no rule: neither allowed)

ETC_FILES = ["ld.so.cache", "ld.so.conf", "ld.so.conf.d", "localtime", "nsswitch.conf"]
"""What of ``/etc`` a kernel may read (the dynamic loader's cache, the time zone)."""
MAX_MEMORY = 4 << 30
"""Address-space limit of a student's kernel (and of the pytest process that collects its
output): a runaway allocation fails with MemoryError instead of starving the machine."""
MAX_FILE = 256 << 20
"""Largest file a student's kernel may write (its scratch folder is deleted afterwards)."""
MAX_PROCESSES = 256
"""Processes and threads a student's kernel may have (its own uid's count, with bubblewrap)."""
MAX_OPEN_FILES = 1024
"""Open file descriptors of a student's kernel."""
MAX_CELL_OUTPUT = 2 << 20
"""Characters of output a cell may print (beyond, dropped): a print in an endless loop would
otherwise bury the grader's process in gigabytes of output before the cell times out."""


def _fs_access(abi):
    """Every filesystem right the running kernel's Landlock ABI knows (bits 0..12, 13, 14, 15)."""
    nbits = 13 + (abi >= 2) + (abi >= 3) + (abi >= 5)
    return (1 << nbits) - 1


class _RulesetAttr(ctypes.Structure):
    _fields_ = [("handled_access_fs", ctypes.c_uint64), ("handled_access_net", ctypes.c_uint64),
                ("scoped", ctypes.c_uint64)]


class _PathBeneathAttr(ctypes.Structure):
    _pack_ = 1
    _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]


_libc = ctypes.CDLL(None, use_errno=True)


def _check(ret, what):
    if ret < 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{what}: {os.strerror(err)}")
    return ret


def landlock_abi():
    """The Landlock ABI version of the running Linux kernel, 0 if Landlock is unavailable
    (or switched off with the environment variable ``ROTLIB_NO_LANDLOCK=1``, to rehearse a
    machine without it)."""
    if not sys.platform.startswith("linux") or os.environ.get("ROTLIB_NO_LANDLOCK"):
        return 0
    ret = _libc.syscall(_SYS_CREATE_RULESET, None, ctypes.c_size_t(0),
                        ctypes.c_uint32(_CREATE_RULESET_VERSION))
    return max(ret, 0)


def restrict(rules):
    """Confine this process (and what it starts) to `rules`, irreversibly.

    Parameters
    ----------
    rules : list of (path, str)
        Paths and their rights: ``"d"`` list folders (not read files), ``"r"`` read,
        ``"rx"`` read and execute, ``"rw"`` read and write (everything: create, remove,
        truncate). Missing paths are skipped.

    Returns
    -------
    int
        The Landlock ABI used.

    Raises
    ------
    OSError
        If Landlock is unavailable or refuses the ruleset.
    """
    abi = landlock_abi()
    if abi < 1:
        raise OSError("Landlock is not available in this Linux kernel")
    everything = _fs_access(abi)
    no_devices = ~(_EXECUTE | _MAKE_CHAR | _MAKE_BLOCK)  # no mknod, even as root
    rights = {"d": _READ_DIR, "r": _READ, "rx": _READ | _EXECUTE, "rw": everything & no_devices}
    scoped = _SCOPE_SIGNAL | _SCOPE_ABSTRACT_UNIX if abi >= 6 else 0
    attr = _RulesetAttr(everything, _NET_TCP if abi >= 4 else 0, scoped)
    size = 24 if abi >= 6 else 16 if abi >= 4 else 8  # the struct as this ABI knows it
    fd = _check(_libc.syscall(_SYS_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size),
                              ctypes.c_uint32(0)), "landlock_create_ruleset")
    try:
        for path, mode in rules:
            _add_rule(fd, path, rights[mode])
        _check(_libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "prctl(NO_NEW_PRIVS)")
        _check(_libc.syscall(_SYS_RESTRICT_SELF, fd, ctypes.c_uint32(0)), "landlock_restrict_self")
    finally:
        os.close(fd)
    return abi


def _add_rule(ruleset_fd, path, access):
    try:
        pfd = os.open(path, os.O_PATH | os.O_CLOEXEC)
    except OSError:
        return
    try:
        if not os.path.isdir(path):  # file rules take only file rights
            access &= _EXECUTE | _WRITE_FILE | _READ_FILE | (1 << 14) | (1 << 15)
        rule = _PathBeneathAttr(access, pfd)
        _check(_libc.syscall(_SYS_ADD_RULE, ruleset_fd, ctypes.c_int(_RULE_PATH_BENEATH),
                             ctypes.byref(rule), ctypes.c_uint32(0)), f"landlock_add_rule({path})")
    finally:
        os.close(pfd)


def kernel_rules(scratch):
    """The Landlock rules of a student's kernel whose only writable folder is `scratch`."""
    import importlib.util
    rotlib_dir = importlib.util.find_spec("rotlib").submodule_search_locations[0]
    prefixes = {sys.prefix, sys.base_prefix, os.path.dirname(os.path.realpath(sys.executable))}
    system = ["/usr", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/opt"]
    rules = [(p, "rx") for p in sorted(prefixes) + system]
    etc = [f"/etc/{name}" for name in ETC_FILES]  # not /etc/shadow, even as root
    rules += [(p, "r") for p in etc + ["/proc", "/sys", "/dev/urandom", "/dev/random",
                                       "/dev/zero", rotlib_dir]]
    rules += [(p, "rw") for p in ["/dev/null", scratch]]
    return rules


def limit_resources():
    """Cap this process's memory at :data:`MAX_MEMORY` (the grader's pytest process: a
    runaway collection of output fails alone)."""
    _set_limits({"RLIMIT_AS": MAX_MEMORY}, hard=False)


def kernel_limits(cpu_seconds):
    """The student's kernel's hard limits: memory, file size, processes, open files, no core
    dumps, and `cpu_seconds` of CPU time. Soft and hard values are equal: without
    CAP_SYS_RESOURCE (which a kernel never has) no limit can be raised again."""
    _set_limits({"RLIMIT_AS": MAX_MEMORY, "RLIMIT_FSIZE": MAX_FILE, "RLIMIT_CORE": 0,
                 "RLIMIT_NPROC": MAX_PROCESSES, "RLIMIT_NOFILE": MAX_OPEN_FILES,
                 "RLIMIT_CPU": max(1, int(cpu_seconds))}, hard=True)


def _set_limits(limits, hard):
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


def cap_cell_output(limit=MAX_CELL_OUTPUT):
    """Make ipykernel drop what a cell prints beyond `limit` characters (with one notice)."""
    from ipykernel.iostream import OutStream
    write, state = OutStream.write, {"cell": None, "n": 0}

    def capped(stream, text):
        cell = stream.parent_header.get("msg_id")  # the header of the execute request
        if cell != state["cell"]:
            state.update(cell=cell, n=0)
        state["n"] += len(text)
        if state["n"] <= limit:
            return write(stream, text)
        if state["n"] - len(text) <= limit:
            write(stream, f"\n[output cut by the grader after {limit >> 20} MB]\n")
        return len(text)

    OutStream.write = capped


def kernel_main(argv=None):
    """Kernelspec entry point:
    ``python -m rotlib.course.execute.sandbox SCRATCH SETTINGS -f CONNECTION_FILE``.

    ``SETTINGS`` is JSON: ``{"uid": int or null, "cpu": seconds}``. Drops to ``uid`` if
    given, sets :func:`kernel_limits`, confines the process to `SCRATCH` with
    :func:`restrict` (unconfined with a note on stderr if Landlock is missing), then runs
    ipykernel in this same process.
    """
    import json
    argv = sys.argv[1:] if argv is None else argv
    scratch, settings, kernel_args = os.path.realpath(argv[0]), json.loads(argv[1]), argv[2:]
    if settings.get("uid") is not None:
        drop_privileges(settings["uid"])
    from ipykernel import kernelapp  # before Landlock: imports need no write access anyway
    kernel_limits(settings.get("cpu", 3600))
    cap_cell_output()
    keep_streams(kernelapp.IPKernelApp)
    if os.geteuid() == 0:  # a root grader without bubblewrap: uid 0 stays, powerless
        seccomp.drop_capabilities()
    try:
        restrict(kernel_rules(scratch))
    except OSError as exc:
        print(f"rotlib sandbox: running unconfined ({exc})", file=sys.stderr)
    _check(_libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "prctl(NO_NEW_PRIVS)")
    try:
        seccomp.install()  # no prlimit, setpriority ... on the grader or a neighbour
    except OSError as exc:
        print(f"rotlib sandbox: no seccomp filter ({exc})", file=sys.stderr)
    os.chdir(scratch)
    sys.argv = ["ipykernel_launcher"] + kernel_args
    kernelapp.launch_new_instance()


def keep_streams(app_class):
    """Keep the kernel's own ``sys.stdout``, ``sys.stderr`` and their ``write`` (as
    ``app_class.rotlib_streams``) once ipykernel has made them, so that the grader's probe
    guard can give them back even if the student's code replaced them."""
    init_io = app_class.init_io

    def init_and_keep(app):
        init_io(app)
        app_class.rotlib_streams = (sys.stdout, sys.stderr, type(sys.stdout).write)

    app_class.init_io = init_and_keep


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


def grandchildren(pid):
    """The children of the children of `pid`."""
    parents = _parents()
    children = {p for p, pp in parents.items() if pp == pid}
    return sorted(p for p, pp in parents.items() if pp in children)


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


_FS_IOC_GETFLAGS, _FS_IOC_SETFLAGS = 0x80086601, 0x40086602
_FS_IMMUTABLE_FL, _FS_APPEND_FL = 0x10, 0x20


def scratch_folder():
    """A context manager: a fresh folder under the system temp folder (a ``Path``), removed
    with :func:`remove_tree` afterwards, whatever a kernel did to its contents."""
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

    A student's kernel may leave files and folders of mode 000, device nodes, FIFOs, and as
    root (without bubblewrap) immutable or append-only files (``chattr +i``): each is made
    removable (mode, file flags) and removed. What still cannot be removed is left.
    """
    import shutil

    def fix(function, name, exc_info):
        for target in {name, os.path.dirname(name)}:
            _make_removable(target)
        try:
            if os.path.isdir(name) and not os.path.islink(name):
                shutil.rmtree(name, ignore_errors=True)
            else:
                os.unlink(name)
        except OSError:
            pass

    for _ in range(2):
        try:
            shutil.rmtree(path, onerror=fix)
        except OSError:
            pass
        if not os.path.lexists(path):
            return


def _make_removable(path):
    """Clear the immutable and append-only flags of `path` and give its owner full rights
    (only on a real file or folder: a link, device or FIFO is never opened)."""
    import array
    import fcntl
    import stat
    try:
        mode = os.lstat(path).st_mode
    except OSError:
        return
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        return
    try:
        os.chmod(path, 0o700)
    except OSError:
        pass
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return
    try:
        flags = array.array("i", [0])  # the kernel reads and writes an int
        fcntl.ioctl(fd, _FS_IOC_GETFLAGS, flags)
        if flags[0] & (_FS_IMMUTABLE_FL | _FS_APPEND_FL):
            flags[0] &= ~(_FS_IMMUTABLE_FL | _FS_APPEND_FL)
            fcntl.ioctl(fd, _FS_IOC_SETFLAGS, flags)
            os.chmod(path, 0o700)
    except OSError:
        pass
    finally:
        os.close(fd)


KERNEL_ERROR = "kernel-error.txt"
"""The file in the scratch folder where a kernel that failed to start says why."""


def run_kernel(argv):
    """:func:`kernel_main`; if it raises, its traceback goes to :data:`KERNEL_ERROR` in the
    scratch folder (``argv[0]``), where the grader reads it (with a size limit)."""
    try:
        kernel_main(argv)
    except BaseException:  # noqa: BLE001 -- leave a trace where the grader can read it
        import traceback
        with open(os.path.join(argv[0], KERNEL_ERROR), "w") as f:
            f.write(traceback.format_exc()[-2000:])
        raise


if __name__ == "__main__":
    run_kernel(sys.argv[1:])
