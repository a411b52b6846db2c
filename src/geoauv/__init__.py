"""geoauv — geometric control of underwater vehicles.

Layers, bottom to top (docs/conventions.md, checked by tests/test_layers.py): base →
geometry → vehicle → dynamics → analysis → actuation → planning → simulation → mission →
study → validation → report → cli.
The public entry points are re-exported here lazily (importing ``geoauv`` is cheap and
never pulls in optional dependencies); see docs/ for the conventions.
"""

from __future__ import annotations

# isort: off
# the geoauv command: Ctrl-C is answered from here on, before any other import
from . import _console  # noqa: F401
# isort: on

import importlib  # noqa: E402
from typing import Any  # noqa: E402

from ._version import __version__  # noqa: E402

#: public name → module that defines it
_EXPORTS = {
    # vehicle and the one dynamics model
    "load_vehicle": "geoauv.vehicle",
    "Vehicle": "geoauv.vehicle",
    "body_acceleration": "geoauv.dynamics",
    "inverse_dynamics": "geoauv.dynamics",
    "ModelParameters": "geoauv.dynamics",
    # geometry and analysis
    "connection_table": "geoauv.geometry.connection",
    "decoupling_fields": "geoauv.analysis",
    "input_set": "geoauv.analysis",
    "controllability": "geoauv.analysis",
    # actuation: allocation and time-optimal scaling
    "allocate": "geoauv.actuation",
    "Allocation": "geoauv.actuation",
    "time_optimal": "geoauv.actuation",
    "TimeOptimalResult": "geoauv.actuation",
    # planning
    "plan": "geoauv.planning",
    "PlanOptions": "geoauv.planning",
    # simulation
    "simulate": "geoauv.simulation",
    "simulate_batch": "geoauv.simulation",
    "SimulationResult": "geoauv.simulation",
    "BatchSimulationResult": "geoauv.simulation",
    # missions and studies
    "Mission": "geoauv.mission",
    "MissionRun": "geoauv.mission",
    "load_mission": "geoauv.mission",
    "execute": "geoauv.mission",
    "plan_mission": "geoauv.mission",
    "run_montecarlo": "geoauv.study",
    "MonteCarloResult": "geoauv.study",
    "run_atlas": "geoauv.study",
    "AtlasResult": "geoauv.study",
    # errors
    "GeoauvError": "geoauv.errors",
    "InputError": "geoauv.errors",
    "VehicleError": "geoauv.errors",
    "MissionError": "geoauv.errors",
    "InfeasibleError": "geoauv.errors",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'geoauv' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
