"""Every Examples section in rotlib's docstrings runs and prints what it says."""
import doctest
import importlib
import pkgutil

import pytest

import rotlib

MODULES = sorted(m.name for m in pkgutil.walk_packages(rotlib.__path__, "rotlib.")
                 if not m.name.endswith("__main__"))


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples fail in {name}"
