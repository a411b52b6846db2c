"""Actuation: thrust allocation, thrust ↔ command maps, stepped schedules, export, effort.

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
from .schedules import (
    DEFAULT_STEP_CANDIDATES,
    DiscretisationError,
    StepChoice,
    choose_step,
    discretisation_error,
    discretise,
)
from .timeopt import (
    FewSwitchResult,
    TimeOptimalResult,
    brute_force_time_optimal,
    few_switch,
    time_optimal,
)
from .zonotope import Zonotope

__all__ = [
    "FewSwitchResult",
    "KinematicPath",
    "MinEffortResult",
    "PathDynamics",
    "TimeOptimalResult",
    "Zonotope",
    "brute_force_time_optimal",
    "few_switch",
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
    "DEFAULT_STEP_CANDIDATES",
    "DiscretisationError",
    "EnergyReport",
    "Saturation",
    "StepChoice",
    "actuation_energy",
    "allocate",
    "allocation_matrix",
    "ardusub_pwm",
    "choose_step",
    "command_schedule",
    "command_to_thrust",
    "derive_ardusub_mapping",
    "discretisation_error",
    "discretise",
    "is_attainable",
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
