"""Plain-function SO(3)/SE(3) layer (numpy in, numpy out, vectorised over batch axes).

Conventions: ``docs/conventions.md``. ``exp`` and ``log`` here are the SE(3) maps;
the SO(3) ones are ``exp_so3`` and ``log_so3``.
"""

from __future__ import annotations

from .rotations import (
    euler_deg_to_rotation,
    euler_from_rotation,
    quaternion_from_rotation,
    quaternion_multiply,
    quaternion_normalize,
    rotation_from_euler,
    rotation_from_quaternion,
    rotation_to_euler_deg,
    rotation_x,
    rotation_y,
    rotation_z,
)
from .se3 import (
    Ad,
    ad,
    bracket,
    coadjoint,
    compose,
    exp,
    exp_matrix,
    hat,
    inverse,
    log,
    log_error,
    pose_matrix,
    right_jacobian_inv_se3,
    right_jacobian_se3,
    vee,
)
from .so3 import (
    cross3,
    exp_so3,
    hat3,
    left_jacobian_inv_so3,
    left_jacobian_so3,
    log_so3,
    project_to_so3,
    right_jacobian_inv_so3,
    right_jacobian_so3,
    rotation_angle,
    vee3,
)

__all__ = [
    # so3
    "cross3",
    "hat3",
    "vee3",
    "exp_so3",
    "log_so3",
    "left_jacobian_so3",
    "left_jacobian_inv_so3",
    "right_jacobian_so3",
    "right_jacobian_inv_so3",
    "project_to_so3",
    "rotation_angle",
    # se3
    "hat",
    "vee",
    "exp",
    "exp_matrix",
    "log",
    "ad",
    "bracket",
    "coadjoint",
    "Ad",
    "pose_matrix",
    "compose",
    "inverse",
    "log_error",
    "right_jacobian_se3",
    "right_jacobian_inv_se3",
    # rotations
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "rotation_from_euler",
    "euler_from_rotation",
    "euler_deg_to_rotation",
    "rotation_to_euler_deg",
    "quaternion_from_rotation",
    "rotation_from_quaternion",
    "quaternion_multiply",
    "quaternion_normalize",
]
