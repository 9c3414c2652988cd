"""pytest plugin, loaded by the grader next to nbval: records what each cell did.

It runs in the pytest process, never in the student's kernel. Given ``--rotlib-plan PLAN``
(a JSON file the grader wrote: the results path, the per-cell timeout and which code cells
are probes), it wraps nbval's ``IPyNbCell.runtest`` and appends one JSON line per cell to the
results file as soon as the cell ends: its outcome (``passed``, ``error``, ``timeout``), the
exception name, and, for probe cells only, the text printed on stdout. The kernel cannot write
that file: it sees only its own ``kernel`` subfolder (bubblewrap's mount namespace, and
Landlock), never the folder of the records.

It also starts the kernel (:func:`_launch_kernel`): in bubblewrap's namespaces as a new
process where :mod:`.isolation` found them usable, else as a new Python beside it; and it
makes jupyter_client speak to the kernel over unix sockets in the kernel's folder (ZMQ's
``ipc`` transport) instead of localhost TCP, which every process of the machine could reach.

A watchdog thread polls the kernel process: when it dies (``os._exit``, a segfault, a killed
process) the plugin records ``kernel died`` at once and ends the run, instead of waiting for
nbval's timeout; when a cell outlives its timeout because the kernel ignores the interrupt,
the watchdog records the timeout and ends the run too.
"""
import json
import os
import re
import subprocess
import threading
import time

from . import isolation, sandbox

_MAX_PROBE_OUTPUT = 1 << 20  # a probe prints one line; more than 1 MB is not an answer
_EXIT_KERNEL_GONE = 3


class _Recorder:
    """Appends JSON lines to the results file, one writer at a time."""

    def __init__(self, path):
        self._file = open(path, "a", encoding="utf-8")
        self._lock = threading.Lock()

    def write(self, **record):
        """Append `record` (with a timestamp) as one JSON line, flushed at once."""
        with self._lock:
            record["t"] = round(time.monotonic(), 3)
            self._file.write(json.dumps(record) + "\n")
            self._file.flush()


class _State:
    def __init__(self, plan):
        self.plan = plan
        self.probes = {int(k) for k in plan["probes"]}
        self.guards = {int(k): v for k, v in plan.get("guards", {}).items()}
        self.timeout = float(plan["cell_timeout"])
        self.record = _Recorder(plan["results"]).write
        self.cell = None        # code cell index now running
        self.started = None     # when it started
        self.kernel_pid = None
        self.done = False       # set before nbval stops the kernel on purpose


_state = None


def pytest_addoption(parser):
    """``--rotlib-plan``: without it the plugin does nothing."""
    parser.addoption("--rotlib-plan", default=None, help="grading plan (rotlib grader only)")


def pytest_configure(config):
    """Read the plan and wrap nbval (kernel start, cells, teardown)."""
    global _state
    path = config.getoption("--rotlib-plan")
    if path is None:
        return
    with open(path, encoding="utf-8") as f:
        plan = json.load(f)
    _state = _State(plan)
    from jupyter_client.provisioning import local_provisioner
    from nbval import kernel, plugin
    kernel.RunningKernel._ensure_iopub_up = _ensure_iopub_up
    kernel.KernelManager = _ipc_kernel_manager(os.path.join(plan["kernel_dir"], "ipc"))
    local_provisioner.launch_kernel = _launch_kernel
    if plan["isolation"].startswith("bwrap"):
        _wrap_interrupt(local_provisioner.LocalProvisioner)
    _wrap(plugin.IPyNbFile, "setup", _file_setup)
    _wrap(plugin.IPyNbFile, "teardown", _file_teardown)
    _wrap(plugin.IPyNbCell, "runtest", _cell_runtest)


def _wrap(cls, name, wrapper):
    original = getattr(cls, name)
    setattr(cls, name, lambda self: wrapper(self, original))


def _file_setup(nbfile, original):
    """Start the kernel (nbval), then the watchdog on its process."""
    _state.record(event="starting kernel")
    original(nbfile)
    _state.kernel_pid = nbfile.kernel.km.provisioner.pid
    _state.record(event="kernel started", pid=_state.kernel_pid)
    threading.Thread(target=_watchdog, daemon=True).start()


def _file_teardown(nbfile, original):
    """All cells ran: record it, then end at once (a graceful kernel shutdown costs 0.5 s
    and nothing is left to learn from the kernel)."""
    _state.done = True
    _state.record(event="finished")
    sandbox.kill_tree(os.getpid(), include_self=False)
    os._exit(0)


