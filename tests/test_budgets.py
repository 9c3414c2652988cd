"""Budgets are CPU seconds of the kernel, not wall-clock seconds: a function part's calls
(in the kernel) and a graded cell (by the grader, which watches the kernel's CPU time).

A call or cell that waits (sleeps, blocks) uses no CPU: it ends once it has waited a few times
its budget while idle, and is never "too slow"; one that computes ends after its CPU budget,
however fast or busy the machine is.
"""
import csv
import subprocess
import sys
import time

import nbformat

from rotlib.course.checks import _collect
from test_grade import insert, needs_bwrap, solved, source_notebook


def collect(fn, n):
    return _collect._rotlib_collect(lambda: fn, "p", inputs=list(range(n)))["outputs"]


def test_waiting_is_not_cpu_time():
    """40 calls of 0.1 s of sleep: 4 s of wall clock, more than the part's 3 s of CPU."""
    outputs = collect(lambda x: (time.sleep(0.1), x)[1], 40)
    assert outputs == list(range(40))


def test_computing_is_cpu_time():
    def busy(x):
        end = time.process_time() + 0.2
        while time.process_time() < end:
            pass
        return x
    outputs = collect(busy, 40)
    assert {"error": _collect.OUT_OF_TIME} in outputs
    done = [o for o in outputs if o != {"error": _collect.OUT_OF_TIME}]
    assert 10 <= len(done) <= 20 and done == list(range(len(done)))


def test_a_call_that_blocks_ends_on_the_wall_clock_bound():
    start = time.monotonic()
    outputs = collect(lambda x: time.sleep(60), 1)
    assert outputs[0]["error"].startswith("TimeoutError") and "waiting" in outputs[0]["error"]
    assert time.monotonic() - start < _collect.CALL_BUDGET * _collect.IDLE_FACTOR + 1


def test_a_call_that_computes_ends_on_its_cpu_budget():
    def forever(x):
        while True:
            pass
    outputs = collect(forever, 1)
    assert "CPU" in outputs[0]["error"]


SLOWED = """\
import time
end = time.monotonic() + 8           # 8 s of wall clock, a fifth of it computing
while time.monotonic() < end:
    t = time.process_time() + 0.01
    while time.process_time() < t:
        pass
    time.sleep(0.04)
"""


@needs_bwrap
def test_a_cell_is_timed_by_its_cpu_not_by_the_clock(tmp_path):
    """With a 3 s cell budget: a cell that runs 8 s of wall clock at a fifth of a core (as on
    a busy machine) uses 1.6 s of CPU and is not cut; a cell that sleeps is cut once it has
    waited its budget, long before the wall-clock bound (the notebook may run twice: forbid)."""
    subs = tmp_path / "subs"
    subs.mkdir()
    nbformat.write(source_notebook(), tmp_path / "tiny.ipynb")
    nbformat.write(insert(solved(), 2, SLOWED), subs / "slowed.ipynb")
    nbformat.write(insert(solved(), 2, "import time\ntime.sleep(600)"), subs / "asleep.ipynb")
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "tiny", str(subs),
                           "--out", str(tmp_path / "out"), "--source", str(tmp_path / "tiny.ipynb"),
                           "--jobs", "2", "--cell-timeout", "3"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with open(tmp_path / "out" / "grades.csv", newline="") as f:
        rows = {r["student"]: r for r in csv.DictReader(f)}
    assert rows["slowed"]["status"] == "ok" and rows["slowed"]["total"] == "5"
    assert rows["asleep"]["status"] == "timed out in cell 3"
    seconds = float(next(ln for ln in proc.stderr.splitlines() if " asleep " in ln)
                    .rsplit(" ", 1)[1].rstrip("s"))
    assert seconds < 2 * (3 + 6) < 3 * _collect.WALL_FACTOR
