"""Run one graded notebook under nbval in a scratch folder; return what each cell did.

The kernelspec points at :mod:`rotlib.course.execute.sandbox`; the capture plugin
(:mod:`rotlib.course.execute.capture`) writes one JSON record per cell outside the kernel's
reach; a pre-forked :mod:`~rotlib.course.execute.worker` runs pytest.
"""
import json
import os
import sys
from pathlib import Path

from .notebook import KERNEL_NAME


def execute(graded, root, options, worker):
    """Run the graded notebook under nbval in `root`; the capture plugin's records."""
    kernel_dir = root / "kernel"
    for sub in ("home", "tmp", "runtime", "ipython", "mpl"):
        (kernel_dir / sub).mkdir(parents=True)
    notebook = kernel_dir / "graded.ipynb"
    notebook.write_text(json.dumps(graded.notebook), encoding="utf-8")
    spec_dir = root / "share" / "jupyter" / "kernels" / KERNEL_NAME
    spec_dir.mkdir(parents=True)
    argv = [sys.executable, "-m", "rotlib.course.execute.sandbox", str(kernel_dir), "-f",
            "{connection_file}"]
    (spec_dir / "kernel.json").write_text(json.dumps(
        {"argv": argv, "display_name": "rotlib grader", "language": "python"}))
    results = root / "results.jsonl"
    (root / "plan.json").write_text(json.dumps(
        {"results": str(results), "cell_timeout": options.cell_timeout,
         "probes": sorted(graded.probes), "fork_kernel": options.fork_kernel}))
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
    error = kernel_dir / "kernel-error.txt"  # written by a kernel that failed to start
    if error.is_file():
        reply["kernel_error"] = error.read_text(errors="replace").strip()[-300:]
    return _read_records(results), reply




def _environment(root, kernel_dir):
    """The environment of pytest and the kernel: everything points into the scratch folder."""
    env = {k: os.environ[k] for k in ("PATH", "LANG", "LC_ALL", "PYTHONPATH", "SYSTEMROOT",
                                             "ROTLIB_NO_LANDLOCK")
           if k in os.environ}
    env.update(HOME=str(kernel_dir / "home"), TMPDIR=str(kernel_dir / "tmp"),
               IPYTHONDIR=str(kernel_dir / "ipython"), MPLCONFIGDIR=str(kernel_dir / "mpl"),
               JUPYTER_RUNTIME_DIR=str(kernel_dir / "runtime"),
               JUPYTER_PATH=str(root / "share" / "jupyter"),
               JUPYTER_CONFIG_DIR=str(root / "config"), JUPYTER_DATA_DIR=str(root / "data"),
               JUPYTER_PLATFORM_DIRS="1", PYTEST_DISABLE_PLUGIN_AUTOLOAD="1",
               PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="agg", PYDEVD_DISABLE_FILE_VALIDATION="1",
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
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


