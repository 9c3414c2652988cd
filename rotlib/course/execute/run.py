"""Run one graded notebook under nbval in a scratch folder; return what each cell did.

The kernelspec points at :mod:`rotlib.course.execute.sandbox`; the capture plugin
(:mod:`rotlib.course.execute.capture`) writes one JSON record per cell outside the kernel's
reach; a pre-forked :mod:`~rotlib.course.execute.worker` runs pytest.
"""
import json
import os
import stat
import sys
from pathlib import Path

from . import isolation, sandbox
from .notebook import KERNEL_NAME

MAX_KERNEL_ERROR = 4096
"""Bytes of the kernel's own error file the grader reads (the kernel could write 1 TiB)."""


def execute(graded, root, options, worker):
    """Run the graded notebook under nbval in `root`; the capture plugin's records."""
    how = isolation.mode()
    uid = isolation.kernel_uid(getattr(worker, "slot", 0)) if how == "bwrap" else None
    kernel_dir = root / "kernel"
    for sub in ("", "home", "tmp", "runtime", "ipython", "mpl", "config", "data"):
        (kernel_dir / sub).mkdir(parents=True, exist_ok=True)
        if uid is not None:
            os.chown(kernel_dir / sub, uid, uid)
    notebook = root / "graded.ipynb"  # outside the kernel's folder: nbval reads it, not the kernel
    notebook.write_text(json.dumps(graded.notebook), encoding="utf-8")
    spec_dir = root / "share" / "jupyter" / "kernels" / KERNEL_NAME
    spec_dir.mkdir(parents=True)
    settings = json.dumps({"uid": uid, "cpu": options.timeout + 5})
    argv = [sys.executable, "-m", "rotlib.course.execute.sandbox", str(kernel_dir), settings,
            "-f", "{connection_file}"]
    (spec_dir / "kernel.json").write_text(json.dumps(
        {"argv": argv, "display_name": "rotlib grader", "language": "python",
         "interrupt_mode": "signal"}))  # bwrap: SIGINT reaches the kernel (capture.py)
    results = root / "results.jsonl"
    (root / "plan.json").write_text(json.dumps(
        {"results": str(results), "cell_timeout": options.cell_timeout,
         "probes": sorted(graded.probes), "guards": graded.guards,
         "isolation": how, "uid": uid, "kernel_dir": str(kernel_dir),
         "kernel_env": _kernel_environment(kernel_dir, how)}))
    (root / "pytest.ini").write_text("[pytest]\n")
    args = [str(notebook), "-c", str(root / "pytest.ini"), "--rootdir", str(root), "-q",
            "-p", "nbval.plugin", "-p", "rotlib.course.execute.capture", "--nbval-lax",
            "--noconftest", "-p", "no:cacheprovider", "-p", "no:stepwise",
            "--nbval-kernel-name", KERNEL_NAME,
            "--nbval-cell-timeout", f"{options.cell_timeout:g}",
            "--nbval-kernel-startup-timeout", "20",
            "--rotlib-plan", str(root / "plan.json")]
    job = {"cwd": str(root), "log": str(root / "pytest.log"), "args": args,
           "env": _environment(root, kernel_dir), "timeout": options.timeout}
    reply = worker.run(job)
    graded.translate(worker)  # student data, handled in a limited child of the worker
    error = read_untrusted(kernel_dir / sandbox.KERNEL_ERROR, MAX_KERNEL_ERROR)
    if error:  # written by a kernel that failed to start
        reply["kernel_error"] = error.strip()[-300:]
    return _read_records(results), reply


def read_untrusted(path, limit):
    """At most `limit` bytes of the file `path` that a student's kernel may have written, as
    text; "" if it is missing, not a regular file, or a symbolic link (never followed)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return ""
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # a FIFO or a device would block or flood
            return ""
        return os.read(fd, limit).decode("utf-8", errors="replace")
    except OSError:
        return ""
    finally:
        os.close(fd)


def _kernel_environment(kernel_dir, how):
    """The kernel's whole environment: nothing of the teacher's, everything in its folder."""
    env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": str(kernel_dir / "home"),
           "TMPDIR": str(kernel_dir / "tmp"), "IPYTHONDIR": str(kernel_dir / "ipython"),
           "MPLCONFIGDIR": str(kernel_dir / "mpl"),
           "JUPYTER_RUNTIME_DIR": str(kernel_dir / "runtime"),
           "JUPYTER_CONFIG_DIR": str(kernel_dir / "config"),
           "JUPYTER_DATA_DIR": str(kernel_dir / "data"), "JUPYTER_PLATFORM_DIRS": "1",
           "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "agg",
           "PYDEVD_DISABLE_FILE_VALIDATION": "1", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    if how.startswith("bwrap"):  # rotlib's parent folder holds nothing else in there
        env["PYTHONPATH"] = os.path.dirname(isolation.rotlib_dir())
    if os.environ.get("ROTLIB_NO_LANDLOCK"):
        env["ROTLIB_NO_LANDLOCK"] = "1"
    return env


def _environment(root, kernel_dir):
    """The environment of pytest (the grader's side): the kernel's, plus what finds pytest's
    plugins and the kernelspec."""
    env = _kernel_environment(kernel_dir, "")
    env.update({k: os.environ[k] for k in ("PATH", "PYTHONPATH", "SYSTEMROOT")
                if k in os.environ})
    env.update(JUPYTER_PATH=str(root / "share" / "jupyter"),
               JUPYTER_CONFIG_DIR=str(root / "config"), JUPYTER_DATA_DIR=str(root / "data"),
               PYTEST_DISABLE_PLUGIN_AUTOLOAD="1")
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
