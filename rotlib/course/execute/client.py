"""The graded notebook run by nbclient, with a kernel started in the sandbox; what each cell did.

:class:`GradingClient` is an ``nbclient.NotebookClient`` with the settings a grader needs
(errors allowed, interrupt on timeout, no outputs kept but the probes' stdout) and cell hooks
that append one JSON record per cell to the results file as soon as the cell ends: its
outcome (``passed``, ``error``, ``timeout``, ``kernel died``), the exception name, and, for
probe cells only, the text printed on stdout. :class:`SandboxKernelManager` starts the kernel
as :mod:`.isolation` says (bubblewrap, a declared container, or as is) and speaks to it over
unix sockets (ZMQ's ``ipc`` transport), never localhost TCP.

This runs in a grading child of :mod:`.worker`, never in the student's kernel: the kernel
cannot reach the results file (it is outside the kernel's view, and not its uid's).
"""
import asyncio
import json
import os
import re
import select
import subprocess
import threading
import time

from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient
from nbclient.exceptions import DeadKernelError

from ..checks._collect import IDLE_FACTOR, PART_BUDGET, WALL_FACTOR, _rotlib_idle
from . import isolation, sandbox, strip

MAX_PROBE_OUTPUT = 1 << 20
"""Characters of a probe's stdout kept (it prints one line; more is not an answer)."""
UNSTOPPABLE_GRACE = 3.0
"""Seconds a timed-out cell has, after the interrupt, to stop before the kernel counts as
unstoppable and the run ends."""
PROBE_SLACK = 2.0
"""CPU seconds a probe cell has beyond its part's budget (the harness, the answer's thunk)."""
WATCH_INTERVAL = 0.25
"""Seconds between two looks at a running cell's CPU time."""
READ_INTERVAL = 0.05
"""Seconds between two looks at the kernel's stderr once it is quiet."""
MAX_KERNEL_ERROR = 4096
"""Bytes of the kernel's stderr kept, to say why a kernel did not start."""


class _Stop(Exception):
    """The run is over (the kernel died, or hangs past its timeout)."""


class SandboxKernelManager(AsyncKernelManager):
    """A kernel manager whose kernel runs in the sandbox of ``plan["isolation"]``."""

    def __init__(self, plan, **kwargs):
        inside = isolation.KERNEL_DIR if plan["isolation"] == "bwrap" else plan["kernel_dir"]
        super().__init__(transport="ipc", ip=os.path.join(inside, "ipc"),
                         connection_file=plan["connection_file"], **kwargs)
        self.plan = plan
        self.stderr_tail = bytearray()
        self.touches = 0   # removed functions' lines seen on the kernel's own stderr
        self.stopping = threading.Event()
        self._spec = KernelSpec(argv=[], display_name="rotlib grader", language="python",
                                interrupt_mode="message", env={})

    @property
    def kernel_spec(self):
        """The grader's own kernel spec: no lookup of a kernel named by the notebook."""
        return self._spec

    def format_kernel_cmd(self, extra_arguments=None):
        """The kernel's command line, wrapped in ``bwrap`` in that mode."""
        plan = self.plan
        conn = isolation.CONNECTION if plan["isolation"] == "bwrap" else self.connection_file
        cmd = [os.path.abspath(plan["python"]), "-m", "rotlib.course.execute.kernel",
               json.dumps({"uid": plan["uid"], "cpu": plan["cpu"],
                           "nofork": plan.get("nofork", False)}), "-f", conn]
        if plan["isolation"] != "bwrap":
            return cmd
        return isolation.bwrap_argv(self.connection_file, cmd, plan["kernel_env"],
                                    plan.get("overlays", ()))

    async def _async_launch_kernel(self, kernel_cmd, **kw):
        """Launch with the plan's environment only; in bwrap mode, then reach the kernel's
        sockets through the sandbox's root (``/proc/PID/root``)."""
        plan = self.plan
        if plan["uid"] is not None:  # the kernel's user must read its connection file
            os.chown(self.connection_file, plan["uid"], plan["uid"])
        kw.update(env=plan["kernel_env"], stdin=subprocess.DEVNULL,
                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                  cwd=plan["kernel_dir"] if plan["isolation"] != "bwrap" else None)
        await super()._async_launch_kernel(kernel_cmd, **kw)
        self.reader = threading.Thread(target=self._read_stderr, daemon=True,
                                       args=(self.provisioner.process.stderr,))
        self.reader.start()
        if plan["isolation"] == "bwrap":
            root = isolation.sandbox_root(self.provisioner.pid)
            if root is None:
                raise RuntimeError("the sandbox did not start")
            self.ip = root + os.path.join(isolation.KERNEL_DIR, "ipc")

    def _read_stderr(self, pipe):
        """Keep the last :data:`MAX_KERNEL_ERROR` bytes of the kernel's stderr (read so that
        the kernel never blocks on it), and count the removed functions' lines in it; after
        :meth:`stop_reading`, return once nothing is left to read (the pipe may never reach
        its end: the sandbox can outlive the run by a moment)."""
        mark, carry, fd = strip.TOUCHED.encode(), b"", pipe.fileno()
        try:
            os.set_blocking(fd, False)
            while True:
                if not select.select([fd], [], [], READ_INTERVAL)[0]:
                    if self.stopping.is_set():
                        return
                    continue
                try:
                    chunk = os.read(fd, 1 << 16)
                except BlockingIOError:
                    continue
                if not chunk:
                    return
                self.stderr_tail = (self.stderr_tail + chunk)[-MAX_KERNEL_ERROR:]
                seen = carry + chunk
                self.touches += seen.count(mark)
                carry = seen[-(len(mark) - 1):]   # a line cut between two reads
        except (OSError, ValueError):
            pass

    def stop_reading(self):
        """Wait until the kernel's stderr, as written so far, has been read and counted."""
        reader = getattr(self, "reader", None)
        if reader is not None:
            self.stopping.set()
            reader.join(timeout=2)


