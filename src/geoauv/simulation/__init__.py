"""Simulation of the full nonlinear model (one vehicle or a vectorised batch)."""

from .inputs import (
    ControlInput,
    as_control_input,
    constant_wrench,
    piecewise_constant,
    thruster_input,
    wrench_function,
)
from .simulator import BatchSimulationResult, SimulationResult, simulate, simulate_batch

__all__ = [
    "BatchSimulationResult",
    "ControlInput",
    "SimulationResult",
    "as_control_input",
    "constant_wrench",
    "piecewise_constant",
    "simulate",
    "simulate_batch",
    "thruster_input",
    "wrench_function",
]
