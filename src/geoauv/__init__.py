"""geoauv — geometric control of underwater vehicles.

Pipeline: vehicle → geometry → analysis → planning → actuation → simulation → report.
The public entry points are re-exported here; see docs/ for the conventions.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .dynamics import ModelParameters, body_acceleration, inverse_dynamics  # noqa: E402
from .errors import (  # noqa: E402
    GeoauvError,
    InfeasibleError,
    InputError,
    MissionError,
    VehicleError,
)
from .simulation import simulate, simulate_batch  # noqa: E402
from .vehicle import load_vehicle  # noqa: E402

__all__ = [
    "GeoauvError",
    "InfeasibleError",
    "InputError",
    "MissionError",
    "ModelParameters",
    "VehicleError",
    "__version__",
    "body_acceleration",
    "inverse_dynamics",
    "load_vehicle",
    "simulate",
    "simulate_batch",
]
