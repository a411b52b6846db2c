"""Arrival by construction: refine a kinematic chain against its flown execution.

A chain of decoupling motions ends exactly at the goal in the planner's model.  Flown
— controls allocated to the working thrusters, discretised into steps, driving the full
nonlinear model — it does not: the part of the potential wrench the inputs cannot give
(ODIN's 0.65 N of surge at 30° pitch, seed Eq. 5.46) pushes it off, the steps are not
the continuous control, and after the plan the vehicle drifts on for ``extra_time``.

The refinement is a shooting method on the chain's own coefficients p (the segments'
displacements; each segment keeps its decoupling family, so every motion stays a
trajectory of the under-actuated vehicle).  Write the flown end as the kinematic end
times a drift, g_sim(p) = g_kin(p) · Δ(p).  Solving g_kin(p′) = goal · Δ(p)⁻¹, i.e.

    target′ = goal · g_sim(p)⁻¹ · g_kin(p),

with the planner's Levenberg–Marquardt from p (warm start, the same path limits) and
flying again is a Newton iteration with the kinematic Jacobian standing in for the
flown one.  Since the drift itself changes with the chain, the iteration works on the
target offset τ (target = goal · exp τ), in units of the refinement tolerance (W), and
takes Gauss–Newton steps on ‖W miss‖.  ∂miss/∂τ starts as the identity (the
fixed-point step above) and learns from every flight by Broyden updates; when that
iteration stalls (a worse step halved twice), it is measured by finite differences (six
flights, ``PROBE`` tolerances each, from chains that re-solve to within 1 % of the
tolerance) and the step taken again.  Steps then stay inside a trust region
(Levenberg–Marquardt damping) that halves on a worse flight and grows on a better one.
The iteration stops when the flown end is within the refinement tolerance, when the
region has shrunk below 0.05 tolerances, or after ``max_iterations`` flights — a bound
on work, never on time — and keeps the best chain flown.  The durations follow the
displacements by the plan's own timing rule (:func:`geoauv.planning.api.time_chain`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..dynamics.equations import parameters_of
from ..geometry.pose import Pose
from ..geometry.se3 import compose, inverse
from ..geometry.se3 import exp as se3_exp
from ..geometry.se3 import log as se3_log
from ..planning.api import Plan, time_chain
from ..planning.api import plan as plan_from
from ..planning.assessment import assess_path
from ..planning.motion import Segment, Trajectory
from ..planning.planner import (
    Chain,
    PathLimits,
    PlanOptions,
    end_map_rank,
    ray_family,
    solve_chain,
)
from ..planning.scaling import scaling_for
from .flight import Flight, fly
from .spec import Mission

__all__ = ["RefineReport", "max_flights", "refine_plan"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RefineReport:
    """What the refinement did.

    iterations : flights made.  converged : the flown end met the refinement tolerance
    (``status`` "success", else "not_converged"; ``ok`` the same as ``converged``).
    history : ((final position error m, final attitude error degrees), …) per flight.
    kinematic_end : x, y, z (m), roll, pitch, yaw (degrees) where the refined chain
    ends in the planner's model (off the goal by the drift it absorbs).
    simulated_end : the same for the best flight.  reason : why it stopped.
    """

    iterations: int
    converged: bool
    history: tuple[tuple[float, float], ...]
    kinematic_end: list[float]
    simulated_end: list[float]
    reason: str

    @property
    def status(self) -> str:
        """"success" when the refinement met its tolerance, else "not_converged"."""
        return "success" if self.converged else "not_converged"

    @property
    def ok(self) -> bool:
        """Whether the refinement met its tolerance (:attr:`converged`)."""
        return self.converged

    def to_json(self) -> dict[str, object]:
        """The report as JSON-ready values.

        Returns
        -------
        dict
            status, iterations, converged (alias of ``status == "success"``), history,
            kinematic_end, simulated_end, reason.
        """
        return {"status": self.status, "iterations": self.iterations,
                "converged": self.converged,
                "history": [{"final_position_error": a, "final_attitude_error_deg": b}
                            for a, b in self.history],
                "kinematic_end": self.kinematic_end, "simulated_end": self.simulated_end,
                "reason": self.reason}


def _score(flight: Flight, mission: Mission) -> float:
    """Flown miss in units of the refinement tolerance (the larger of the two)."""
    ref = mission.refine
    return max(flight.final_position_error / ref.position,
               flight.final_attitude_error_deg / ref.attitude_deg)


def _tolerance_units(errors: tuple[float, float], mission: Mission) -> float:
    """A (position m, attitude degrees) miss in units of the refinement tolerance."""
    ref = mission.refine
    return max(errors[0] / ref.position, errors[1] / ref.attitude_deg)


#: a chain's refinement stops when its best miss has not fallen by 1/STALL_GAIN over the
#: last STALL_WINDOW flights (the budget then goes to other chains)
STALL_WINDOW = 12
STALL_GAIN = 0.7


def _segment_trajectory(plan: Plan, chain: Chain) -> Trajectory:
    """Explicit segments with new displacements, each keeping its scaling and duration."""
    assert plan.trajectory is not None
    segs: list[Segment] = []
    t0 = 0.0
    for seg, xi in zip(plan.trajectory.segments, chain.twists(), strict=True):
        disp = float(np.linalg.norm(xi))
        field = xi / disp if disp > 1e-12 else seg.field
        sc = scaling_for(seg.scaling.kind, disp, seg.duration)
        segs.append(Segment(field, disp, sc, t0, seg.component))
        t0 += sc.duration
    return Trajectory(plan.trajectory.start_rotation, plan.trajectory.start_position,
                      tuple(segs))


def _retimed(mission: Mission, plan: Plan, chain: Chain) -> Trajectory:
    if plan.options is None:
        return _segment_trajectory(plan, chain)
    traj, _ = time_chain(mission.vehicle, mission.inputs, plan.start, chain, plan.options)
    return traj


def _with(plan: Plan, chain: Chain, traj: Trajectory) -> Plan:
    end = traj.end_pose()
    err = float(np.linalg.norm(se3_log(*compose(*inverse(*plan.goal), *end))))
    return replace(plan, trajectory=traj, chain=chain, total_time=traj.duration,
                   final_pose_error=err, alternatives=(), alternative_chains=())


def _retarget(plan: Plan, chain: Chain, target: tuple[Array, Array], limits: PathLimits | None,
              options: PlanOptions) -> tuple[Chain, float]:
    """The chain re-solved to end at ``target``, warm-started from ``chain`` (the
    planner's Levenberg–Marquardt with the same path limits), and how far from the target
    it ends (‖log‖, m and rad)."""
    p, err = solve_chain(list(chain.families), plan.start, target, chain.p, tol=options.tol,
                         max_iter=options.max_iterations, limits=limits)
    return Chain(chain.families, p), float(err)


def _trust_step(jac: Array, residual: Array, radius: float) -> Array:
    """The Levenberg–Marquardt step −(JᵀJ + λI)⁻¹ Jᵀr with the smallest λ ≥ 0 (from a
    geometric ladder) whose length is within ``radius`` (Moré's trust-region rule: near-
    singular directions of the flown map get no more than the region allows)."""
    jtj, jtr = jac.T @ jac, jac.T @ residual
    step = -np.linalg.lstsq(jtj, jtr, rcond=1e-12)[0]
    lam = 1e-6 * max(float(np.trace(jtj)) / jtj.shape[0], 1e-300)
    while float(np.linalg.norm(step)) > radius and lam < 1e12 * float(np.trace(jtj) + 1.0):
        step = -np.linalg.solve(jtj + lam * np.eye(jtj.shape[0]), jtr)
        lam *= 4.0
    return np.asarray(step, dtype=float)


def max_flights(mission: Mission, candidates: int = 3) -> int:
    """The most flights :func:`refine_plan` makes (a bound by work, known before it
    starts): every chain it refines draws on one budget of :data:`FLIGHT_BUDGET` ×
    ``refine.max_iterations`` flights.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    candidates : int
        As for :func:`refine_plan` (the budget does not depend on it).

    Returns
    -------
    int
        The bound.
    """
    return FLIGHT_BUDGET * mission.refine.max_iterations


def refine_plan(mission: Mission, plan: Plan, *,
                progress: Callable[[str], None] | None = None, candidates: int = 3
                ) -> tuple[Plan, Flight, RefineReport]:
    """Refine ``plan`` until its flown execution ends at the goal (module doc).

    When its best chain does not get there, other chains are refined in turn, while none
    has arrived: chains whose end moves in all six directions (``full_rank``: the
    planner's chains can often absorb a drift only in three or four, and a drift outside
    those is beyond any re-aiming), the plan's alternative chains (at most
    ``candidates`` of the plan's chains in all), a dived version when a flight surfaced
    (at most ``DIVES``, :func:`dive_first`) and each of those chains flown faster
    (:func:`faster`).  Every chain stops when its flown miss stops decreasing, and all of
    them share one budget of ``FLIGHT_BUDGET`` × ``[refine] max_iterations`` flights (a
    bound on work, never on time); the chain that flies closest is kept.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    progress : Callable, optional
        Called with one line of text per stage.
    candidates : int
        The plan's chains refined at most (full-rank, dived and faster versions come on
        top).

    Returns
    -------
    tuple
        (refined plan, its flight, :class:`RefineReport`).
    """
    say = progress or (lambda text: None)

    def rank(result: tuple[Plan, Flight, RefineReport]) -> tuple[bool, float]:
        """Below the surface first (unless the mission may surface), then the miss."""
        surfaced = result[1].surfaced() and not mission.tolerance.allow_surface
        return surfaced, _score(result[1], mission)

    params = parameters_of(mission.vehicle)
    rise = [0.0]                      # m: the most any flight rose above the surface
    left = [FLIGHT_BUDGET * mission.refine.max_iterations]   # flights, every chain's

    def refine(p: Plan) -> tuple[Plan, Flight, RefineReport]:
        result, flights_rise = _refine_one(mission, p, progress=progress,
                                           flights=min(mission.refine.max_iterations,
                                                       max(0, left[0] - 1)))
        left[0] -= result[2].iterations
        rise[0] = max(rise[0], flights_rise)
        return result

    def done() -> bool:
        """The best flight arrived — within the refinement tolerance, or well inside the
        mission's own (half of it) — or the flight budget is spent."""
        tol = mission.tolerance
        inside = (best[1].final_position_error <= 0.5 * tol.position
                  and best[1].final_attitude_error_deg <= 0.5 * tol.attitude_deg)
        return ((best[2].converged or inside) and not rank(best)[0]) or left[0] <= 1

    best = refine(plan)
    tried = 1
    pool = [plan]                     # the chains refined, for the faster attempts

    def consider(p: Plan | None, text: str) -> None:
        nonlocal best, tried
        if p is None or done():
            return
        say(text)
        other = refine(p)
        tried += 1
        if rank(other) < rank(best):
            best = other

    def sped_up(p: Plan) -> None:
        # the dropped wrench acts for as long as the vehicle is tilted: on a free body its
        # drift grows with the square of that time, and a long chain drifts too far for
        # the refinement (a BlueROV2 without T2 and T4 pitched 57°: 68° off after 34 s;
        # without T1 and T2, rolled 60° to sway: 154° of yaw after 31 s, 0.04 m at 3×).
        # Fly the chain faster — the same motions, shorter durations, still lengthened
        # wherever a thruster would exceed its limits — and refine again.
        # the timings in order of the drift they predict (a faster chain drifts less, but
        # the thrust limits may lengthen it again): the likeliest to refine first
        timed = [(assess_path(params, q.trajectory, mission.inputs).predicted_drift, k, q)
                 for k, q in enumerate(faster(mission, p, factor) for factor in FASTER)
                 if q is not None and q.trajectory is not None]
        for _, _, sped in sorted(timed, key=lambda x: x[:2]):
            consider(sped, f"flying a chain faster ({p.total_time:.3g} s → "
                           f"{sped.total_time:.3g} s)")

    sped_up(plan)
    if not done() and plan.chain is not None and plan.options is not None and \
            end_map_rank(plan.chain, plan.start, plan.goal) < 6:
        # the chain's end moves in fewer than six directions: a drift outside them is
        # beyond any re-aiming of it
        say("planning chains whose end moves in all six directions")
        wide = plan_from(mission.vehicle, plan.start, plan.goal, mission.inputs,
                         options=replace(plan.options, full_rank=True, n_solutions=2),
                         decoupling=plan.decoupling)
        for chain, traj in zip((wide.chain, *wide.alternative_chains),
                               (wide.trajectory, *wide.alternatives), strict=False):
            if done() or chain is None or traj is None:
                break
            alt = replace(wide, chain=chain, trajectory=traj, total_time=traj.duration,
                          alternatives=(), alternative_chains=())
            pool.append(alt)
            consider(alt, f"refining a six-direction chain ({len(chain.families)} motions)")
            sped_up(alt)
    for chain, traj in zip(plan.alternative_chains, plan.alternatives, strict=False):
        if done() or tried >= candidates + len(pool):
            break
        alt = replace(plan, chain=chain, trajectory=traj, total_time=traj.duration,
                      alternatives=(), alternative_chains=())
        pool.append(alt)
        consider(alt, f"refining alternative chain {len(pool)}")
    depth = 0.0
    for _ in range(DIVES):
        if left[0] <= 1 or not ((rank(best)[0] or not best[2].converged) and rise[0] > 0
                                and not mission.tolerance.allow_surface):
            break
        # a flown path rose above the surface (the potential wrench the inputs cannot
        # give lifts a buoyant vehicle while it is tilted; a refinement that steers clear
        # of the surface may stall short of the goal): dive first by that much, then fly
        # the chain re-solved from the deeper start; a dived chain that still surfaces
        # dives deeper by its own rise
        depth += rise[0] + DIVE_MARGIN
        dived = dive_first(mission, plan, depth)
        if dived is None:
            break
        consider(dived, f"a flown path surfaces: diving {depth:.3g} m first")
        # the next dive goes deeper by what the best flight of this one still rose
        rise[0] = max(0.0, -best[1].min_depth)
    refined, flight, report = best
    spent = FLIGHT_BUDGET * mission.refine.max_iterations - left[0]
    if tried > 1:
        report = replace(report, reason=f"{report.reason} ({tried} candidate chains refined, "
                                        f"{spent} flights in all)")
    if not report.converged and left[0] <= 1:
        report = replace(report, reason=f"{report.reason}; the refinement used its whole "
                                        f"budget of {spent} flights")
    return refined, flight, report


