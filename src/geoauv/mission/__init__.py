"""Missions: the typed mission file and the pipeline that flies it.

plan → refine against the flown execution → allocate → discretise → simulate the full
model → verdict (:mod:`geoauv.mission.pipeline`), with feed-forward + SE(3) tracking (LQR
or PD gains) for what the model does not know (:mod:`geoauv.mission.tracking`).  The layer sits on
top of planning, actuation and simulation; reports and studies sit on top of it.
"""

from .flight import Flight, check_flight, fly, fly_schedule
from .pipeline import MissionRun, execute, kinematic_plan, plan_mission, prepare_flights
from .refine import RefineReport, max_flights, refine_plan
from .schedule import MissionSchedule, PlannedMotion, mission_schedule, planned_motion
from .spec import (
    ActuationOptions,
    ControlOptions,
    Expectation,
    Mission,
    RefineOptions,
    SimulationOptions,
    Tolerance,
    load_mission,
    mission_from_dict,
)
from .tracking import DEFAULT_BANDWIDTH, TrackingController, feedback_input, plan_reference
from .verdict import Cause, Verdict, judge

__all__ = [
    "ActuationOptions", "Cause", "ControlOptions", "DEFAULT_BANDWIDTH", "Expectation",
    "Flight", "Mission", "MissionRun", "MissionSchedule", "PlannedMotion", "RefineOptions",
    "RefineReport", "SimulationOptions", "Tolerance", "TrackingController", "Verdict",
    "check_flight", "execute", "feedback_input", "fly", "fly_schedule", "judge",
    "kinematic_plan", "load_mission", "max_flights", "mission_from_dict", "mission_schedule",
    "plan_mission", "plan_reference", "planned_motion", "prepare_flights", "refine_plan",
]
