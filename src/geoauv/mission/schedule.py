"""From a plan to the thruster schedule that is flown: controls → allocation →
piecewise-constant steps (seed §5.5; docs/mission-format.md).

:func:`mission_schedule` is exactly what ``geoauv run`` simulates and exports, what
the refinement flies (:mod:`geoauv.mission.refine`) and what the Monte-Carlo studies
perturb (:mod:`geoauv.study`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..actuation import Allocation, allocate, discretise
from ..errors import InfeasibleError
from ..planning.api import Plan
from ..planning.controls import Controls
from .few_switch import few_switch_schedules
from .spec import Mission
from .stepping import SampledFlight, choose_step

__all__ = ["MissionSchedule", "PlannedMotion", "mission_schedule", "planned_motion"]

Array = NDArray[np.float64]
Progress = Callable[[str], None] | None


def _say(progress: Progress, text: str) -> None:
    if progress is not None:
        progress(text)


@dataclass(frozen=True)
class PlannedMotion:
    """A plan sampled at times t (n,) s: rotations (n, 3, 3), positions (n, 3) m, body
    twists (n, 6); after the plan's end it rests at its final pose."""

    t: Array
    positions: Array
    rotations: Array
    twists: Array


def planned_motion(plan: Plan, t: Any) -> PlannedMotion:
    """The plan sampled at times t; after its end it rests at the final pose.

    Parameters
    ----------
    plan : Plan
        The plan.
    t : (n,) array
        Times, s.

    Returns
    -------
    PlannedMotion
        Poses and twists at t.
    """
    assert plan.trajectory is not None
    tt = np.asarray(t, dtype=float)
    total = float(plan.total_time)
    s = plan.trajectory.sample(np.minimum(tt, total))
    tw = np.array(s["twists"], dtype=float)
    tw[tt > total] = 0.0
    return PlannedMotion(tt, np.asarray(s["positions"], dtype=float),
                         np.asarray(s["rotations"], dtype=float), tw)


@dataclass(frozen=True)
class MissionSchedule:
    """The exported piecewise-constant thruster schedule of a planned mission.

    t : (k,) s, step start times (forces[i] holds on [t[i], t[i+1]); the last row — the
        plan's rest forces — holds to the end).  forces : (k, n) N, commanded thruster
        forces (within the limits: the allocation keeps them there).  duration : s, the
        simulated time (plan total time + ``simulation.extra_time``).  plan : the plan.
    controls : the plan's dynamic controls.  allocation : the Allocation of those
        controls.  rest : (n,) the forces held after the plan ends.  step : s, the
        schedule step (None for few-switch schedules); mode : how steps were formed.
    """

    t: Array
    forces: Array
    duration: float
    plan: Plan
    controls: Controls
    allocation: Allocation
    rest: Array
    step: float | None = None
    mode: str = "hold"


def mission_schedule(mission: Mission, plan: Plan, *, progress: Progress = None
                     ) -> MissionSchedule:
    """Controls → allocation → sample-and-hold thruster schedule of ``plan``.

    This is exactly the schedule ``geoauv run`` simulates and exports.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    progress : Callable, optional
        Called with one line of text per stage.

    Returns
    -------
    MissionSchedule
        The schedule.

    Raises
    ------
    InfeasibleError
        The plan has no trajectory or its controls cannot be computed.
    """
    if plan.trajectory is None or not plan.segments:
        raise InfeasibleError(f"infeasible: {plan.reason or 'no trajectory'}")
    v = mission.vehicle
    ct, sim_opts, act = mission.controls, mission.simulation, mission.actuation
    controls = plan.controls(sample_dt=ct.sample_dt, potential=ct.potential, drag=ct.drag,
                             on_unattainable=ct.on_unattainable)
    # axis-based input sets use the thrusters whose wrench lies in their span
    working = mission.inputs.working_thrusters(v.thruster_matrix)
    _say(progress, f"allocation on {len(working)} thrusters")
    alloc = allocate(v, controls.wrench, working=working, times=controls.t)
    rest = allocate(v, controls.compensation[-1], working=working).forces[0]
    mode = act.step_mode
    step: Any = act.step if act.step is not None else float(ct.sample_dt)
    if step == "auto":
        # the largest step whose simulated discretisation error stays under the bounds
        # (the wrench is B·u: stepping the wrench and stepping the forces are the same)
        choice = choose_step(SampledFlight(v, controls.t, alloc.achieved,
                                           initial_pose=plan.start, dt=float(sim_opts.dt)),
                             bound_position=act.step_bound_position,
                             bound_attitude_deg=act.step_bound_attitude_deg, mode=mode)
        step = choice.step if choice.step is not None else float(ct.sample_dt)
        _say(progress, f"schedule step chosen: {step:g} s")
    # steps restart at every segment boundary, where the control jumps: the flown
    # schedule then moves continuously with the segments' durations
    tg, fg = discretise(controls.t, alloc.forces, float(step), mode,
                        breaks=plan.trajectory.boundaries)
    step_used: float | None = float(step)
    mode_used = str(mode)
    total = float(plan.total_time)
    if mission.switches is not None:
        # few-switch: every motion flown as its piecewise-constant thrust schedule with at
        # most `switches` switchings (durations near the time-optimal ones)
        _say(progress, f"few-switch schedules (at most {mission.switches} switchings per "
                       "motion)")
        arcs_t: list[float] = []
        arcs_f: list[Array] = []
        t0 = 0.0
        for seg in few_switch_schedules(v, plan.trajectory, mission.inputs,
                                        int(mission.switches), potential=ct.potential):
            starts = [0.0, *[float(x) for x in seg.switch_times]]
            arcs_t += [t0 + x for x in starts]
            arcs_f += [np.asarray(row, dtype=float) for row in seg.forces]
            t0 += float(seg.duration)
        tg, fg = np.asarray(arcs_t), np.vstack(arcs_f)
        step_used, mode_used = None, f"few-switch (k = {mission.switches})"
        total = t0
    if tg[-1] < total:
        tg = np.append(tg, total)
        fg = np.vstack([fg, rest])
    duration = total + float(sim_opts.extra_time)
    return MissionSchedule(np.asarray(tg, dtype=float), np.asarray(fg, dtype=float), duration,
                           plan, controls, alloc, np.asarray(rest, dtype=float),
                           step=step_used, mode=mode_used)
