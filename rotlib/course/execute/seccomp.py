"""No reach into other processes: a seccomp filter and no capabilities for a student's kernel.

Landlock (:mod:`.sandbox`) confines files, TCP and signals, and its ptrace rule covers
``/proc/<pid>/environ``, ``mem`` and ``process_vm_*``. It does not cover the syscalls that
change *another* process of the same user: ``prlimit`` (a kernel beside the grader could set
the grader's open-file limit to 0 and stop the whole class), ``setpriority``, the
``sched_set*`` family, ``ioprio_set`` and ``migrate_pages``. Only a PID namespace or another
user hides the grader from them (bubblewrap gives both); this filter closes them everywhere,
so that the fallback without bubblewrap holds too:

- ``prlimit`` may name only the calling process (pid 0 or its own pid): a kernel beside the
  grader could otherwise set the grader's open-file limit to 0 and stop the whole class;
- the scheduling calls may name the calling process, its threads and its children: pid 0,
  or a pid from its own up (libzmq sets its threads' scheduling by thread id). The grader's
  processes are older, so their pids are lower, unless the pid counter wrapped around at
  ``/proc/sys/kernel/pid_max`` since they started: then a kernel could still lower a
  grader process's priority (a slowdown, never a wrong grade). Bubblewrap has no such gap;
- no resource limit can be changed (:func:`.sandbox.kernel_limits` set them before), read
  ones can;
- ``setpriority`` and ``ioprio_set`` must name a process, not a process group or a user;
- ``ptrace``, ``process_vm_readv/writev``, ``kcmp``, ``pidfd_getfd`` and ``perf_event_open``
  are refused outright;
- nothing sent anywhere but on sockets the grader connected to: no ``connect`` at all (the
  kernel only binds the unix sockets the grader connects to), no ``sendto`` with an address
  (except a 12-byte netlink one: glibc's ``getifaddrs``, which libzmq calls, asks the Linux
  kernel that way), no ``sendmsg``/``sendmmsg``; so no UDP out of the machine and no unix socket of another
  service (Landlock stops TCP and abstract unix sockets only). Sockets can still be made:
  libzmq opens a UDP socket to list network interfaces.

A refused call fails with ``EPERM``, as a student would see from any permission check.
:func:`drop_capabilities` is for a kernel that is still root (a root grader without
bubblewrap): uid 0 stays, every capability goes, so it can no longer raise its limits, bypass
file permissions, load modules or reboot the machine.
"""
import ctypes
import os
import platform
import struct

_PR_CAPBSET_DROP, _PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL = 24, 47, 4
_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER = 22, 2
_CAPABILITY_VERSION_3 = 0x20080522

_RET_ALLOW, _RET_EPERM, _RET_KILL = 0x7FFF0000, 0x00050000 | 1, 0x80000000
_LD_ABS, _JEQ, _JGE, _JSET, _RET = 0x20, 0x15, 0x35, 0x45, 0x06

# audit arch, seccomp syscall, then the numbers of each syscall by name
_TABLES = {
    "x86_64": (0xC000003E, 317, dict(
        ptrace=101, process_vm_readv=310, process_vm_writev=311, kcmp=312, pidfd_getfd=438,
        perf_event_open=298, setrlimit=160, prlimit64=302, setpriority=141,
        sched_setaffinity=203, sched_setscheduler=144, sched_setparam=142, sched_setattr=314,
        ioprio_set=251, migrate_pages=256, move_pages=279, connect=42, sendto=44, sendmsg=46,
        sendmmsg=307)),
    "aarch64": (0xC00000B7, 277, dict(
        ptrace=117, process_vm_readv=270, process_vm_writev=271, kcmp=272, pidfd_getfd=438,
        perf_event_open=241, setrlimit=164, prlimit64=261, setpriority=140,
        sched_setaffinity=122, sched_setscheduler=119, sched_setparam=118, sched_setattr=274,
        ioprio_set=30, migrate_pages=238, move_pages=239, connect=203, sendto=206, sendmsg=211,
        sendmmsg=269)),
}
_REFUSED = ("ptrace", "process_vm_readv", "process_vm_writev", "kcmp", "pidfd_getfd",
            "perf_event_open", "setrlimit", "connect", "sendmsg", "sendmmsg")
_PRIO_PROCESS, _IOPRIO_WHO_PROCESS = 0, 1
_SOCKADDR_NL = 12  # sizeof(struct sockaddr_nl); an IPv4 address is 16, IPv6 28
#: syscall: (argument index, the only value it may have): "which" must name a process
_WHICH = {"setpriority": (0, _PRIO_PROCESS), "ioprio_set": (0, _IOPRIO_WHO_PROCESS)}
#: syscall: the index of its pid argument (ioprio_set and setpriority: ``who``, after ``which``)
_SELF_ONLY = {"prlimit64": 0, "sched_setaffinity": 0, "sched_setscheduler": 0,
              "sched_setparam": 0, "sched_setattr": 0, "migrate_pages": 0, "move_pages": 0,
              "setpriority": 1, "ioprio_set": 1}

_libc = ctypes.CDLL(None, use_errno=True)


def supported():
    """Whether this machine's architecture has a filter here (x86_64, aarch64 Linux)."""
    return platform.system() == "Linux" and platform.machine() in _TABLES


