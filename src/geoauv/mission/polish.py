"""Geometric plans polished to optimal, and the direct method as the fallback.

Two uses of the one direct transcription (:mod:`geoauv.planning.direct`, CasADi +
IPOPT, the optional extra ``geoauv[optimal]``), both judged by what the vehicle does:

* **polish** (``[planner] polish = "time"`` or ``"effort"``): the refined geometric
  chain's flight — its states at the shooting nodes and the thrusts it flew, averaged
  over each interval — is IPOPT's warm start on the full model with the thrust limits;
  it minimises the motion time ("time", a free T) or ∫u² dt at the geometric plan's
  duration ("effort").  The same problem is also solved from the standard SE(3)-geodesic
  guess (:func:`~geoauv.planning.direct.geodesic_guess`), since a minimum-time problem
  has many local optima and either start may find the better one.  Every answer is
  flown on geoauv's simulator exactly as every plan is
  (:func:`~geoauv.mission.flight.fly_schedule`) and judged by the same rules
  (:func:`~geoauv.mission.verdict.judge`); the shortest (cheapest) that arrives replaces
  the geometric plan when it is shorter (cheaper).  Otherwise the geometric plan stands.
* **fallback** (``[planner] fallback``, on by default whenever ``polish`` is): when no
  geometric chain arrives (none is found, or the refined one misses and no polish
  arrives), the minimum-time direct method from the SE(3) geodesic is tried before the
  run is called NOT OK (for "time" it is the polish's second start, solved once).

Both are deterministic (IPOPT is bounded by iterations, never by the clock).  The
result says which method produced the flown plan ("geometric"; "polished": from the
geometric plan's flight; "direct": from the geodesic), every candidate's motion time and
whether it arrives, IPOPT's status and iterations, and how far the flown plan is from
the geometric motion (:class:`Optimisation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._optional import require
from ..actuation import Allocation, allocate, thrust_squared_integral
from ..dynamics.equations import parameters_of, restoring_wrench
from ..geometry.rotations import quaternion_from_rotation
from ..geometry.so3 import exp_so3, log_so3
from ..planning.api import Plan
from ..planning.controls import Controls
from ..planning.direct import (
    DirectGuess,
    DirectOptions,
    DirectSolution,
    geodesic_guess,
    solve_direct,
)
from .flight import Flight, fly_schedule
from .schedule import MissionSchedule, PlannedMotion
from .spec import POLISH_MODES, Mission
from .verdict import Verdict, judge

__all__ = ["DirectPlan", "Optimisation", "POLISH_ITERATIONS", "direct_options", "direct_plan",
           "fly_direct", "method_verdict", "optimise", "polish", "require_optimal", "warm_start",
           "with_direct_options"]

Array = NDArray[np.float64]

#: samples per shooting interval over which the geometric schedule's forces are averaged
_AVERAGE = 50

#: IPOPT iterations of a polish: from a geometric plan's flight the minimum-time
#: problem of an under-actuated vehicle gets most of its gain within a few hundred
#: iterations and then often stalls short of IPOPT's tolerance (ODIN {3,4,5}: T from
#: 18.7 s to 12.4 s by iteration 200, no further by 1000); its last iterate is flown
#: and kept only if it arrives.  The fallback from the geodesic keeps the direct
#: method's own cap (:class:`~geoauv.planning.direct.DirectOptions`, 3000).
POLISH_ITERATIONS = 500


def require_optimal(feature: str) -> Any:
    """Import CasADi, or raise the one-line error naming the extra.

    Parameters
    ----------
    feature : str
        What needs it (``--polish``, ``[planner] polish``), for the message.

    Returns
    -------
    module
        casadi.

    Raises
    ------
    MissingDependencyError
        CasADi is not installed: ``pip install 'geoauv[optimal]'``.
    """
    return require("casadi", feature, "optimal")


@dataclass(frozen=True)
class DirectPlan:
    """A thruster schedule found by the direct method, flown and judged.

    method : "polished" (from the geometric plan's flight) or "direct" (from the SE(3)
    geodesic).  solution : IPOPT's answer.  schedule : the schedule flown (the
    solution's forces on its intervals, then the hold forces at the goal).  flight : its
    flight on geoauv's simulator.  verdict : judged by the mission's rules.
    effort : ∫u² dt of the flown forces over the motion, N²·s.
    """

    method: str
    solution: DirectSolution
    schedule: MissionSchedule
    flight: Flight
    verdict: Verdict
    effort: float

    @property
    def duration(self) -> float:
        """s, the motion time T."""
        return float(self.solution.duration)

    @property
    def arrives(self) -> bool:
        """Whether its flight meets the mission's rules."""
        return self.verdict.ok

    def to_json(self) -> dict[str, Any]:
        """The plan's figures as JSON-ready values.

        Returns
        -------
        dict
            method, solver (IPOPT's figures), duration, effort, arrives, verdict, and the
            flown final errors.
        """
        f = self.flight
        return {"method": self.method, "solver": self.solution.to_json(),
                "duration": self.duration, "effort": self.effort, "arrives": self.arrives,
                "verdict": self.verdict.to_json(),
                "final_position_error": f.final_position_error,
                "final_attitude_error_deg": f.final_attitude_error_deg,
                "min_depth": f.min_depth}


