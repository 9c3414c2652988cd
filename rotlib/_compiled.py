"""The optional compiled loops of ``rotlib/_kernel.c`` (built by ``setup.py`` where a C
compiler is found): each name is None where the kernel was not built, or with the
environment variable ``ROTLIB_NO_C=1`` (to compare with, or rehearse, the numpy versions that
rotlib uses then)."""
import os
from typing import Callable, Optional

try:
    from . import _kernel  # type: ignore[attr-defined]  # a compiled module: no source to read
except ImportError:                # built without a C compiler
    _kernel = None
if os.environ.get("ROTLIB_NO_C"):
    _kernel = None

#: whether the compiled loops are in use
COMPILED = _kernel is not None
axis_angle_rows = getattr(_kernel, "axis_angle_rows", None)
rotvec_rows: Optional[Callable[..., int]] = getattr(_kernel, "rotvec_rows", None)
quaternion_rows: Optional[Callable[..., int]] = getattr(_kernel, "quaternion_rows", None)
orthonormality = getattr(_kernel, "orthonormality", None)
euler_rows: Optional[Callable[..., int]] = getattr(_kernel, "euler_rows", None)
shepperd_rows: Optional[Callable[..., int]] = getattr(_kernel, "shepperd_rows", None)
nearest_rows: Optional[Callable[..., None]] = getattr(_kernel, "nearest_rows", None)
