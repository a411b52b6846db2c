"""Geometric analysis: input distributions, controllability, decoupling vector fields."""

from .controllable import ControllabilityReport, controllability
from .decoupling import DecouplingComponent, DecouplingResult, decoupling_fields
from .inputs import InputSet, coordinate_input_sets, input_set

__all__ = [
    "ControllabilityReport", "DecouplingComponent", "DecouplingResult", "InputSet",
    "controllability", "coordinate_input_sets", "decoupling_fields", "input_set",
]