@dataclass(frozen=True)
class Optimisation:
    """What the polish and the fallback did for one run.

    method : the method that produced the flown plan — "geometric", "polished" (the
    direct method from the geometric plan's flight) or "direct" (from the SE(3)
    geodesic).  mode : the polish objective ("time", "effort" or "off").
    geometric : (motion time s, ∫u² N²·s, arrives) of the geometric plan, None when no
    chain was flown.  polished : the polish from the geometric plan's flight (None when
    not tried).  direct : the same problem from the SE(3) geodesic (the polish's second
    start, and the fallback for "time"; None when not tried).  fallback : the
    minimum-time problem from the geodesic when it was solved on its own (no polish, or
    an "effort" polish whose plans all miss; None otherwise).  kept : the candidate
    flown (None: the geometric plan stands).  moved : how far the kept plan moved the
    geometric motion (None when the geometric plan stands or there was none):
    ``max_position``, ``rms_position`` m and ``max_attitude_deg`` at the same fraction
    of the motion, ``duration`` s and ``effort`` N²·s (kept − geometric).  notes : why
    each candidate was or was not kept, in words.
    """

    method: str
    mode: str
    geometric: tuple[float, float, bool] | None
    polished: DirectPlan | None
    direct: DirectPlan | None
    fallback: DirectPlan | None
    kept: DirectPlan | None
    moved: dict[str, float] | None
    notes: tuple[str, ...]

    @property
    def candidates(self) -> tuple[DirectPlan, ...]:
        """The direct-method plans tried, in order."""
        return tuple(c for c in (self.polished, self.direct, self.fallback) if c is not None)

    @property
    def sentence(self) -> str:
        """Both methods in one line: "geometric 21.3 s, polished 11.8 s, both arrive"."""
        parts: list[tuple[str, float, bool]] = []
        if self.geometric is not None:
            parts.append(("geometric", self.geometric[0], self.geometric[2]))
        for cand in self.candidates:
            label = cand.method
            if cand is self.fallback and self.mode == "effort":
                label += " (minimum time)"
            parts.append((label, cand.duration, cand.arrives))
        if not parts:
            return "no plan"
        text = ", ".join(f"{name} {_seconds(t)}" for name, t, _ in parts)
        arrive = [name for name, _, ok in parts if ok]
        if len(arrive) == len(parts):
            tail = {1: "it arrives", 2: "both arrive"}.get(len(parts), "all arrive")
        elif not arrive:
            tail = {1: "it does not arrive", 2: "neither arrives"}.get(len(parts),
                                                                      "none arrives")
        else:
            tail = " and ".join(arrive) + (" arrives" if len(arrive) == 1 else " arrive")
        return f"{text}, {tail}"

    def to_json(self) -> dict[str, Any]:
        """The optimisation's figures as JSON-ready values.

        Returns
        -------
        dict
            method, mode, sentence, geometric, polished, direct, fallback, kept (which
            of them), moved, notes.
        """
        geo = None if self.geometric is None else {
            "duration": self.geometric[0], "effort": self.geometric[1],
            "arrives": self.geometric[2]}
        names = {id(self.polished): "polished", id(self.direct): "direct",
                 id(self.fallback): "fallback"}
        return {"method": self.method, "mode": self.mode, "sentence": self.sentence,
                "geometric": geo,
                "polished": None if self.polished is None else self.polished.to_json(),
                "direct": None if self.direct is None else self.direct.to_json(),
                "fallback": None if self.fallback is None else self.fallback.to_json(),
                "kept": None if self.kept is None else names[id(self.kept)],
                "moved": self.moved, "notes": list(self.notes)}