def _launch_kernel(cmd, env=None, cwd=None, **kwargs):
    """jupyter_client's launcher: the kernel in bubblewrap, or a new Python beside the
    grader, with the plan's minimal environment only. Never a fork of a grading process:
    the kernel's own memory would hold what that process had read (a previous student's
    cells, this notebook's probes and their marker), readable through /proc/self/mem."""
    plan = _state.plan
    how, kernel_env = plan["isolation"], plan["kernel_env"]
    if not how.startswith("bwrap"):
        return subprocess.Popen(cmd, env=kernel_env, cwd=cwd, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
    if plan.get("uid") is not None:  # the kernel's user must read its connection file
        os.chown(cmd[cmd.index("-f") + 1], plan["uid"], plan["uid"])
    argv = isolation.bwrap_argv(how, plan["kernel_dir"], cmd, kernel_env)
    return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _wrap_interrupt(provisioner_class):
    """Send an interrupt (SIGINT) to the kernel inside bubblewrap, not to ``bwrap`` itself,
    which would die of it and take the kernel along. The kernel is the child of bwrap's
    init, itself the only child of ``bwrap``; the grader sees both in its ``/proc``."""
    send_signal = provisioner_class.send_signal

    async def send(provisioner, signum):
        import signal
        inner = sandbox.grandchildren(provisioner.pid) if signum == signal.SIGINT else []
        if not inner:
            return await send_signal(provisioner, signum)
        for pid in inner:
            try:
                os.kill(pid, signum)
            except OSError:
                pass

    provisioner_class.send_signal = send


def _ipc_kernel_manager(prefix):
    """nbval's KernelManager, with ZMQ over unix sockets ``prefix-1`` ... ``prefix-5``."""
    from jupyter_client.manager import KernelManager

    class IpcKernelManager(KernelManager):
        def __init__(self, **kwargs):
            super().__init__(transport="ipc", ip=prefix, **kwargs)

    return IpcKernelManager


def _ensure_iopub_up(running_kernel):
    """nbval's wait for the kernel's output channel, polling every 50 ms instead of 1 s."""
    from queue import Empty
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        msg_id = running_kernel.kc.kernel_info()
        running_kernel.await_reply(msg_id, timeout=10)
        try:
            running_kernel.await_idle(msg_id, 0.05)
            return
        except Empty:
            continue
    raise RuntimeError("the kernel's output channel did not come up in 30 s")


def _cell_runtest(cell, original):
    """Run one cell through nbval and record its outcome (never re-raise: nbval's failure
    text shows reference outputs and must not reach anyone)."""
    if cell.cell_num in _state.guards:  # a probe's guard speaks as its probe, if at all
        return _guard_runtest(cell, original, _state.guards[cell.cell_num])
    n = cell.cell_num
    _state.record(begin=n)
    _state.cell, _state.started = n, time.monotonic()
    outcome, ename = "passed", None
    try:
        original(cell)
    except Exception as exc:  # nbval reports a cell error, a timeout or a dead kernel
        outcome, ename = _classify(cell, exc)
    seconds = time.monotonic() - _state.started
    _state.cell = None
    stdout = _stdout(cell) if n in _state.probes else None
    _state.record(cell=n, outcome=outcome, ename=ename, seconds=round(seconds, 3), stdout=stdout)
    if outcome == "timeout" and not sandbox.is_alive(_state.kernel_pid):
        _end_run(n, "timeout")


def _guard_runtest(cell, original, probe):
    """Run a probe's guard cell; record it (as its probe) only if it did not pass."""
    _state.cell, _state.started = probe, time.monotonic()
    try:
        original(cell)
    except Exception as exc:
        outcome, ename = _classify(cell, exc)
        _state.record(cell=probe, outcome=outcome, ename=ename, seconds=None, stdout=None)
        if outcome == "timeout" and not sandbox.is_alive(_state.kernel_pid):
            _end_run(probe, "timeout")
    finally:
        _state.cell = None


def _classify(cell, exc):
    """(outcome, exception name) of a failed cell."""
    errors = [o for o in (cell.test_outputs or []) if o.get("output_type") == "error"]
    ename = _plain(errors[-1].get("ename", "")) if errors else type(exc).__name__
    if "Timeout" in str(exc) or cell.parent.timed_out and ename == "KeyboardInterrupt":
        return "timeout", None
    return "error", ename


def _plain(name):
    """An exception name from the kernel as the grader may show it: word characters and dots
    only (a class name can be any string: newlines, Markdown), at most 60 of them."""
    return re.sub(r"[^\w.]", "_", str(name), flags=re.ASCII)[:60] or "Exception"


def _stdout(cell):
    text = "".join(o.get("text", "") for o in (cell.test_outputs or [])
                   if o.get("output_type") == "stream" and o.get("name") == "stdout")
    return text[-_MAX_PROBE_OUTPUT:]


UNSTOPPABLE_GRACE = 3.0
"""Seconds a timed-out cell has, after the interrupt, to stop and deliver what it printed (up
to the output cap) before the kernel counts as unstoppable and the run ends."""


def _watchdog():
    """End the run as soon as the kernel is dead, or hangs past its timeout unstoppably."""
    while True:
        time.sleep(0.05)
        if _state.done:
            return
        n, started = _state.cell, _state.started
        if not sandbox.is_alive(_state.kernel_pid):
            late = n is not None and time.monotonic() - started > _state.timeout
            _end_run(n, "timeout" if late else "kernel died")
        if n is not None and time.monotonic() - started > _state.timeout + UNSTOPPABLE_GRACE:
            _end_run(n, "timeout")


def _end_run(n, outcome):
    _state.record(cell=n, outcome=outcome, ename=None, seconds=None, stdout=None, final=True)
    sandbox.kill_tree(os.getpid(), include_self=False)
    os._exit(_EXIT_KERNEL_GONE)
