"""Pre-forked grading workers: nbclient imported once, one fork per submission.

Importing nbclient, jupyter_client, zmq and nbformat costs about a second here, more than a
small notebook takes to run. A worker process imports them once, becomes a child subreaper,
then reads jobs (JSON lines on stdin). Each job is run by a forked child that runs the job's
plan with :func:`.client.run_plan` in the job's folder; the worker waits at most the job's
timeout, then kills the child and every process left below itself (the kernel runs in its own
session, but as an orphan it re-parents to the worker, so it is found), and answers one JSON
line on stdout.

A second kind of job, ``{"translate": [cell sources], "timeout": seconds}``, translates a
student's IPython syntax to Python (for the forbidden-function scan) in a forked child with a
CPU-time and memory limit: IPython's translation is quadratic in the number of magics, and a
28 KB cell of them would otherwise cost the grader minutes.

The worker itself starts with a minimal environment (:data:`WORKER_ENV`), so that not even
``/proc/<worker>/environ`` holds the teacher's variables.
"""
import json
import os
import select
import signal
import subprocess
import sys
import threading
import time

from . import sandbox


def _run_child(job):
    """In the forked child: run the job's plan in its folder, never return."""
    code = 99
    try:
        os.chdir(job["cwd"])
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (0, 1, 2):
            os.dup2(null, fd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        sandbox.limit_resources()  # a kernel flooding its channel must not starve the machine
        from .client import run_plan
        run_plan(job["plan"])
        code = 0
    finally:  # whatever happens, the child must exit here
        os._exit(code)


def _wait(pid, timeout):
    """(exit code or None if still running after `timeout` seconds, CPU seconds used)."""
    fd = os.pidfd_open(pid)
    try:
        ready = select.select([fd], [], [], timeout)[0]
    finally:
        os.close(fd)
    if not ready:
        return None, None
    _, status, usage = os.wait4(pid, 0)
    return os.waitstatus_to_exitcode(status), usage.ru_utime + usage.ru_stime


_current = {}  # the job running now, for _stop
MAX_TRANSLATION = 4 << 20  # bytes of translated Python a submission may produce
TRANSLATION_MEMORY = 1 << 30


def translate_job(job):
    """The Python of each cell of ``job["translate"]``, computed in a limited child; the
    reply's ``python`` is None if it ran out of time, memory or room."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.close(read)
            sandbox.set_limits({"RLIMIT_CPU": max(1, int(job["timeout"])),
                                 "RLIMIT_AS": TRANSLATION_MEMORY}, hard=True)
            from ..checks.scope import cell_python
            data = json.dumps([cell_python(c, bounded=False) for c in job["translate"]]).encode()
            if len(data) <= MAX_TRANSLATION:
                with os.fdopen(write, "wb") as out:
                    out.write(data)
                code = 0
        finally:
            os._exit(code)
    os.close(write)
    data, deadline, complete = bytearray(), time.monotonic() + job["timeout"] + 1, False
    with os.fdopen(read, "rb", buffering=0) as pipe:
        while len(data) <= MAX_TRANSLATION:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([pipe], [], [], left)[0]:
                break
            chunk = pipe.read(1 << 20)
            if not chunk:
                complete = True
                break
            data += chunk
    code = _wait(pid, 5)[0] if complete else None
    sandbox.kill_tree(os.getpid(), include_self=False)
    return {"python": json.loads(data) if code == 0 else None}


def run_job(job):
    """Run one job in a forked child; kill everything it left behind; report."""
    _current["cwd"] = job["cwd"]
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        _run_child(job)
    code, cpu = _wait(pid, job["timeout"])
    sandbox.kill_tree(os.getpid(), include_self=False)
    return {"returncode": code, "timed_out": code is None, "cpu": cpu and round(cpu, 3),
            "seconds": round(time.monotonic() - start, 3)}


def _stop(signum, frame):
    """The grader is gone: kill the job's processes, remove its scratch folder, exit."""
    sandbox.kill_tree(os.getpid(), include_self=False)
    if _current.get("cwd"):
        sandbox.remove_tree(_current["cwd"])
    os._exit(1)


def serve():
    """Worker main loop: warm imports, then one job per stdin line, one reply per job."""
    # nbformat's jsonschema compiles an IRI grammar on import (2 s of CPU) for a format the
    # notebook schema never uses (as in grade/graded.py): leave that optional module out
    sys.modules.setdefault("rfc3987_syntax", None)
    from . import client  # noqa: F401 -- nbclient, jupyter_client, zmq: inherited by each fork
    from ..checks import scope  # noqa: F401 -- the translation jobs' parser, likewise
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the grader's to handle
    sandbox.become_subreaper()
    signal.signal(signal.SIGTERM, _stop)
    sandbox.on_parent_death(signal.SIGTERM)  # the grader killed: take the kernels along
    out = sys.stdout
    sys.stdout = sys.stderr
    print(json.dumps({"ready": True}), file=out, flush=True)
    for line in sys.stdin:
        job = json.loads(line)
        reply = translate_job(job) if "translate" in job else run_job(job)
        print(json.dumps(reply), file=out, flush=True)


WORKER_ENV = ("PATH", "PYTHONPATH", "LANG", "LC_ALL", "SYSTEMROOT", "TMPDIR",
              "ROTLIB_BWRAP_USERNS", "COVERAGE_PROCESS_START")
"""The only variables of the grader's environment a worker inherits."""

_slots, _slots_lock = set(), threading.Lock()


class Worker:
    """The grader's handle on one worker process. Each live worker has its own `slot`
    (0, 1, ...): its kernels' uid (:func:`.isolation.kernel_uid`)."""

    def __init__(self):
        with _slots_lock:
            self.slot = min(set(range(len(_slots) + 1)) - _slots)
            _slots.add(self.slot)
        env = {k: os.environ[k] for k in WORKER_ENV if k in os.environ}
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "rotlib.course.execute.worker"], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, bufsize=1,
                start_new_session=True, env=env)  # Ctrl-C in the terminal: the grader's only
        except BaseException:
            self._free_slot()
            raise
        self._ready = threading.Event()

    def wait_ready(self):
        """Block until the worker has done its imports."""
        if not self._ready.is_set():
            if json.loads(self.proc.stdout.readline() or "{}").get("ready"):
                self._ready.set()
            else:
                raise RuntimeError("grading worker failed to start")

    def run(self, job):
        """Send the grading `job`, wait for its report (a dict)."""
        return self._ask(job)

    def translate(self, sources, timeout):
        """The Python of each IPython cell source, or None if that took too long
        (:func:`translate_job`)."""
        return self._ask({"translate": list(sources), "timeout": timeout})["python"]

    def _ask(self, job):
        self.wait_ready()
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        reply = self.proc.stdout.readline()
        if not reply:
            raise RuntimeError("grading worker died")
        return json.loads(reply)

    def close(self):
        """Stop the worker and whatever still runs below it."""
        sandbox.kill_tree(self.proc.pid, reap=False)
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            stream.close()   # the pipes, or a long grading process runs out of descriptors
        self._free_slot()

    def _free_slot(self):
        with _slots_lock:
            _slots.discard(self.slot)


if __name__ == "__main__":
    serve()
