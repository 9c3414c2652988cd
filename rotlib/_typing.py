"""The type names of rotlib's signatures.

rotlib writes each formula once for both evaluators (``math`` on floats, numpy on arrays,
see :mod:`rotlib._backend`), so the entries inside a formula are "a float or an array":
:data:`Real`, which the type checker cannot narrow further and treats as ``Any``.
"""
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Array", "ArrayLike", "Bool", "Mask", "Namespace", "Real"]

#: what every map returns: float64 arrays (one matrix, or a batch of them)
Array = NDArray[np.float64]
#: which samples of a batch a condition holds for
Mask = NDArray[np.bool_]
#: a Python float or a float64 array: the entries a formula works on under either evaluator
Real = Any
#: :data:`rotlib._backend.SCALAR` or :data:`rotlib._backend.VECTOR` (``atan2``, ``sqrt`` ...)
Namespace = Any
#: what an ``is_...`` test returns: a bool for one input, a bool array for a batch
Bool = Any