class GradingClient(NotebookClient):
    """Runs the graded notebook cell by cell and records what each cell did."""

    def __init__(self, nb, km, plan, record):
        self.plan, self.record = plan, record
        self.probes = {int(k) for k in plan["probes"]}
        self.guards = {int(k): v for k, v in plan.get("guards", {}).items()}
        self.stdout = {}
        self.started, self.touches = None, 0
        self.probe_cells = {id(c) for i, c in enumerate(nb.cells) if i in self.probes}
        super().__init__(nb, km=km, timeout=max(1, round(plan["cell_timeout"])),
                         allow_errors=True, interrupt_on_timeout=True, error_on_timeout=None,
                         startup_timeout=30, record_timing=False, iopub_timeout=2,
                         raise_on_iopub_timeout=False, store_widget_state=False,
                         timeout_func=self.timeout_of, on_cell_execute=self._cell_starts,
                         on_cell_executed=self._cell_executed)

    def budget_of(self, cell):
        """CPU seconds of the kernel a cell may use: the cell timeout; a probe its part's
        budget (:mod:`..checks._collect`) and some slack, measured here, outside the kernel,
        where the student's code cannot replace the clock the kernel's own bound reads."""
        return PART_BUDGET + PROBE_SLACK if self._is_probe(cell) else self.timeout

    def _is_probe(self, cell):
        return id(cell) in self.probe_cells

    def timeout_of(self, cell):
        """nbclient's wall-clock bound on a cell, only a backstop: :meth:`_over` decides."""
        return self.budget_of(cell) * WALL_FACTOR

    def _over(self, cell):
        """True once the running cell has used its CPU budget, or has waited it out while the
        kernel was idle (sleeping, blocked): a busy machine slows a cell, it does not end it."""
        used = sandbox.tree_cpu_seconds(self.km.provisioner.pid) - self.cpu_at_start
        budget = self.budget_of(cell)
        # a student's cell idle past its budget stops; a probe waits out the kernel's own
        # bounds on its calls (IDLE_FACTOR), which give the part its "took too long" verdict
        return used > budget or _rotlib_idle(used, time.monotonic() - self.started, budget,
                                             IDLE_FACTOR if self._is_probe(cell) else 1)

    def _cell_starts(self, cell, cell_index):
        self.started, self.late = time.monotonic(), False
        self.cpu_at_start = sandbox.tree_cpu_seconds(self.km.provisioner.pid)
        if cell_index not in self.guards:
            self.record(begin=cell_index)

    def _cell_executed(self, cell, cell_index, execute_reply):
        content = (execute_reply or {}).get("content", {})
        seconds = time.monotonic() - self.started
        ename = plain(content.get("ename", "")) if content.get("status") == "error" else None
        late = ename == "KeyboardInterrupt" and (self.late or seconds >= self.timeout_of(cell))
        outcome = "timeout" if late else "error" if content.get("status") == "error" \
            else "passed"
        probe = self.guards.get(cell_index)
        if probe is not None:  # a probe's guard speaks as its probe, and only if it failed
            if outcome != "passed":
                self.record(cell=probe, outcome=outcome, ename=ename if ename else None,
                            seconds=None, stdout=None)
            return
        stdout = self.stdout.pop(cell_index, "") if cell_index in self.probes else None
        self.record(cell=cell_index, outcome=outcome, ename=None if late else ename,
                    seconds=round(seconds, 3), stdout=stdout)

    def output(self, outs, msg, display_id, cell_index):
        """Keep nothing of a cell's output but a probe's stdout (capped): the student's
        output cannot fill the grader's memory. Note once that a removed function was
        called (:data:`.strip.TOUCHED`), even if the student's code caught its error."""
        if msg["msg_type"] != "stream":
            return None
        seen = str(msg["content"].get("text", "")).count(strip.TOUCHED)
        if seen and not self.touches:
            self.record(event="touched", at=self.guards.get(cell_index, cell_index))
        self.touches += seen
        if cell_index in self.probes and msg["content"].get("name") == "stdout":
            text = self.stdout.get(cell_index, "") + str(msg["content"].get("text", ""))
            self.stdout[cell_index] = text[:MAX_PROBE_OUTPUT]
        return None

    async def async_execute_cell(self, cell, cell_index, execution_count=None,
                                 store_history=True):
        """nbclient's, bounded by the cell timeout plus a grace: a kernel that neither
        answers nor dies (it ignores the interrupt) ends the run; so does a dead kernel."""
        n = self.guards.get(cell_index, cell_index)
        run = asyncio.ensure_future(
            super().async_execute_cell(cell, cell_index, execution_count, store_history))
        try:
            if await self._watch(run, cell):
                return run.result()
            self.record(cell=n, outcome="timeout", ename=None, seconds=None, stdout=None,
                        final=True)
        except DeadKernelError:
            late = (self.started is not None
                    and time.monotonic() - self.started > self.timeout_of(cell))
            self.record(cell=n, outcome="timeout" if late else "kernel died", ename=None,
                        seconds=None, stdout=None, final=True)
        raise _Stop


    async def _watch(self, run, cell):
        """Wait for the cell's task ``run``; interrupt the kernel once the cell is over its
        budget (:meth:`_over`). False if the cell then does not stop within the grace."""
        deadline = time.monotonic() + self.timeout_of(cell) + UNSTOPPABLE_GRACE
        while not (await asyncio.wait({run}, timeout=WATCH_INTERVAL))[0]:
            if not self.late and self.started is not None and self._over(cell):
                self.late = True
                deadline = min(deadline, time.monotonic() + UNSTOPPABLE_GRACE)
                await self.km.interrupt_kernel()
            if time.monotonic() > deadline:
                run.cancel()
                return False
        return True


