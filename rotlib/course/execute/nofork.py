"""A kernel that cannot start processes: a system-call filter made by libseccomp.

The CPU budgets count the kernel's process tree as ``/proc`` shows it, and a child that
nobody waits for (``SIGCHLD`` ignored) is counted nowhere; a graded notebook needs no child
process. So the kernel, before ipykernel starts, loads a filter that refuses ``fork``,
``vfork`` and a ``clone`` that is not a new thread (``EPERM``), and answers ``clone3`` with
``ENOSYS`` (its flags are out of a filter's reach; the C library then falls back to
``clone``). Threads still start.

The same filter refuses the kernel keyrings (``add_key``, ``request_key``, ``keyctl``, as
Docker's default profile does): a user keyring is shared by every process of a uid and
outlives them, so a kernel could leave values there for its next run (the same student's
forbid run, or a classmate on the same worker slot), and the session keyring the kernel
inherits is the teacher's. And it refuses ``io_uring``, whose queued operations no per-call
rule sees.

The filter is built by libseccomp's own Python bindings (Debian's ``python3-seccomp``), not
by tables of our own; they are loaded from the system's ``dist-packages`` when the course's
environment does not have them, provided they were built for this Python's ABI. Without them
the kernel can still fork, and the grader says so on its first line.
"""
import errno
import functools
import glob
import importlib.machinery
import importlib.util
import sys

CLONE_THREAD = 0x00010000
REFUSED = ("add_key", "request_key", "keyctl", "io_uring_setup", "io_uring_enter",
           "io_uring_register")
"""System calls refused besides the new processes (see above)."""
DIST_PACKAGES = ("/usr/lib/python3/dist-packages",)


def _bindings():
    """libseccomp's module, or None."""
    try:
        import seccomp
        return seccomp
    except ImportError:
        pass
    for folder in DIST_PACKAGES:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            for path in glob.glob(f"{folder}/seccomp{suffix}"):
                spec = importlib.util.spec_from_file_location("seccomp", path)
                try:
                    module = importlib.util.module_from_spec(spec)
                    spec.loader.exec_module(module)
                except ImportError:
                    continue
                sys.modules.setdefault("seccomp", module)
                return module
    return None


@functools.cache
def available():
    """True if the filter can be built here."""
    return _bindings() is not None


def load():
    """Refuse new processes to this process and everything it starts from now on."""
    seccomp = _bindings()
    if seccomp is None:
        raise RuntimeError("libseccomp's Python bindings are missing (python3-seccomp)")
    refuse = seccomp.ERRNO(errno.EPERM)
    rules = seccomp.SyscallFilter(defaction=seccomp.ALLOW)
    rules.add_rule(refuse, "clone", seccomp.Arg(0, seccomp.MASKED_EQ, CLONE_THREAD, 0))
    rules.add_rule(seccomp.ERRNO(errno.ENOSYS), "clone3")
    for call in ("fork", "vfork") + REFUSED:
        rules.add_rule(refuse, call)
    rules.load()