def _seconds(t: float) -> str:
    return f"{t:.3g} s" if math.isfinite(t) else "— s"


# ------------------------------------------------------------------------ settings
def direct_options(mission: Mission, objective: str = "time",
                   duration: float | None = None) -> DirectOptions:
    """The direct problem's settings for a mission: the defaults of
    :class:`~geoauv.planning.direct.DirectOptions`, the planner's depth limit, and T's
    upper bound raised to 1.5 × a given duration when that is longer.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    objective : str
        "time" or "effort".
    duration : float, optional
        s: the fixed T of "effort", and the duration the free T of "time" may reach.

    Returns
    -------
    DirectOptions
        The settings.
    """
    base = DirectOptions()
    t_max = base.t_max if duration is None else max(base.t_max, 1.5 * float(duration))
    return replace(base, objective=objective,
                   duration=None if objective != "effort" or duration is None
                   else float(duration),
                   t_max=t_max, min_depth=mission.planner.min_depth)


def _working(mission: Mission) -> list[int]:
    return [int(k) for k in mission.inputs.working_thrusters(mission.vehicle.thruster_matrix)]


# ------------------------------------------------------------------------ warm start
def warm_start(mission: Mission, flight: Flight, duration: float,
               intervals: int) -> DirectGuess:
    """The geometric plan's flight as the direct method's initial guess.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    flight : Flight
        The geometric plan's flight.
    duration : float
        s, the geometric motion time T (the nodes are k T / N).
    intervals : int
        N.

    Returns
    -------
    DirectGuess
        The flown states at the nodes (the recorded sample nearest to each) and the
        flown forces of the working thrusters averaged over each interval.
    """
    sim, sched = flight.simulation, flight.schedule
    working = _working(mission)
    n = int(intervals)
    nodes = np.linspace(0.0, float(duration), n + 1)
    idx = np.clip(np.searchsorted(sim.t, nodes), 0, sim.t.size - 1)
    prev = np.maximum(idx - 1, 0)
    idx = np.where(np.abs(sim.t[prev] - nodes) < np.abs(sim.t[idx] - nodes), prev, idx)
    quats = np.asarray(quaternion_from_rotation(sim.rotations[idx]), dtype=float)
    for k in range(1, n + 1):
        if float(quats[k] @ quats[k - 1]) < 0.0:
            quats[k] = -quats[k]
    states = np.vstack([sim.positions[idx].T, quats.T, sim.twists[idx].T])
    # the flown (clipped) forces, held on their steps, averaged over each interval
    h = float(duration) / n
    fine = (np.arange(n * _AVERAGE) + 0.5) * (h / _AVERAGE)
    step = np.clip(np.searchsorted(sched.t, fine, side="right") - 1, 0, sched.t.size - 1)
    forces = flight.produced[step][:, working].reshape(n, _AVERAGE, len(working)).mean(axis=1)
    return DirectGuess(float(duration), states, np.asarray(forces.T, dtype=float),
                       "the refined geometric chain's flight")


# ------------------------------------------------------------------------ flying
def _hold_forces(mission: Mission, working: list[int]) -> Array:
    """The forces that hold the goal at rest under the mission's potential policy (the
    rest forces a geometric schedule holds after its plan, :mod:`~geoauv.mission.schedule`)."""
    v = mission.vehicle
    assert mission.goal is not None
    params = parameters_of(v)
    comp = -restoring_wrench(params, np.asarray(mission.goal[0], dtype=float))
    policy = mission.controls.potential
    if policy == "in-span":
        comp = comp - comp @ mission.inputs.unattainable_projector(params.metric).T
    elif policy == "off":
        comp = np.zeros(6)
    return np.asarray(allocate(v, comp, working=working).forces[0], dtype=float)


