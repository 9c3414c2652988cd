"""Shared pytest configuration of rotlib's tests: the hypothesis profile and seeded sets.

The browser tests' screenshots (``record_property("screenshot", path)``) are listed at the end
of the run, with pytest-xdist too (properties travel with the reports).

Profile "rotlib" (loaded unless HYPOTHESIS_PROFILE names another): no deadline (the first
call of a function pays numpy's warm-up), a modest number of examples so that the whole
suite stays well under a minute on two cores, and, when CI is set, derandomised examples
and no example database, so that a CI run is reproducible and writes nothing.
"""

import contextlib
import fcntl
import os
import pathlib
import sys

import pytest
from hypothesis import HealthCheck, settings

_CI = bool(os.environ.get("CI"))
# the course folder, for ``import run`` (the README's two commands)
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

settings.register_profile(
    "rotlib",
    deadline=None,
    max_examples=40,
    derandomize=_CI,
    database=None if _CI else settings.default.database,
    # the Euler laws are one set of test methods run by two classes (ZYZ and RPY); their
    # strategies do not depend on the class, which is what this health check guards against
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.differing_executors],
)
# a deeper local search: HYPOTHESIS_PROFILE=thorough python3 -m pytest tests/test_rpy.py
settings.register_profile("thorough", settings.get_profile("rotlib"), max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "rotlib"))

# after the profile is loaded: the strategies module decorates tests with @settings
from strategies import sample_sets  # noqa: E402


@contextlib.contextmanager
def _machine_lock(tmp_path_factory, how):
    """A lock all workers of this run share (the parent of their temporary folders)."""
    with open(tmp_path_factory.getbasetemp().parent / "rotlib-machine.lock", "a") as f:
        fcntl.flock(f, how)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@pytest.fixture(scope="module")
def no_machine_load(tmp_path_factory):
    """While a module that uses this runs (the browser tests: their waits are wall-clock),
    no test loads the machine on purpose."""
    with _machine_lock(tmp_path_factory, fcntl.LOCK_SH):
        yield


@pytest.fixture
def machine_load(tmp_path_factory):
    """A test that starts busy processes waits until no `no_machine_load` module runs."""
    with _machine_lock(tmp_path_factory, fcntl.LOCK_EX):
        yield


@pytest.fixture(scope="session")
def sets():
    """Seeded batches of 2000 rotations per named set (see strategies.sample_sets)."""
    return sample_sets(n=2000)


def pytest_terminal_summary(terminalreporter):
    """List the screenshots the browser tests took, so a failing run can be looked at."""
    paths = [value for reports in terminalreporter.stats.values() for report in reports
             for name, value in getattr(report, "user_properties", ()) if name == "screenshot"]
    if paths:
        terminalreporter.section("browser screenshots")
        for path in dict.fromkeys(paths):
            terminalreporter.write_line(path)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Two workers share the suite by groups (``--dist loadgroup``): a notebook's cells, and
    a test module, stay together on one worker (nbval runs a notebook's cells in one kernel,
    and a module's fixtures are built once); a module that marks its tests with groups of its
    own (``pytest.mark.xdist_group``) is split along them instead."""
    for item in items:
        if not any(True for _ in item.iter_markers("xdist_group")):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