def _arg(i, high=False):
    """Offset of the low (or high) 32 bits of syscall argument i in ``struct seccomp_data``."""
    return 16 + 8 * i + (4 if high else 0)


def program(pid):
    """The filter for a process `pid`, as a list of ``(code, jt, jf, k)`` BPF instructions."""
    arch, _, numbers = _TABLES[platform.machine()]
    out, fixups = [], []            # fixups: (index, "jt" or "jf", label)
    labels = {}

    def emit(code, k, jt=None, jf=None):
        for field, label in (("jt", jt), ("jf", jf)):
            if label is not None:
                fixups.append((len(out), field, label))
        out.append([code, 0, 0, k])

    emit(_LD_ABS, 4)                                   # arch
    emit(_JEQ, arch, jf="kill")
    emit(_LD_ABS, 0)                                   # syscall number
    if platform.machine() == "x86_64":
        emit(_JSET, 0x40000000, jt="deny")             # the x32 ABI: another table
    for name in _REFUSED:
        emit(_JEQ, numbers[name], jt="deny")
    for name in _SELF_ONLY:
        emit(_JEQ, numbers[name], jt=name)
    emit(_JEQ, numbers["sendto"], jf="allow")          # sendto: no address (= send), or
    emit(_LD_ABS, _arg(5))                             # a netlink one (12 bytes: the
    emit(_JEQ, _SOCKADDR_NL, jt="allow")               # Linux kernel, for getifaddrs)
    emit(_LD_ABS, _arg(4))
    emit(_JEQ, 0, jf="deny")
    emit(_LD_ABS, _arg(4, high=True))
    emit(_JEQ, 0, jf="deny")
    labels["allow"] = len(out)
    emit(_RET, _RET_ALLOW)
    for name, i in _SELF_ONLY.items():
        labels[name] = len(out)
        if name in _WHICH:                             # a process, not a group or a user
            index, value = _WHICH[name]
            emit(_LD_ABS, _arg(index))
            emit(_JEQ, value, jf="deny")
        emit(_LD_ABS, _arg(i))                         # pid_t: the low 32 bits
        emit(_JEQ, 0, jt=f"{name}:ok")
        if name == "prlimit64":                        # exactly itself
            emit(_JEQ, pid, jt=f"{name}:ok", jf="deny")
        else:                                          # itself, its threads and children
            emit(_JGE, pid, jt=f"{name}:ok", jf="deny")
        labels[f"{name}:ok"] = len(out)
        if name == "prlimit64":                        # reading only: new_limit == NULL
            emit(_LD_ABS, _arg(2))
            emit(_JEQ, 0, jf="deny")
            emit(_LD_ABS, _arg(2, high=True))
            emit(_JEQ, 0, jf="deny")
        emit(_RET, _RET_ALLOW)
    labels["deny"] = len(out)
    emit(_RET, _RET_EPERM)
    labels["kill"] = len(out)
    emit(_RET, _RET_KILL)
    for index, field, label in fixups:
        offset = labels[label] - index - 1
        if not 0 <= offset < 256:
            raise ValueError(f"seccomp program: jump to {label} out of range")
        out[index][1 if field == "jt" else 2] = offset
    return [tuple(ins) for ins in out]


def install():
    """Install the filter on this process and all its threads, for good (needs
    ``no_new_privs``, which :func:`.sandbox.restrict` sets, or CAP_SYS_ADMIN).

    Raises
    ------
    OSError
        If the architecture has no table here or the Linux kernel refuses the filter.
    """
    if not supported():
        raise OSError(f"no seccomp filter for {platform.system()} {platform.machine()}")
    code = b"".join(struct.pack("=HBBI", *ins) for ins in program(os.getpid()))
    filt = ctypes.create_string_buffer(code, len(code))
    prog = struct.pack("=HxxxxxxQ", len(code) // 8, ctypes.addressof(filt))
    _, nr, _ = _TABLES[platform.machine()]
    tsync = 1                                          # SECCOMP_FILTER_FLAG_TSYNC
    if _libc.syscall(ctypes.c_long(nr), ctypes.c_uint(1), ctypes.c_uint(tsync), prog) != 0:
        err = ctypes.get_errno()
        if _libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, prog, 0, 0) != 0:
            raise OSError(err, f"seccomp: {os.strerror(err)}")


def drop_capabilities():
    """Give up every capability for good, keeping the uid (root stays uid 0, powerless):
    the bounding set (so that no program started later regains any), the ambient, effective,
    permitted and inheritable sets."""
    try:
        with open("/proc/sys/kernel/cap_last_cap") as f:
            last = int(f.read())
    except OSError:
        last = 40
    for cap in range(last + 1):
        _libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0)
    _libc.prctl(_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)
    header = struct.pack("=Ii", _CAPABILITY_VERSION_3, 0)
    data = bytes(24)                                   # two (effective, permitted, inheritable)
    if _libc.capset(header, data) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"capset: {os.strerror(err)}")
    with open("/proc/self/status") as f:
        eff = next(int(line.split()[1], 16) for line in f if line.startswith("CapEff:"))
    if eff:
        raise OSError(f"capabilities still held after capset: {eff:#x}")