def _schedule(mission: Mission, plan: Plan, solution: DirectSolution,
              rest: Array) -> MissionSchedule:
    """The solution as a :class:`MissionSchedule`: its forces held on its intervals, the
    hold forces from T on; the controls are the wrenches those forces give (all inside
    the input span), the allocation the forces themselves (within the limits)."""
    v = mission.vehicle
    lo, hi = v.thrust_limits
    t_end = float(solution.duration)
    tg = np.append(solution.times, t_end)
    forces = np.vstack([np.clip(solution.forces, lo, hi), rest])
    wrench = forces @ v.thruster_matrix.T
    params = parameters_of(v)
    rots = np.concatenate([solution.rotations[:-1], solution.rotations[-1:]])
    comp = -restoring_wrench(params, rots)
    zeros = np.zeros_like(wrench)
    controls = Controls(tg, wrench, wrench - comp, comp, zeros, zeros,
                        mission.controls.potential, mission.controls.drag)
    working = tuple(_working(mission))
    n_t = tg.size
    alloc = Allocation(tg, wrench, forces, forces, wrench, zeros,
                       np.ones(n_t, dtype=bool), np.zeros(forces.shape, dtype=bool), (),
                       working, tuple(th.name for th in v.thrusters),
                       np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), 1e-6,
                       "direct (IPOPT)")
    return MissionSchedule(tg, forces, t_end + float(mission.simulation.extra_time), plan,
                           controls, alloc, np.asarray(rest, dtype=float), step=None,
                           mode=f"direct ({solution.times.size} intervals)")


def _planned(solution: DirectSolution) -> Any:
    """The solution's nodes sampled at any times (rotations along the geodesic between
    nodes, positions and twists linear; at rest at the last node after T)."""
    nodes = solution.node_times
    rots, pos, tw = solution.rotations, solution.positions, solution.states[7:13].T

    def at(t: Array) -> PlannedMotion:
        tt = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(nodes, tt, side="right") - 1, 0, nodes.size - 2)
        a = np.clip((tt - nodes[k]) / np.maximum(nodes[k + 1] - nodes[k], 1e-300), 0.0, 1.0)
        rel = log_so3(np.einsum("nji,njk->nik", rots[k], rots[k + 1]))
        r = np.einsum("nij,njk->nik", rots[k], exp_so3(a[:, None] * rel))
        p = pos[k] + a[:, None] * (pos[k + 1] - pos[k])
        w = tw[k] + a[:, None] * (tw[k + 1] - tw[k])
        w[tt >= nodes[-1]] = 0.0
        return PlannedMotion(tt, p, r, w)

    return at


def fly_direct(mission: Mission, plan: Plan, solution: DirectSolution, method: str,
               rest: Array | None = None) -> DirectPlan:
    """Fly a direct solution on geoauv's simulator and judge it by the mission's rules.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The geometric plan (the schedule's record of what the run planned; its chain
        does not enter the flight).
    solution : DirectSolution
        IPOPT's answer (converged or not: the flight decides).
    method : str
        "polished" or "direct".
    rest : (n,) array, optional
        The forces held from T on (default: those that hold the goal at rest).

    Returns
    -------
    DirectPlan
        The schedule, its flight and verdict.
    """
    working = _working(mission)
    hold = _hold_forces(mission, working) if rest is None else np.asarray(rest, dtype=float)
    sched = _schedule(mission, plan, solution, hold)
    flight = fly_schedule(mission, plan, sched, planned=_planned(solution))
    verdict = judge(mission, None, flight)
    _, effort = thrust_squared_integral(sched.t, flight.produced, hold=True,
                                        end=float(solution.duration))
    return DirectPlan(method, solution, sched, flight, verdict, float(effort))


# ------------------------------------------------------------------------ polish
def _moved(geo: Flight, duration: float, cand: DirectPlan) -> dict[str, float]:
    """How far the polished motion is from the geometric flight, compared at the same
    fraction s = t / T of each motion."""
    sol = cand.solution
    frac = sol.node_times / sol.duration
    sim = geo.simulation
    t_geo = frac * duration
    idx = np.clip(np.searchsorted(sim.t, t_geo), 0, sim.t.size - 1)
    dpos = np.linalg.norm(sim.positions[idx] - sol.positions, axis=1)
    rel = np.einsum("nji,njk->nik", sim.rotations[idx], sol.rotations)
    datt = np.degrees(np.linalg.norm(log_so3(rel), axis=-1))
    return {"max_position": float(dpos.max()), "rms_position": float(np.sqrt(
        np.mean(dpos**2))), "max_attitude_deg": float(datt.max()),
        "duration": float(sol.duration - duration)}


