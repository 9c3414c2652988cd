"""Shared pytest configuration of rotlib's tests: the hypothesis profile and seeded sets.

Profile "rotlib" (loaded unless HYPOTHESIS_PROFILE names another): no deadline (the first
call of a function pays numpy's warm-up), a modest number of examples so that the whole
suite stays well under a minute on two cores, and, when CI is set, derandomised examples
and no example database, so that a CI run is reproducible and writes nothing.
"""

import os

import pytest
from hypothesis import HealthCheck, settings

_CI = bool(os.environ.get("CI"))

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


@pytest.fixture(scope="session")
def sets():
    """Seeded batches of 2000 rotations per named set (see strategies.sample_sets)."""
    return sample_sets(n=2000)
