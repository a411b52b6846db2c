"""The mission pipeline: plan → refine → allocate → discretise → simulate → verdict.

:func:`execute` runs it for a loaded mission and returns a typed
:class:`MissionRun`; ``geoauv run`` renders that into files (:mod:`geoauv.report`), the
Monte-Carlo studies (:mod:`geoauv.study`) perturb its schedule.  Nothing here writes a
file or prints.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .._jit import announce_compiling
from .._work import announce, duration_text
from ..errors import InfeasibleError, MissionError
from ..planning.api import Plan, plan, plan_segments
from .attribution import attribute_miss
from .flight import Flight, check_flight, fly_schedule
from .polish import Optimisation, method_verdict, optimise, require_optimal
from .refine import RefineReport, max_flights, refine_plan
from .schedule import MissionSchedule, mission_schedule
from .spec import Mission
from .tracking import (
    DEFAULT_BANDWIDTH,
    TrackingController,
    flown_reference,
    integrator_times,
    plan_reference,
    tabulated_reference,
)
from .verdict import Verdict, judge, judge_infeasible, note_refinement, rank_causes

__all__ = ["MissionRun", "execute", "kernel_groups", "kinematic_plan", "plan_mission",
           "prepare_flights"]

Progress = Callable[[str], None] | None


def _say(progress: Progress, text: str) -> None:
    if progress is not None:
        progress(text)


def kinematic_plan(mission: Mission) -> Plan:
    """The mission's kinematic plan: its explicit segments, or the planner's chain.

    Parameters
    ----------
    mission : Mission
        The loaded mission.

    Returns
    -------
    Plan
        The plan (``status`` "infeasible" when no chain reaches the goal).
    """
    if mission.segments:
        return plan_segments(mission.vehicle, mission.start, list(mission.segments),
                             mission.inputs, goal=mission.goal)
    assert mission.goal is not None
    p = plan(mission.vehicle, mission.start, mission.goal, mission.inputs,
             options=mission.planner)
    if mission.goal_values is not None:
        p = replace(p, goal_values=list(mission.goal_values))
    return p


@dataclass(frozen=True)
class MissionRun:
    """Everything a run computed.

    mission : the mission.  kinematic : the plan as the planner (or the mission's
    explicit segments) gave it.  plan : the plan flown (refined when the mission
    refines).  refinement : what the refinement did (None when off).
    schedule : the thruster schedule flown (None when infeasible).  flight : the
    open-loop flight (None when infeasible).  verdict : ok and its causes (``status``
    and ``ok`` of the run are the verdict's).
    feedback : the flight with the tracking controller (None unless asked).
    optimisation : what the polish and the direct-method fallback did
    (:mod:`geoauv.mission.polish`; None when the mission asks for neither).  When it
    kept a direct-method plan, ``schedule``, ``flight`` and ``verdict`` are that plan's
    (``plan`` stays the geometric chain it started from) and ``method`` says so.
    """

    mission: Mission
    kinematic: Plan
    plan: Plan
    refinement: RefineReport | None
    schedule: MissionSchedule | None
    flight: Flight | None
    verdict: Verdict
    feedback: Flight | None = None
    feedback_verdict: Verdict | None = None
    optimisation: Optimisation | None = None

    @property
    def method(self) -> str:
        """Which method produced the flown plan: "geometric", "polished" or "direct"."""
        return "geometric" if self.optimisation is None else self.optimisation.method

    @property
    def motion_time(self) -> float:
        """s, the flown plan's motion time (the geometric plan's, or the kept direct
        plan's)."""
        kept = None if self.optimisation is None else self.optimisation.kept
        return float(self.plan.total_time) if kept is None else kept.duration

    @property
    def status(self) -> str:
        """The verdict's status: "success", "infeasible", "diverged" or "missed"."""
        return self.verdict.status

    @property
    def ok(self) -> bool:
        """Whether the mission met its verdict's rules."""
        return self.verdict.ok


def prepare_flights(mission: Mission, plan: Plan, progress: Progress = None) -> None:
    """Before the first flight of ``plan``: refuse one too large for memory
    (:func:`~geoauv.mission.flight.check_flight`) and say how long the flights take when
    that is more than a few seconds (for a refined plan, the refinement's bound on its
    flights, :func:`~geoauv.mission.refine.max_flights`).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The kinematic plan about to be flown (or refined).
    progress : Callable, optional
        Called with the announcement.

    Raises
    ------
    MissionError
        A flight beyond the memory bound (the message gives its size).
    """
    duration = float(plan.total_time) + float(mission.simulation.extra_time)
    seconds = check_flight(mission, duration)
    steps = duration / float(mission.simulation.dt)
    what = f"each flight: {duration:g} s in {steps:.3g} steps ({duration_text(seconds)})"
    if mission.refine.enabled and plan.chain is not None:
        n = max_flights(mission)
        announce(progress, f"{what}; the refinement flies at most {n} of them", n * seconds)
    else:
        announce(progress, f"flying {duration:g} s in {steps:.3g} steps of "
                           f"{mission.simulation.dt:g} s", seconds)


def plan_mission(mission: Mission, *, progress: Progress = None) -> Plan:
    """The plan a mission flies: the kinematic plan, refined against its flown execution
    when the mission refines (``[refine]``, on for planner missions).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    progress : Callable, optional
        Called with one line of text per stage.

    Returns
    -------
    Plan
        The plan.
    """
    p = kinematic_plan(mission)
    if p.feasible and p.segments:
        prepare_flights(mission, p, progress)
    if mission.refine.enabled and p.feasible and p.chain is not None and p.segments:
        p, _, _ = refine_plan(mission, p, progress=progress)
    return p


def kernel_groups(*, feedback: bool = False, method: str = "rkmk4") -> tuple[str, ...]:
    """The compiled kernels' groups (:data:`geoauv._jit.KERNELS`) that planning and flying
    a mission uses: what :func:`geoauv._jit.announce_compiling` is told before the work.

    Parameters
    ----------
    feedback : bool
        The flights also track the plan with feedback (the LQR's gains).
    method : str
        The simulation's integrator ("rkmk4", else an adaptive one).

    Returns
    -------
    tuple of str
        The groups.
    """
    return (("planner", "flight") + (("feedback",) if feedback else ())
            + (() if method == "rkmk4" else ("adaptive",)))


def execute(mission: Mission, *, feedback: bool = False, progress: Progress = None,
            bandwidth: float = DEFAULT_BANDWIDTH, feedback_law: str = "lqr") -> MissionRun:
    """Run the whole pipeline on a loaded mission (module doc).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    feedback : bool
        Also fly the schedule with the tracking controller.
    progress : Callable, optional
        Called with one line of text per stage.
    bandwidth : float
        The tracking controller's bandwidth, rad/s (feedback law "pd").
    feedback_law : str
        "lqr" (finite-horizon LQR along the plan, :mod:`geoauv.mission.lqr`) or "pd".

    Returns
    -------
    MissionRun
        Everything the run computed; ``status`` and ``ok`` are its verdict's.
    """
    optimal = mission.polish != "off" or mission.fallback
    if optimal:        # before any work: a missing extra is bad input, not a late failure
        require_optimal("[planner] polish" if mission.polish != "off"
                        else "[planner] fallback")
    announce_compiling(kernel_groups(feedback=feedback, method=mission.simulation.method),
                       progress)
    _say(progress, f"planning {mission.name} ({mission.vehicle.name}, {mission.inputs.label})")
    kin = kinematic_plan(mission)
    refinement = None
    flown = kin
    schedule: MissionSchedule | None = None
    flight: Flight | None = None
    if not kin.feasible or kin.trajectory is None or not kin.segments:
        verdict = judge_infeasible(kin.reason or "no trajectory")
    else:
        try:
            try:
                prepare_flights(mission, kin, progress)  # too large: refused before a flight
            except MissionError as exc:
                if mission.segments:
                    raise                 # the user's own segments: bad input (exit 2)
                # the planner's chain: a plan too long to fly is an outcome, not bad input
                # (and the direct method may still be tried)
                raise InfeasibleError(f"the planned chain cannot be flown: {exc}") from exc
            if mission.refine.enabled and kin.chain is not None:
                _say(progress, "refining the chain against the flown execution")
                flown, _, refinement = refine_plan(mission, kin, progress=progress)
            _say(progress, f"controls (potential {mission.controls.potential}, drag "
                           f"{mission.controls.drag})")
            schedule = mission_schedule(mission, flown, progress=progress)
        except InfeasibleError as exc:
            verdict = judge_infeasible(str(exc))
        else:
            _say(progress, f"simulating {schedule.duration:g} s (dt "
                           f"{mission.simulation.dt:g} s, {mission.simulation.method})")
            flight = fly_schedule(mission, flown, schedule, progress=progress)
            _say(progress, f"simulation {flight.simulation.status}: "
                           f"{flight.simulation.message}")
            verdict = judge(mission, flown, flight)
            if (not verdict.ok and flight.simulation.status == "success"
                    and mission.expect is None):
                _say(progress, "measuring what did most to the miss (a flight per "
                               "candidate cause)")
                verdict = rank_causes(verdict, attribute_miss(mission, flown, flight),
                                      step=schedule.step)
            verdict = note_refinement(verdict, refinement)
    opt = None
    if optimal:
        _say(progress, "direct optimisation (CasADi + IPOPT): "
                       + (f"polish ({mission.polish})" if mission.polish != "off" else "")
                       + (", " if mission.polish != "off" and mission.fallback else "")
                       + ("fallback if no geometric chain arrives" if mission.fallback
                          else ""))
        opt = optimise(mission, flown, flight, verdict)
        _say(progress, f"direct optimisation: {opt.method} plan flown ({opt.sentence})")
        kept = opt.kept
        if kept is not None:
            schedule, flight = kept.schedule, kept.flight
        verdict = method_verdict(opt, verdict)
    if schedule is None or flight is None:
        return MissionRun(mission, kin, flown, refinement, None, None, verdict,
                          optimisation=opt)
    fb = fb_verdict = None
    if feedback:
        _say(progress, "simulating with feedback (" + (
            f"PD, bandwidth {bandwidth:g} rad/s)" if feedback_law == "pd"
            else "finite-horizon LQR along the plan)"))
        # the reference tabulated once at every time the fixed-step integrator visits:
        # a refined plan's nominal flight (its kinematic chain ends off the goal by the
        # drift it absorbs), else the plan itself; an adaptive integrator samples the
        # plan on demand
        # (a direct-method plan: its nominal flight too, tabulated every half step for
        # an adaptive integrator)
        direct = opt is not None and opt.kept is not None
        dt = mission.simulation.dt
        if mission.simulation.method == "rkmk4":
            _, stages = integrator_times(schedule.duration, dt, schedule.t[1:])
            reference = (flown_reference(mission, flown, schedule, dt, stages)
                         if refinement is not None or direct
                         else tabulated_reference(flown, stages))
        elif direct:
            reference = flown_reference(mission, flown, schedule, dt,
                                        np.arange(0.0, schedule.duration + dt, 0.5 * dt))
        else:
            reference = plan_reference(flown)
        ctl = TrackingController.for_mission(mission, schedule, reference, bandwidth,
                                             law=feedback_law)
        fb = fly_schedule(mission, flown, schedule, controller=ctl, progress=progress)
        # against the tolerance even for a seed reproduction: feedback is geoauv's own
        fb_verdict = judge(mission, flown if opt is None or opt.kept is None else None, fb,
                           reproduction=False)
    return MissionRun(mission, kin, flown, refinement, schedule, flight, verdict, fb,
                      fb_verdict, opt)

