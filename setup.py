"""rotlib's one compiled loop (rotlib/_kernel.c), optional: where no C compiler is found the
build goes on without it and rotlib uses the numpy version of the same kernel. Everything
else is in pyproject.toml."""
from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "rotlib._kernel", ["rotlib/_kernel.c"], optional=True,
    # no fused multiply-add: the same bits as the numpy version (tests/test_batch_kernels.py)
    extra_compile_args=["-O2", "-ffp-contract=off"])])
