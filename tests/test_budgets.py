"""Function parts are timed in CPU seconds of the kernel, not in wall-clock seconds.

A call that waits (sleeps, blocks) uses no CPU: it is bounded only by a generous wall-clock
limit and is never "too slow"; a call that computes is "too slow" after the part's CPU budget,
however fast or busy the machine is.
"""
import time

from rotlib.course.checks import _collect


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
    assert time.monotonic() - start < _collect.CALL_BUDGET * _collect.WALL_FACTOR + 1


def test_a_call_that_computes_ends_on_its_cpu_budget():
    def forever(x):
        while True:
            pass
    outputs = collect(forever, 1)
    assert "CPU" in outputs[0]["error"]
