"""Vehicle model, vehicle description files and presets (docs/vehicle-format.md)."""

from __future__ import annotations

from .describe import format_vehicle, vehicle_to_json
from .model import AXIS_NAMES, CommandMap, Provenance, QuadraticDamping, Thruster, Vehicle
from .schema import list_presets, load_vehicle, preset_path, vehicle_from_dict

__all__ = [
    "AXIS_NAMES",
    "CommandMap",
    "Provenance",
    "QuadraticDamping",
    "Thruster",
    "Vehicle",
    "format_vehicle",
    "list_presets",
    "load_vehicle",
    "preset_path",
    "vehicle_from_dict",
    "vehicle_to_json",
]
