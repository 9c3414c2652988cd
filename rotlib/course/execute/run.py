"""Run one graded notebook in a scratch folder; return what each cell did.

The grader writes a *plan* (the notebook, which cells are probes, the mode and where the
kernel lives) and hands it to a pre-forked :mod:`~rotlib.course.execute.worker`, whose
child runs it with :mod:`.client` (nbclient) and records each cell in a file of the scratch
folder that the kernel cannot reach.
"""
import json
import os
import sys

from ..checks._collect import WALL_FACTOR
from . import isolation

KERNEL_CPU_SLACK = 5
"""CPU seconds a kernel may use beyond the notebook's timeout (its hard RLIMIT_CPU)."""


def execute(graded, root, options, worker, overlays=()):
    """Run the graded notebook in `root` (a fresh scratch folder); the client's records and
    the worker's reply. `overlays`: ``(host path, kernel path)`` bound read-only over the
    kernel's files (bwrap mode; the stripped rotlib of a part with ``forbid=``)."""
    how = isolation.mode()
    uid = isolation.uid_for(getattr(worker, "slot", 0))
    if how == "bwrap":
        kernel_dir, connection = isolation.KERNEL_DIR, root / "connection.json"
    else:
        kernel_dir = root / "kernel"
        kernel_dir.mkdir(mode=0o700)
        connection = kernel_dir / "connection.json"
        if uid is not None:  # its own folder, in folders it may cross but not list
            os.chown(kernel_dir, uid, uid)
            os.chmod(root, 0o711)
    results = root / "results.jsonl"
    env = kernel_environment(str(kernel_dir), how)
    if overlays and how != "bwrap":  # no mount namespace: the stripped copy comes first
        env["PYTHONPATH"] = os.path.dirname(overlays[0][0]) + os.pathsep + env["PYTHONPATH"]
    plan = {"notebook": graded.notebook, "probes": sorted(graded.probes),
            "guards": graded.guards, "cell_timeout": options.cell_timeout,
            "isolation": how, "uid": uid, "kernel_dir": str(kernel_dir),
            "connection_file": str(connection), "results": str(results),
            "kernel_env": env, "python": sys.executable,
            "cpu": options.timeout + KERNEL_CPU_SLACK, "timeout": options.timeout,
            "nofork": isolation.forks_refused(),
            "overlays": list(overlays) if how == "bwrap" else []}
    # the notebook's budget is CPU time (the client's rule); the worker's wait only a backstop
    reply = worker.run({"cwd": str(root), "plan": plan, "timeout": options.timeout * WALL_FACTOR})
    graded.translate(worker)  # student data, handled in a limited child of the worker
    records = _read_records(results)
    if any(r.get("event") == "out of time" for r in records):
        reply["timed_out"] = True
    done = next((r for r in records if r.get("event") == "kernel cpu"), {})
    if done.get("stderr"):
        reply["kernel_error"] = done["stderr"].strip()[-300:]
    reply["kernel_cpu"] = done.get("cpu")
    return records, reply


def kernel_environment(kernel_dir, how):
    """The kernel's whole environment: nothing of the teacher's, everything in its folder."""
    env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": f"{kernel_dir}/home",
           "TMPDIR": f"{kernel_dir}/tmp", "IPYTHONDIR": f"{kernel_dir}/ipython",
           "MPLCONFIGDIR": f"{kernel_dir}/mpl", "JUPYTER_RUNTIME_DIR": f"{kernel_dir}/runtime",
           "JUPYTER_CONFIG_DIR": f"{kernel_dir}/config",
           "JUPYTER_DATA_DIR": f"{kernel_dir}/data", "JUPYTER_PLATFORM_DIRS": "1",
           "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "agg",
           "PYDEVD_DISABLE_FILE_VALIDATION": "1", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    env["PYTHONPATH"] = os.path.dirname(isolation.rotlib_dir())  # the grader's own rotlib
    return env


def _read_records(path):
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return []
    records = []
    for line in lines:
        try:
            records.append(json.loads(line))
        except ValueError:  # a line cut by a kill
            pass
    return records
