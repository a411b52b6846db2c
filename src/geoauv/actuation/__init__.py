"""Actuation: thrust allocation, thrust ↔ command maps, stepped schedules, export, effort,
time-optimal and minimum-effort scalings.

Nothing here flies the vehicle: what is checked on the simulator (few-switch schedules,
the error of stepping a control) is in :mod:`geoauv.mission`.

Seed §5.5 (the discretised control structure, Tables 9 and 12) and App. B.2/B.4
(thrust ↔ voltage on [−3, 3] V).  Conventions: docs/conventions.md.
"""

from __future__ import annotations

from .allocation import (
    ALLOCATION_METHODS,
    ATTAINABLE_TOL,
    Allocation,
    Saturation,
    allocate,
    allocation_matrix,
    is_attainable,
    max_wrench_along,
    minimum_norm_saturates,
)
from .command_maps import (
    ARDUSUB_NEUTRAL_US,
    ARDUSUB_PWM_RANGE_US,
    ARDUSUB_US_PER_UNIT,
    ARDUSUB_VECTORED6DOF,
    ARDUSUB_VECTORED6DOF_FACTORS,
    ArduSubMotor,
    CommandConversion,
    ardusub_pwm,
    command_to_thrust,
    derive_ardusub_mapping,
    normalised_from_pwm,
    pwm_from_normalised,
    thrust_range,
    thrust_to_command,
    thrust_to_command_detail,
)
from .energy import EnergyReport, actuation_energy, thrust_squared_integral
from .export import CommandSchedule, command_schedule, write_command_csv, write_command_json
from .min_effort import MinEffortResult, min_effort_scaling
from .path_dynamics import KinematicPath, PathDynamics
from .profile import NodeScaling, TimeOptimalResult
from .schedules import discretise
from .timeopt import time_optimal
from .timeopt_reference import brute_force_time_optimal
from .zonotope import Zonotope

__all__ = [
    "KinematicPath",
    "MinEffortResult",
    "NodeScaling",
    "PathDynamics",
    "TimeOptimalResult",
    "Zonotope",
    "brute_force_time_optimal",
    "min_effort_scaling",
    "time_optimal",
    "ARDUSUB_NEUTRAL_US",
    "ARDUSUB_PWM_RANGE_US",
    "ARDUSUB_US_PER_UNIT",
    "ARDUSUB_VECTORED6DOF",
    "ARDUSUB_VECTORED6DOF_FACTORS",
    "ATTAINABLE_TOL",
    "ALLOCATION_METHODS",
    "Allocation",
    "ArduSubMotor",
    "CommandConversion",
    "CommandSchedule",
    "EnergyReport",
    "Saturation",
    "actuation_energy",
    "allocate",
    "allocation_matrix",
    "ardusub_pwm",
    "command_schedule",
    "command_to_thrust",
    "derive_ardusub_mapping",
    "discretise",
    "is_attainable",
    "minimum_norm_saturates",
    "max_wrench_along",
    "normalised_from_pwm",
    "pwm_from_normalised",
    "thrust_range",
    "thrust_squared_integral",
    "thrust_to_command",
    "thrust_to_command_detail",
    "write_command_csv",
    "write_command_json",
]