#: every chain of one refinement shares this many times ``[refine] max_iterations`` flights
FLIGHT_BUDGET = 2


#: how much faster than the plan's speed limits a chain that does not refine is flown, in
#: turn (each still lengthened wherever a thruster would exceed its limits)
FASTER = (5.0 / 3.0, 3.0, 5.0)


def faster(mission: Mission, plan: Plan, factor: float) -> Plan | None:
    """``plan``'s chain timed with speed limits ``factor`` times the plan's (still
    lengthened wherever a thruster would exceed its limits, :func:`time_chain`).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    factor : float
        > 1.

    Returns
    -------
    Plan or None
        None when the plan has no chain or options, or is not made shorter.
    """
    if plan.chain is None or plan.options is None:
        return None
    opts = plan.options
    quick = replace(opts, max_speed=factor * opts.max_speed,
                    max_angular_speed=factor * opts.max_angular_speed)
    traj, _ = time_chain(mission.vehicle, mission.inputs, plan.start, plan.chain, quick)
    if not traj.duration < plan.total_time - 1e-9:
        return None
    return _with(replace(plan, options=quick,
                         notes=(*plan.notes, f"flown with speed limits {factor:.3g}× the "
                                "plan's so that the dropped wrench has less time to push it "
                                "off")), plan.chain, traj)


