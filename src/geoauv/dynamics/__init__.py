"""The one dynamics model (seed chapter 2) used by planner, allocator and simulator."""

from ..geometry.se3 import coadjoint
from .equations import (
    body_acceleration,
    damping_wrench,
    inverse_dynamics,
    kinetic_energy,
    parameters_of,
    restoring_wrench,
    spatial_momentum,
)
from .parameters import ModelParameters

__all__ = [
    "ModelParameters",
    "body_acceleration",
    "coadjoint",
    "damping_wrench",
    "inverse_dynamics",
    "kinetic_energy",
    "parameters_of",
    "restoring_wrench",
    "spatial_momentum",
]
