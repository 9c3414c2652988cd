"""Pre-forked grading workers: pytest and nbval imported once, one fork per submission.

Importing pytest, nbval and nbformat costs seconds here (nbformat's schema validator alone
compiles a grammar), more than the notebook takes to run. A worker process imports them once,
becomes a child subreaper, then reads jobs (JSON lines on stdin). Each job is run by a forked
child that calls ``pytest.main`` in the job's folder; the worker waits at most the job's
timeout, then kills the child and every process left below itself (the kernel runs in its own
session, but as an orphan it re-parents to the worker, so it is found), and answers one JSON
line on stdout.
"""
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from . import sandbox


def _run_child(job):
    """In the forked child: run pytest in the job's folder, never return."""
    try:
        os.chdir(job["cwd"])
        log = os.open(job["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(log, 1)
        os.dup2(log, 2)
        sys.stdout = os.fdopen(1, "w", buffering=1)
        sys.stderr = sys.stdout
        os.environ.clear()
        os.environ.update(job["env"])
        tempfile.tempdir = None  # forget the worker's cached temp folder: use the job's TMPDIR
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        sandbox.limit_resources()  # a kernel flooding its output must not starve the machine
        import pytest
        code = int(pytest.main(job["args"]))
    except BaseException:  # noqa: BLE001 -- whatever happens, the child must exit here
        code = 99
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
        shutil.rmtree(_current["cwd"], ignore_errors=True)
    os._exit(1)


def serve():
    """Worker main loop: warm imports, then one job per stdin line, one reply per job."""
    from . import notebook  # noqa: F401 -- first: it makes nbformat's import cheap
    import pytest  # noqa: F401 -- imported once here, inherited by every fork
    import nbval.plugin  # noqa: F401
    import nbformat  # noqa: F401
    import jupyter_client.manager  # noqa: F401
    from . import capture  # noqa: F401
    import ipykernel.kernelapp  # noqa: F401 -- for the kernels forked from pytest
    import numpy  # noqa: F401
    try:
        import rotlib  # noqa: F401
    except Exception:  # noqa: BLE001 -- a broken rotlib is the student's kernel's problem
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the grader's to handle
    sandbox.become_subreaper()
    signal.signal(signal.SIGTERM, _stop)
    sandbox.on_parent_death(signal.SIGTERM)  # the grader killed: take the kernels along
    out = sys.stdout
    sys.stdout = sys.stderr
    print(json.dumps({"ready": True}), file=out, flush=True)
    for line in sys.stdin:
        print(json.dumps(run_job(json.loads(line))), file=out, flush=True)


class Worker:
    """The grader's handle on one worker process."""

    def __init__(self):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "rotlib.course.execute.worker"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, bufsize=1,
            start_new_session=True)  # Ctrl-C in the terminal reaches the grader only
        self._ready = threading.Event()

    def wait_ready(self):
        """Block until the worker has done its imports."""
        if not self._ready.is_set():
            if json.loads(self.proc.stdout.readline() or "{}").get("ready"):
                self._ready.set()
            else:
                raise RuntimeError("grading worker failed to start")

    def run(self, job):
        """Send `job`, wait for its report (a dict)."""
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


if __name__ == "__main__":
    serve()