#: m: how much deeper than the observed rise a dive-first chain goes
DIVE_MARGIN = 0.3
#: finite-difference steps of the measured Jacobian, in refinement tolerances
PROBE = 1.0
#: dive-first attempts at most, each deeper by the rise the previous one still showed
DIVES = 2


def dive_first(mission: Mission, plan: Plan, depth: float) -> Plan | None:
    """The plan with a first motion straight down by at least ``depth`` m and its chain
    re-solved from there to the goal.

    The dive is a segment of the chain like the others (a one-sided ray, displacement
    ≥ depth), so the refinement may lengthen it.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    depth : float
        m.

    Returns
    -------
    Plan or None
        None when the vehicle cannot dive along a decoupling field from its start
        attitude or the chain does not re-solve.
    """
    if plan.chain is None or plan.options is None or not depth > 0:
        return None
    r0, b0 = (np.asarray(x, dtype=float) for x in plan.start)
    down = np.concatenate([r0.T @ np.array([0.0, 0.0, 1.0]), np.zeros(3)])
    if not plan.decoupling.is_decoupling(down, tol=1e-7):
        return None
    dive = ray_family("dive (heave down)", down, depth)
    options = plan.options
    params = parameters_of(mission.vehicle)
    deeper = compose(r0, b0, *se3_exp(depth * down))
    limits = PathLimits.for_plan(params, options, plan.start, plan.goal)
    p, err = solve_chain(list(plan.chain.families), deeper, plan.goal, plan.chain.p,
                         tol=options.tol, max_iter=options.max_iterations, limits=limits)
    families, coeffs = plan.chain.families, p
    if not err < options.tol:
        # the chain does not bend that far: plan afresh from the deeper start
        # one chain is enough here: the alternatives were refined already
        again = plan_from(mission.vehicle, deeper, plan.goal, mission.inputs,
                          options=replace(options, n_solutions=1), decoupling=plan.decoupling)
        if again.chain is None or not again.feasible:
            return None
        families, coeffs = again.chain.families, again.chain.p
    chain = Chain((dive, *families), np.concatenate([[depth], coeffs]))
    traj, _ = time_chain(mission.vehicle, mission.inputs, plan.start, chain, options)
    return replace(plan, chain=chain, trajectory=traj, total_time=traj.duration,
                   alternatives=(), alternative_chains=(),
                   notes=(*plan.notes, f"dives {depth:.3g} m first so that the flown path "
                          "stays below the surface"))


