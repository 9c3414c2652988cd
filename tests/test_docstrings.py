"""Every Examples section in rotlib's docstrings runs and prints what it says."""
import doctest
import importlib
import pkgutil

import numpy as np
import pytest

import rotlib

DEFAULT_PRINT = dict(edgeitems=3, infstr="inf", linewidth=75, nanstr="nan", precision=8,
                     suppress=False, threshold=1000, formatter=None, sign="-",
                     floatmode="maxprec", legacy=False)

MODULES = sorted(m.name for m in pkgutil.walk_packages(rotlib.__path__, "rotlib.")
                 if not m.name.endswith("__main__"))


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    with np.printoptions(**DEFAULT_PRINT):   # whatever an earlier test set (a notebook's 4 digits)
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples fail in {name}"