def plain(name):
    """An exception name from the kernel as the grader may show it: word characters and dots
    only (a class name can be any string: newlines, Markdown), at most 60 of them."""
    return re.sub(r"[^\w.]", "_", str(name), flags=re.ASCII)[:60] or "Exception"


class Recorder:
    """Appends JSON lines to the results file, flushed at once."""

    def __init__(self, path):
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_CLOEXEC, 0o600)
        self._file = os.fdopen(fd, "a", encoding="utf-8")

    def __call__(self, **record):
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()


def run_plan(plan):
    """In a grading child: run ``plan["notebook"]`` in a sandboxed kernel, recording each
    cell in ``plan["results"]``, and last the kernel's CPU seconds and the end of its stderr
    (which says why a kernel did not start)."""
    import nbformat
    nb = nbformat.from_dict(plan["notebook"])
    record = Recorder(plan["results"])
    km = SandboxKernelManager(plan)
    client = GradingClient(nb, km, plan, record)
    record(event="starting kernel")
    try:
        _execute(client, record)
        record(event="finished")
    except _Stop:
        pass
    except Exception as exc:  # noqa: BLE001 -- the kernel did not start: not the student's grade
        record(event="client error", error=plain(type(exc).__name__))
    pid = km.provisioner.pid if km.provisioner is not None else None
    cpu = sandbox.tree_cpu_seconds(pid) if pid else 0
    km.stop_reading()
    if km.touches > client.touches:   # a call whose cell output was captured: place unknown
        record(event="touched", at=0)
    record(event="kernel cpu", cpu=round(cpu, 3),
           stderr=bytes(km.stderr_tail).decode("utf-8", errors="replace"))


def _execute(client, record):
    """nbclient's notebook run, with a record once the kernel answers."""
    start = time.monotonic()

    async def run():
        async with client.async_setup_kernel():
            pid = client.km.provisioner.pid
            record(event="kernel started", pid=pid)
            for index, cell in enumerate(client.nb.cells):
                used, budget = sandbox.tree_cpu_seconds(pid), client.plan["timeout"]
                if used > budget or _rotlib_idle(used, time.monotonic() - start, budget, 1):
                    record(event="out of time")   # the notebook's CPU budget, or idle past it
                    raise _Stop
                await client.async_execute_cell(cell, index)
    from jupyter_core.utils import run_sync
    run_sync(run)()
