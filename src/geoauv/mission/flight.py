"""Fly a plan: its allocated, discretised thruster schedule driving the full nonlinear
model (the one simulator, :func:`geoauv.simulation.simulate`), and measure how the
flown motion ends against the goal.

This is the execution every verdict, refinement and report is judged by: the thrust
schedule :func:`~geoauv.mission.schedule.mission_schedule` exports, clipped to the
thrust limits, applied through the thruster matrix, integrated with the mission's
integrator and step, for the plan's duration plus ``simulation.extra_time``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._work import (
    ANNOUNCE_AFTER,
    FLIGHT_STEPS_PER_SECOND,
    check_memory,
    flight_bytes,
    share_printer,
)
from ..errors import MissionError
from ..geometry.pose import Pose
from ..planning.api import Plan
from ..simulation import SimulationResult, simulate, thruster_input
from .schedule import MissionSchedule, PlannedMotion, mission_schedule, planned_motion
from .spec import Mission

__all__ = ["Flight", "check_flight", "fly", "fly_schedule", "flight_size", "SURFACE_ALLOWANCE"]

Array = NDArray[np.float64]

#: m: how far above the surface (NED z < 0) the vehicle's origin may rise before a run
#: counts as surfacing (numerical noise of a path that starts at z = 0).
SURFACE_ALLOWANCE = 0.01

@dataclass(frozen=True)
class Flight:
    """One flown execution of a plan.

    schedule : the thruster schedule flown.  simulation : the simulated motion.
    planned : the plan sampled at the simulation's times.  produced : (k, n) N, the
    forces the thrusters give (the schedule clipped to the limits).
    final_position_error : m, final_attitude_error_deg : degrees, error_per_axis :
    x, y, z (m), roll, pitch, yaw (degrees), all of the simulated end against the goal.
    final_pose : x, y, z (m), roll, pitch, yaw (degrees) of the simulated end.
    min_depth, min_depth_time : m and s, the shallowest NED z of the flown path.
    max_tracking_deviation, max_tracking_deviation_time : m and s, the largest
    |planned − simulated| position distance.
    """

    schedule: MissionSchedule
    simulation: SimulationResult
    planned: PlannedMotion
    produced: Array
    final_position_error: float
    final_attitude_error_deg: float
    error_per_axis: dict[str, float]
    final_pose: list[float]
    min_depth: float
    min_depth_time: float
    max_tracking_deviation: float
    max_tracking_deviation_time: float
    controller: Any = None

    @property
    def end(self) -> tuple[Array, Array]:
        """(R, b) of the simulated end."""
        return self.simulation.rotations[-1], self.simulation.positions[-1]

    @property
    def status(self) -> str:
        """The simulation's status: "success" or "diverged" (not a verdict, see
        :class:`~geoauv.mission.verdict.Verdict`)."""
        return self.simulation.status

    @property
    def ok(self) -> bool:
        """Whether the flight was simulated to its end (status "success")."""
        return self.simulation.ok

    @property
    def ok_numerically(self) -> bool:
        """Alias of :attr:`ok`."""
        return self.ok

    def surfaced(self, allowance: float = SURFACE_ALLOWANCE) -> bool:
        """Whether the flown path rises above the surface.

        Parameters
        ----------
        allowance : float
            m above z = 0 tolerated (rounding of a path that skims the surface).

        Returns
        -------
        bool
            True when the shallowest depth is above −allowance.
        """
        return self.min_depth < -allowance


def flight_size(mission: Mission, duration: float, dt: float | None = None
                ) -> tuple[float, float, float]:
    """What one flight of ``duration`` seconds costs, known before it is flown.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    duration : float
        s: the plan's duration and the mission's extra time.
    dt : float, optional
        Fixed step, s (default the mission's ``simulation.dt``).

    Returns
    -------
    tuple
        (integration steps, estimated bytes, estimated seconds on this machine:
        :data:`geoauv._work.FLIGHT_STEPS_PER_SECOND`).
    """
    step = float(mission.simulation.dt if dt is None else dt)
    steps = float(duration) / step
    return steps, flight_bytes(steps, mission.vehicle.n_thrusters), \
        steps / FLIGHT_STEPS_PER_SECOND


def check_flight(mission: Mission, duration: float, dt: float | None = None) -> float:
    """Refuse, before it is flown, a flight whose memory estimate exceeds
    :data:`geoauv._work.MAX_MEMORY` (a plan that lasts 1e6 s, an extra time of 9e5 s);
    returns its estimated time.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    duration : float
        s: the plan's duration and the mission's extra time.
    dt : float, optional
        Fixed step, s (default the mission's ``simulation.dt``).

    Returns
    -------
    float
        The flight's estimated time, s.

    Raises
    ------
    MissionError
        Naming ``simulation.dt`` with the flight's size and memory.
    """
    steps, size, seconds = flight_size(mission, duration, dt)
    step = float(mission.simulation.dt if dt is None else dt)
    check_memory(size, f"{mission.path or mission.name}: simulation.dt",
                 f"a flight of {duration:g} s in {steps:.3g} steps of {step:g} s",
                 "raise simulation.dt, or shorten the flight (simulation.extra_time, the "
                 "segments' durations, [planner] max_speed)", MissionError)
    return seconds


def fly_schedule(mission: Mission, plan: Plan, schedule: MissionSchedule, *,
                 dt: float | None = None, controller: Any = None,
                 progress: Callable[[str], None] | None = None,
                 planned: Callable[[Array], PlannedMotion] | None = None) -> Flight:
    """Simulate ``schedule`` (or, with a tracking ``controller``, the controller around it)
    on the full model from the plan's start; see the module doc.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    schedule : MissionSchedule
        The thruster schedule.
    dt : float, optional
        Fixed step, s (default the mission's ``simulation.dt``).
    controller : TrackingController, optional
        Feedback around the schedule (None: open loop).
    progress : Callable, optional
        Called with a line each tenth of a flight estimated to take more than a few
        seconds.
    planned : Callable, optional
        The planned motion at the simulation's times (default the plan's,
        :func:`~geoauv.mission.schedule.planned_motion`; a schedule of the direct method
        gives its own, :mod:`geoauv.mission.polish`).

    Returns
    -------
    Flight
        The flight and its errors against the goal.
    """
    v = mission.vehicle
    step = float(mission.simulation.dt if dt is None else dt)
    seconds = check_flight(mission, schedule.duration, step)
    shares = (share_printer(progress, "flying", schedule.duration)
              if seconds > ANNOUNCE_AFTER else None)
    if controller is None:
        control = thruster_input(v.thruster_matrix, schedule.forces, schedule.t,
                                 limits=v.thrust_limits)
    else:
        from .tracking import feedback_input

        control = feedback_input(controller, v.thruster_matrix)
    sim = simulate(v, schedule.duration, control, initial_pose=plan.start, dt=step,
                   method=mission.simulation.method, progress=shares)
    planned_at = planned_motion(plan, sim.t) if planned is None else planned(sim.t)
    dev = np.linalg.norm(planned_at.positions - sim.positions, axis=1)
    goal, reached = Pose(*plan.goal), Pose(sim.rotations[-1], sim.positions[-1])
    lo, hi = v.thrust_limits
    k_min = int(np.argmin(sim.positions[:, 2]))
    return Flight(schedule, sim, planned_at, np.clip(schedule.forces, lo, hi),
                  goal.position_error(reached), goal.attitude_error_deg(reached),
                  goal.axis_errors(reached), reached.to_values(), float(sim.positions[k_min, 2]),
                  float(sim.t[k_min]),
                  float(dev.max()), float(sim.t[int(np.argmax(dev))]), controller)


def fly(mission: Mission, plan: Plan, *, dt: float | None = None,
        progress: Callable[[str], None] | None = None) -> Flight:
    """Schedule and fly ``plan`` open loop (see the module doc).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    dt : float, optional
        Fixed step, s (default the mission's ``simulation.dt``).
    progress : Callable, optional
        Called with one line of text per stage.

    Returns
    -------
    Flight
        The flight.

    Raises
    ------
    InfeasibleError
        The plan cannot be scheduled.
    """
    schedule = mission_schedule(mission, plan, progress=progress)
    return fly_schedule(mission, plan, schedule, dt=dt)