def polish(mission: Mission, plan: Plan, flight: Flight, mode: str = "time"
           ) -> DirectPlan:
    """Polish a geometric plan: its flight as IPOPT's warm start (module doc), the
    result flown and judged.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The refined geometric plan.
    flight : Flight
        Its flight.
    mode : str
        "time" (minimum motion time) or "effort" (minimum ∫u² dt at the plan's time).

    Returns
    -------
    DirectPlan
        The polished plan, flown and judged (whether it arrives is its verdict's).

    Raises
    ------
    MissingDependencyError
        CasADi is not installed (``geoauv[optimal]``).
    """
    require_optimal("the polish of a geometric plan")
    assert mission.goal is not None
    duration = float(plan.total_time)
    opts = replace(direct_options(mission, mode, duration), warm=True,
                   max_iter=POLISH_ITERATIONS)
    guess = warm_start(mission, flight, duration, opts.intervals)
    sol = solve_direct(mission.vehicle, _working(mission), mission.start, mission.goal,
                       guess=guess, options=opts)
    return fly_direct(mission, plan, sol, "polished", rest=flight.schedule.rest)


def direct_plan(mission: Mission, plan: Plan, objective: str = "time",
                duration: float | None = None) -> DirectPlan:
    """The direct method from the SE(3) geodesic, flown and judged.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The geometric plan (feasible or not: only recorded with the schedule).
    objective : str
        "time" (the fallback, and the second start of a "time" polish) or "effort"
        (the second start of an "effort" polish, at ``duration``).
    duration : float, optional
        s, the fixed time of "effort".

    Returns
    -------
    DirectPlan
        The direct plan, flown and judged.
    """
    require_optimal("the direct method")
    assert mission.goal is not None
    opts = direct_options(mission, objective, duration)
    working = _working(mission)
    guess = geodesic_guess(mission.vehicle, working, mission.start, mission.goal,
                           intervals=opts.intervals,
                           duration=duration if objective == "effort" else None)
    sol = solve_direct(mission.vehicle, working, mission.start, mission.goal, guess=guess,
                       options=opts)
    return fly_direct(mission, plan, sol, "direct")


def _score(cand: DirectPlan, mode: str) -> float:
    return cand.effort if mode == "effort" else cand.duration


def _missed(cand: DirectPlan) -> str:
    return (f"{cand.verdict.summary}; IPOPT {cand.solution.return_status}, "
            f"{cand.solution.iterations} iterations")


def optimise(mission: Mission, plan: Plan, flight: Flight | None,
             verdict: Verdict, *, geodesic: DirectPlan | None = None) -> Optimisation:
    """Polish the geometric plan and, when no geometric plan arrives, fall back on the
    direct method (module doc), as the mission's ``[planner]`` asks.

    The polish solves its problem from two starts — the geometric plan's flight and the
    SE(3) geodesic — and keeps the shortest (cheapest) plan that arrives, if it is
    shorter than the geometric one; every candidate is flown and judged.  For "time"
    the geodesic start is the fallback's own problem, solved once.

    Parameters
    ----------
    mission : Mission
        The loaded mission (``polish`` and ``fallback``).
    plan : Plan
        The geometric plan flown (refined), or the infeasible plan.
    flight : Flight, optional
        Its flight (None when there was nothing to fly).
    verdict : Verdict
        Its verdict.
    geodesic : DirectPlan, optional
        The minimum-time direct plan from the SE(3) geodesic (:func:`direct_plan`) when
        it is already solved — a deterministic problem is not solved twice (the
        benchmark reports it on its own too).

    Returns
    -------
    Optimisation
        Which method's plan is flown, and what each candidate did.
    """
    mode = mission.polish

    def from_geodesic() -> DirectPlan:
        return geodesic if geodesic is not None else direct_plan(mission, plan, "time")

    notes: list[str] = []
    geometric = None
    if flight is not None and plan.feasible:
        _, effort = thrust_squared_integral(flight.schedule.t, flight.produced, hold=True,
                                            end=float(plan.total_time))
        geometric = (float(plan.total_time), float(effort), verdict.ok)
    polished = direct = fallback = None
    if mode != "off" and geometric is not None and flight is not None:
        polished = polish(mission, plan, flight, mode)
        direct = (from_geodesic() if mode == "time"
                  else direct_plan(mission, plan, "effort", geometric[0]))
    arriving = [c for c in (polished, direct) if c.arrives] if polished and direct else []
    if (mission.fallback and not verdict.ok and not arriving
            and (mode != "time" or direct is None)):
        fallback = from_geodesic()
        if fallback.arrives:
            arriving = [fallback]
    kept = min(arriving, key=lambda c: _score(c, mode if c is not fallback else "time"),
               default=None)
    what = "shorter" if mode != "effort" else "cheaper"
    if kept is not None and verdict.ok and geometric is not None and not (
            _score(kept, mode) < (geometric[1] if mode == "effort" else geometric[0])):
        notes.append(f"the direct method arrives ({kept.method} "
                     f"{_seconds(kept.duration)}) but is not {what} than the geometric "
                     "plan: the geometric plan stands")
        kept = None
    for cand in (polished, direct, fallback):
        if cand is None:
            continue
        start = "the geometric plan's flight" if cand is polished else "the SE(3) geodesic"
        if cand is kept:
            notes.append(f"the direct method from {start} ({_objective(mode, cand, fallback)}"
                         f") arrives and is kept")
        elif cand.arrives:
            notes.append(f"the direct method from {start} ({_objective(mode, cand, fallback)}"
                         f") arrives, in {_seconds(cand.duration)}")
        else:
            notes.append(f"the direct method from {start} ({_objective(mode, cand, fallback)}"
                         f") does not arrive ({_missed(cand)})")
    method = "geometric" if kept is None else kept.method
    moved = None
    if kept is not None and flight is not None and geometric is not None:
        moved = _moved(flight, geometric[0], kept)
        moved["effort"] = kept.effort - geometric[1]
    return Optimisation(method, mode, geometric, polished, direct, fallback, kept, moved,
                        tuple(notes))