def _refine_one(mission: Mission, plan: Plan, *,
                progress: Callable[[str], None] | None = None, flights: int | None = None
                ) -> tuple[tuple[Plan, Flight, RefineReport], float]:
    """Refine ``plan`` until its flown execution ends at the goal (module doc), with at
    most ``flights`` refinement flights after the first (default ``max_iterations``).

    Returns the refined plan (its chain, trajectory and assessment), its open-loop
    flight at the mission's integrator step and what the refinement did, and how far
    any of its flights rose above the surface (m, 0 if none).  A plan without a chain is
    flown once and returned as it is.
    """
    say = progress or (lambda text: None)
    ref = mission.refine
    if plan.chain is None or plan.trajectory is None or not plan.segments:
        flight = fly(mission, plan)
        end = Pose(*flight.end).to_values()
        return (plan, flight, RefineReport(1, False, ((flight.final_position_error,
                                                       flight.final_attitude_error_deg),),
                                           end, end, "the plan has no chain to refine")), \
            max(0.0, -flight.min_depth)
    options = plan.options or PlanOptions()
    params = parameters_of(mission.vehicle)
    limits = PathLimits.for_plan(params, options, plan.start, plan.goal) \
        if plan.options is not None else None
    goal = (np.asarray(plan.goal[0], dtype=float), np.asarray(plan.goal[1], dtype=float))
    goal_inv = inverse(*goal)

    def miss(f: Flight) -> Array:
        """log(goal⁻¹ · flown end), body twist (m, rad)."""
        return np.asarray(se3_log(*compose(*goal_inv, *f.end)), dtype=float)

    # the miss in units of the refinement tolerance: Gauss–Newton on ‖W e‖
    weight = np.concatenate([np.full(3, 1.0 / ref.position),
                             np.full(3, 1.0 / np.radians(ref.attitude_deg))])
    limit = ref.max_iterations if flights is None else flights
    budget = limit + 1                # flights in all, the first one included

    work = [0]                        # flights made, bounded by budget
    # a re-solved chain that ends this far from its target (1 % of the tolerance) is a
    # function of the target alone: only such chains measure the Jacobian
    accept = 0.01 * min(ref.position, float(np.radians(ref.attitude_deg)))

    def attempt(tau: Array, strict: bool) -> tuple[Plan, Chain, Flight, Array, bool] | None:
        """The chain re-solved for target goal · exp τ, re-timed and flown; with
        ``strict``, None (and no flight) when it does not get within ``accept``."""
        new_chain, err = _retarget(current, chain, compose(*goal, *se3_exp(tau)), limits,
                                   options)
        if strict and err > accept:
            return None
        work[0] += 1
        candidate = _with(plan, new_chain, _retimed(mission, plan, new_chain))
        cand_flight = fly(mission, candidate)
        rise[0] = max(rise[0], -cand_flight.min_depth)
        history.append((cand_flight.final_position_error,
                        cand_flight.final_attitude_error_deg))
        return candidate, new_chain, cand_flight, miss(cand_flight), err <= accept

    chain = plan.chain
    current = plan
    flight = fly(mission, current)
    history = [(flight.final_position_error, flight.final_attitude_error_deg)]
    rise = [max(0.0, -flight.min_depth)]
    tau = np.zeros(6)                 # target = goal · exp(τ)
    e = miss(flight)
    best = (_score(flight, mission), current, flight)
    jac = np.eye(6)                   # ∂(miss)/∂τ: the fixed-point guess, then learnt
    fresh = False                     # jac was measured at τ
    exact = True                      # the current chain ends at its target
    radius = 2.0 * max(1.0, float(np.linalg.norm(weight * e)))   # trust region, ‖W δτ‖
    failures = 0                      # worse flights since the last better one
    share = 1.0                       # of the learnt step, before any is measured
    measured = False                  # Gauss–Newton with measured Jacobians from now on
    reason = "the flown end met the refinement tolerance"
    while best[0] > 1.0:
        if work[0] + 1 >= budget:
            reason = f"stopped after {limit} refinement flights"
            break
        say(f"refinement {len(history)}: flown end {flight.final_position_error:.3g} m, "
            f"{flight.final_attitude_error_deg:.3g}° from the goal")
        if measured:
            # in tolerance units on both sides: W J W⁻¹ (W δτ) ≈ −W e
            step = _trust_step(weight[:, None] * jac / weight[None, :], weight * e,
                               radius) / weight
        else:
            step = -share * np.linalg.lstsq(jac, e, rcond=1e-12)[0]
        tried = attempt(tau + step, strict=False)
        assert tried is not None
        candidate, new_chain, cand_flight, e_try, hit = tried
        # Broyden: the flights teach the Jacobian along the step taken
        jac = jac + np.outer(e_try - e - jac @ step, step) / float(step @ step)
        if np.linalg.norm(weight * e_try) < np.linalg.norm(weight * e):
            current, flight, chain, tau, e = candidate, cand_flight, new_chain, tau + step, e_try
            score = _score(cand_flight, mission)
            if score < best[0]:
                best = (score, candidate, cand_flight)
            fresh, exact, failures, share = False, hit, 0, 1.0
            radius = max(radius, 2.0 * float(np.linalg.norm(weight * step)))
            continue
        failures += 1
        if not measured:
            # first the learnt (fixed-point) iteration, a worse step halved at most twice
            share *= 0.5
            if share >= 0.2:
                continue
            measured, failures = True, 2
            radius = float(np.linalg.norm(weight * step))
        if failures >= 2 and not fresh and exact and work[0] + 7 < budget:
            # the learnt Jacobian misled: measure it at τ (one flight per direction,
            # PROBE tolerances each; a direction whose chain does not re-solve keeps
            # its learnt column) and take the Gauss–Newton step again
            h = PROBE / weight
            for k in range(6):
                d = np.zeros(6)
                d[k] = h[k]
                probe = attempt(tau + d, strict=True)
                if probe is not None:
                    jac[:, k] = (probe[3] - e) / h[k]
            fresh, failures = True, 0
            continue
        radius = 0.5 * float(np.linalg.norm(weight * step))
        if radius < 0.05:
            reason = "the flown miss stopped decreasing"
            break
        if len(history) > STALL_WINDOW and best[0] > STALL_GAIN * min(
                _tolerance_units(h, mission) for h in history[:-STALL_WINDOW]):
            reason = (f"the flown miss fell by less than a factor {1 / STALL_GAIN:g} over the "
                      f"last {STALL_WINDOW} flights")
            break
    iterations = work[0] + 1
    _, refined, flight = best
    assert refined.trajectory is not None
    refined = replace(refined, assessment=assess_path(params, refined.trajectory,
                                                      mission.inputs),
                      notes=(*plan.notes, f"refined against the flown execution in "
                             f"{iterations - 1} step(s): the flown end is "
                             f"{flight.final_position_error:.3g} m and "
                             f"{flight.final_attitude_error_deg:.3g}° from the goal"))
    assert refined.trajectory is not None
    report = RefineReport(iterations, best[0] <= 1.0, tuple(history),
                          Pose(*refined.trajectory.end_pose()).to_values(),
                          Pose(*flight.end).to_values(), reason)
    return (refined, flight, report), rise[0]
