"""rotlib: rotations in 3D after Spong, Hutchinson and Vidyasagar, *Robot Modeling and Control*, ch. 2.

Active rotations, radians unless ``degrees=True``, shapes that broadcast like numpy, the
text's ``Atan2(x, y)`` as ``numpy.arctan2(y, x)``, ZYZ as R_{z,φ} R_{y,θ} R_{z,ψ} and the text's
roll-pitch-yaw as R_{z,φ} R_{y,θ} R_{x,ψ}. The conventions, the input rules and the errors
are written down once, in the repository's ``docs/rotlib.md``; each function's docstring gives
its parameters and examples.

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
