"""rotlib: rotations in 3D after Spong, Hutchinson and Vidyasagar, *Robot Modeling and Control*, ch. 2.

Conventions, written down once:

- Active rotations, as in the text: ``rotz(t) @ v`` rotates the vector ``v`` by ``t`` about z.
- Angles in radians unless ``degrees=True``; returned angles in [-π, π] unless stated.
- Shapes broadcast: angles of shape S give matrices of shape S+(3, 3); matrices of shape
  S+(3, 3) give angle triples of shape S+(3,). A scalar gives a single 3×3 float64 array.
- The text's ``Atan2(x, y)`` (cosine-like argument first) is ``numpy.arctan2(y, x)``.
- ZYZ: R = R_{z,φ} R_{y,θ} R_{z,ψ}. RPY (the text's naming): R = R_{z,φ} R_{y,θ} R_{x,ψ},
  roll φ about z, pitch θ about y, yaw ψ about x.
- Every function that takes a rotation matrix checks it and raises
  :class:`NotARotationError` (a ``ValueError``) naming what is wrong and by how much.
- flags: ``branch`` is the integer 1 or -1, ``degrees`` True or False, ``tol`` (the largest
  accepted max |R^T R - I|) a finite positive real; anything else is refused.
- dtypes: integers and floats of any width (and object arrays of real numbers) are computed
  in float64 and come back float64. A float16/float32 rotation is rounded beyond the default
  ``tol=1e-9``; the error says so and suggests a tol (``pass tol=1e-6`` for float32).
- Refused with :class:`InputTypeError` (a ``TypeError`` and a ``ValueError``):
  complex (even with zero imaginary part), bool, text, dates, ``None``, masked arrays.
  Integers beyond float64 and non-finite values: ``ValueError``. :func:`is_rotation` never
  raises: False for all of these (per sample with a masked entry for a masked array).

The core imports only numpy; ``rotlib.symbolic`` (sympy) and ``rotlib.plot`` (matplotlib) are
imported by their full names.
"""
from ._backend import InputTypeError
from .so3 import NotARotationError, is_rotation, nearest_rotation
from .basic import rotx, roty, rotz
from .composition import compose
from .euler import zyz_to_matrix, matrix_to_zyz
from .rpy import rpy_to_matrix, matrix_to_rpy
from .axis_angle import axis_angle_to_matrix, matrix_to_axis_angle
from .quaternion import (matrix_to_quaternion, matrix_to_rotvec, quaternion_multiply,
                         quaternion_to_matrix, rotvec_to_matrix, skew, slerp)
from .rigid import (NotAHomogeneousTransformError, compose_homogeneous, homogeneous,
                    homogeneous_parts, homogeneous_rotation, homogeneous_translation,
                    inverse_homogeneous, is_homogeneous, transform_points, transform_vectors)
from .singularity import (SINGULAR_TOL, near_gimbal_lock, rpy_singular_margin,
                          singular_margin, zyz_singular_margin)

__version__ = "0.1.0"

__all__ = [
    "NotARotationError", "InputTypeError", "is_rotation", "nearest_rotation",
    "rotx", "roty", "rotz", "compose",
    "zyz_to_matrix", "matrix_to_zyz", "rpy_to_matrix", "matrix_to_rpy",
    "axis_angle_to_matrix", "matrix_to_axis_angle",
    "matrix_to_quaternion", "quaternion_to_matrix", "quaternion_multiply",
    "matrix_to_rotvec", "rotvec_to_matrix", "skew", "slerp",
    "SINGULAR_TOL", "near_gimbal_lock", "singular_margin",
    "zyz_singular_margin", "rpy_singular_margin",
    "homogeneous", "homogeneous_parts", "is_homogeneous", "NotAHomogeneousTransformError",
    "inverse_homogeneous", "transform_points", "transform_vectors",
    "homogeneous_rotation", "homogeneous_translation", "compose_homogeneous",
]