def _objective(mode: str, cand: DirectPlan | None = None,
               fallback: DirectPlan | None = None) -> str:
    if cand is not None and cand is fallback:
        mode = "time"
    return "minimum time" if mode == "time" else "minimum ∫u² at the geometric time"


def method_verdict(opt: Optimisation, geometric: Verdict) -> Verdict:
    """The run's verdict: the flown plan's, saying which method produced it and how both
    did ("geometric 21.3 s, polished 11.8 s, both arrive").

    Parameters
    ----------
    opt : Optimisation
        What the polish and fallback did.
    geometric : Verdict
        The geometric plan's verdict.

    Returns
    -------
    Verdict
        The kept plan's verdict (or the geometric one's) with the method and the
        comparison in its summary; its rules and status are the flown plan's.
    """
    kept = opt.kept
    if kept is not None:
        if opt.method == "polished":
            label = f"polished plan ({_objective(opt.mode)})"
        else:
            label = (f"direct method from the SE(3) geodesic "
                     f"({_objective(opt.mode, kept, opt.fallback)})")
        text = f"{kept.verdict.summary} — {label}: {opt.sentence}"
        if not geometric.ok:
            text += f" (the geometric plan: {geometric.summary})"
        return replace(kept.verdict, summary=text)
    tried = opt.candidates
    if not tried:
        return geometric
    if geometric.ok:
        return replace(geometric, summary=f"{geometric.summary} — geometric plan: "
                                          f"{opt.sentence}")
    parts = [f"{c.method} {_seconds(c.duration)}: {c.verdict.summary} (IPOPT "
             f"{c.solution.return_status}, {c.solution.iterations} iterations)"
             for c in tried]
    return replace(geometric, summary=f"{geometric.summary} — the direct method did not "
                                      "arrive either: " + "; ".join(parts))


def with_direct_options(mission: Mission, polish: str | None = None,
                        fallback: bool | None = None, *, where: str = "--polish") -> Mission:
    """The mission with its ``[planner]`` polish and fallback replaced (the CLI's
    ``--polish`` / ``--fallback``), checked as the mission file's keys are.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    polish : str, optional
        "time", "effort" or "off" (None: the mission's).
    fallback : bool, optional
        None: the mission file's ``fallback`` if it gives one, else on exactly when the
        polish is.
    where : str
        Names the option in error messages.

    Returns
    -------
    Mission
        The mission with the options replaced.

    Raises
    ------
    MissionError
        An unknown polish mode, or a polish or fallback for a mission of explicit
        segments.
    """
    from ..errors import MissionError

    mode = mission.polish if polish is None else polish
    if mode not in POLISH_MODES:
        raise MissionError(f"{where}: expected 'time', 'effort' or 'off', found {mode!r}")
    if fallback is None:
        given = (mission.raw.get("planner") or {}).get("fallback")
        fallback = bool(given) if isinstance(given, bool) else mode != "off"
    if (mode != "off" or fallback) and (mission.segments or mission.goal is None):
        raise MissionError(f"{where}: expected a planner mission ([goal], no [[segments]]), "
                           f"found {'explicit segments' if mission.segments else 'no goal'}")
    return replace(mission, polish=mode, fallback=bool(fallback))
