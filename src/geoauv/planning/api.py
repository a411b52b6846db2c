"""``geoauv.plan``: from a start, a goal and an input set to a chain of kinematic
motions with its dynamic controls (seed §4.4, §5.5)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._display import fmt
from .._validate import as_array, numbers_from_text
from ..actuation.min_effort import min_effort_scaling
from ..actuation.path_dynamics import KinematicPath
from ..actuation.zonotope import Zonotope
from ..analysis.controllable import ControllabilityReport, controllability
from ..analysis.decoupling import DecouplingResult, decoupling_fields
from ..analysis.inputs import InputSet, input_set
from ..dynamics.equations import parameters_of
from ..errors import InputError
from ..geometry.pose import Pose
from ..vehicle.model import Vehicle
from .assessment import PathAssessment, assess_path
from .controls import Controls, dynamic_controls
from .limits import fit_durations, time_optimal_trajectory
from .motion import Segment, Trajectory
from .planner import (
    Chain,
    DriftModel,
    Feasibility,
    PathLimits,
    PlanOptions,
    PlanResult,
    build_trajectory,
    ray_family,
    search_chains,
)
from .scaling import TimeScaling, scaling_for

__all__ = ["Plan", "plan", "plan_segments", "time_chain", "analysis_of", "segments_chain"]

Array = NDArray[np.float64]


def _given_values(value: Any, pose: Pose) -> list[float]:
    """The numbers a pose was given as (six or seven), or the six values of a Pose /
    (R, b) tuple (x, y, z in m, roll, pitch, yaw in degrees)."""
    if isinstance(value, tuple | Pose):
        return pose.to_values()
    if isinstance(value, str):
        return numbers_from_text(value, 6, "goal", bounded=True)
    return [float(x) for x in np.asarray(value, dtype=float)]


@dataclass(frozen=True)
class Plan(Feasibility):
    """A planned motion.

    feasible / reason : whether a chain reaches the goal, and why not; ``status`` is
    "success" or "infeasible" and ``ok`` the same as ``feasible`` (docs/conventions.md).
    vehicle : the model planned with.  inputs : the input set.
    start, goal : (R, b) poses.  goal_values : the goal as given (x, y, z, roll, pitch,
    yaw in m and degrees).  trajectory : the chain (None when infeasible).
    alternatives : other chains found, best first.  total_time : s.
    final_pose_error : ‖log(goal⁻¹ · reached)‖ in the planner's model (m and rad in one
        number: for people, :attr:`end_errors` gives the two parts in m and degrees).
    decoupling : the decoupling analysis used; controllability : its verdicts.
    search : statistics of the search (PlanResult) or None for explicit segments.
    chain : the best chain in parametrised form (re-solvable from a warm start; for
        explicit segments, one ray per segment with its displacement as parameter).
    assessment : what the chain leaves out of the dynamics (stability, the potential
        wrench outside the inputs, depth), see :mod:`geoauv.planning.assessment`.
    options : the planner options used (None for explicit segments).
    alternative_chains : the chains of ``alternatives``, same order.
    """

    feasible: bool
    reason: str
    vehicle: Vehicle
    inputs: InputSet
    start: tuple[Array, Array]
    goal: tuple[Array, Array]
    goal_values: list[float]
    trajectory: Trajectory | None
    alternatives: tuple[Trajectory, ...]
    total_time: float
    final_pose_error: float
    decoupling: DecouplingResult
    controllability: ControllabilityReport
    search: PlanResult | None = None
    notes: tuple[str, ...] = ()
    chain: Chain | None = None
    assessment: PathAssessment | None = None
    options: PlanOptions | None = None
    alternative_chains: tuple[Chain, ...] = ()

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The segments of the best chain (empty when infeasible)."""
        return self.trajectory.segments if self.trajectory is not None else ()

    @property
    def end_errors(self) -> tuple[float, float] | None:
        """Where the chain ends against the goal in the planner's model: the position
        error (m) and the attitude error (degrees, the rotation angle), each in its own
        unit (``final_pose_error`` mixes them); None without a chain."""
        if self.trajectory is None:
            return None
        goal, end = Pose(*self.goal), Pose(*self.trajectory.end_pose())
        return goal.position_error(end), goal.attitude_error_deg(end)

    def controls(self, *, sample_dt: float = 0.05, potential: str = "full",
                 drag: str = "mean", on_unattainable: str = "report",
                 t: Any = None) -> Controls:
        """Dynamic controls of the best chain (see :func:`dynamic_controls`).

        Parameters
        ----------
        sample_dt : float
            Sampling step, s, when ``t`` is not given.
        potential : str
            One of :data:`POTENTIAL_POLICIES`.
        drag : str
            "mean" or "instantaneous".
        on_unattainable : str
            "report" or "fail".
        t : (n,) array, optional
            Sample times, s.

        Returns
        -------
        Controls
            The sampled control wrenches.

        Raises
        ------
        InputError
            The plan is infeasible (it has no chain).
        """
        if self.trajectory is None:
            raise InputError("plan: expected a feasible plan, found an infeasible one")
        return dynamic_controls(self.vehicle, self.trajectory, self.inputs, t=t,
                                sample_dt=sample_dt, potential=potential, drag=drag,
                                on_unattainable=on_unattainable)

    def to_json(self, *, sample_dt: float = 0.1, potential: str = "full",
                drag: str = "mean") -> dict[str, Any]:
        """The plan as JSON-ready values (what ``geoauv plan --json`` prints).

        Parameters
        ----------
        sample_dt : float
            Sampling step of the controls, s.
        potential : str
            Potential policy of the controls.
        drag : str
            Drag mode of the controls.

        Returns
        -------
        dict
            status, feasible (alias of ``status == "success"``), vehicle, inputs, start,
            goal, segments, total_time, final_pose_error (the SE(3) log norm, m and rad)
            with its parts final_position_error (m) and final_attitude_error_deg,
            alternatives, controllability, and
            when present reason, notes, search, assessment, controls and unattainable.
        """
        out: dict[str, Any] = {
            "status": self.status,
            "feasible": self.feasible,
            "vehicle": self.vehicle.name,
            "inputs": self.inputs.label,
            "start": Pose(*self.start).to_values(),
            "goal": [float(x) for x in self.goal_values],
            "segments": [s.to_json() for s in self.segments],
            "total_time": float(self.total_time),
            "final_pose_error": float(self.final_pose_error),
            "final_position_error": None if self.end_errors is None else self.end_errors[0],
            "final_attitude_error_deg": None if self.end_errors is None
            else self.end_errors[1],
            "alternatives": [{"total_time": float(a.duration),
                              "segments": [s.to_json() for s in a.segments]}
                             for a in self.alternatives],
            "controllability": self.controllability.to_json(),
        }
        if not self.feasible:
            out["reason"] = self.reason
        if self.notes:
            out["notes"] = list(self.notes)
        if self.search is not None:
            # work done, not wall time: a plan's JSON is the same on any machine
            out["search"] = {"sequences_tried": self.search.sequences_tried,
                             "cut_by_time": self.search.cut_by_time}
        if self.assessment is not None:
            out["assessment"] = self.assessment.to_json()
        if self.feasible and self.trajectory is not None and self.trajectory.segments:
            c = self.controls(sample_dt=sample_dt, potential=potential, drag=drag)
            out["controls"] = c.to_json()
            out["unattainable"] = c.unattainable_summary()
        else:
            out["controls"] = {"t": [], "wrench": []}
        return out


#: decoupling analyses and controllability verdicts by content of the model and inputs:
#: missions on the same vehicle and input set share one analysis (the demo plans five)
_ANALYSES: dict[bytes, tuple[DecouplingResult, ControllabilityReport]] = {}
_MAX_ANALYSES = 32


def _analysis_key(vehicle: Vehicle, inputs: InputSet) -> bytes:
    parts = [np.asarray(vehicle.metric, dtype=float),
             np.asarray(vehicle.quadratic_damping.at_zero_speed(), dtype=float),
             np.asarray(vehicle.linear_damping, dtype=float),
             np.asarray(inputs.basis, dtype=float)]
    return b"|".join(np.ascontiguousarray(a).tobytes() for a in parts) + inputs.label.encode()


def analysis_of(vehicle: Vehicle, inputs: InputSet,
                decoupling: DecouplingResult | None = None
                ) -> tuple[DecouplingResult, ControllabilityReport]:
    """The decoupling analysis and controllability verdicts of an input set, computed once
    per model and input set (keyed by their numbers, not by object identity).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    inputs : InputSet
        The input set.
    decoupling : DecouplingResult, optional
        A precomputed analysis (used, and remembered, as it is).

    Returns
    -------
    tuple
        (DecouplingResult, ControllabilityReport).
    """
    key = _analysis_key(vehicle, inputs)
    hit = _ANALYSES.get(key)
    if hit is not None and (decoupling is None or hit[0] is decoupling):
        return hit
    dec = decoupling or decoupling_fields(vehicle, inputs)
    ctrl = controllability(vehicle.metric, inputs, dec.spans())
    if len(_ANALYSES) >= _MAX_ANALYSES:
        _ANALYSES.pop(next(iter(_ANALYSES)))
    _ANALYSES[key] = (dec, ctrl)
    return dec, ctrl


def _inputs(vehicle: Vehicle, inputs: Any, axes: Any, thrusters: Any, failed: Any) -> InputSet:
    if isinstance(inputs, InputSet):
        return inputs
    if inputs is not None:
        return input_set(vehicle, axes=list(inputs))
    if axes is None and thrusters is None and failed is None:
        return input_set(vehicle, thrusters=list(range(1, vehicle.n_thrusters + 1)))
    return input_set(vehicle, axes=axes, thrusters=thrusters, failed=failed)


def time_chain(vehicle: Vehicle, inputs: InputSet, start: tuple[Array, Array], chain: Chain,
               options: PlanOptions) -> tuple[Trajectory, tuple[str, ...]]:
    """Time a chain the way :func:`plan` does: polynomial durations from the speed limits,
    lengthened until the working thrusters can give the wrench (``fit_to_limits``), then
    re-timed time-optimally when asked.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    inputs : InputSet
        The input set.
    start : tuple of arrays
        (R, b) start pose.
    chain : Chain
        The parametrised chain.
    options : PlanOptions
        Scaling and limits.

    Returns
    -------
    tuple
        (Trajectory, notes on what the timing did).
    """
    timeopt = options.scaling == "time-optimal"
    base = replace(options, scaling="cubic") if timeopt else options
    traj = build_trajectory(start, chain.steps(), base)
    notes: list[str] = []
    if options.fit_to_limits and vehicle.n_thrusters and traj.segments:
        fit = fit_durations(vehicle, traj, inputs, potential=options.potential_check)
        traj = fit.trajectory
        if fit.stretched:
            notes.append("segment durations lengthened so that every thruster stays within "
                         "its limits")
        if fit.unattainable:
            notes.append("segments " + ", ".join(str(k + 1) for k in fit.unattainable)
                         + " ask for more than the thrusters can give at any speed")
    if timeopt and vehicle.n_thrusters and traj.segments:
        traj, extra = time_optimal_trajectory(vehicle, traj, inputs,
                                              potential=options.potential_check)
        notes += list(extra)
        notes.append("segments re-timed with time-optimal scalings")
    return traj, tuple(notes)


#: stability ratio of the second search when none is found within the preferred one
RELAXED_STABILITY = 0.25

#: ranking: a chain whose dropped potential wrench would push a free body 1 m counts
#: as twice as long (the refinement must then absorb that drift)
DRIFT_SCALE = 1.0


def plan(
    vehicle: Vehicle,
    start: Any,
    goal: Any,
    inputs: InputSet | Sequence[int] | None = None,
    *,
    axes: Sequence[int] | None = None,
    thrusters: Sequence[int | str] | None = None,
    failed: Sequence[int | str] | None = None,
    options: PlanOptions | None = None,
    decoupling: DecouplingResult | None = None,
) -> Plan:
    """Plan a chain of kinematic motions from ``start`` to ``goal``.

    Every accepted chain stays statically stable open loop and below the surface
    (:class:`~geoauv.planning.planner.PathLimits`); the candidates are timed
    (:func:`time_chain`) and ranked by duration (or effort) times 1 + predicted drift /
    :data:`DRIFT_SCALE` (:mod:`geoauv.planning.assessment`).  The plan is exact in the
    planner's model; :func:`geoauv.mission.fly` says what the vehicle does with it and
    :func:`geoauv.mission.refine_plan` makes it arrive.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its metric, drag, restoring forces and thrusters).
    start, goal : tuple or array
        Poses as (R (3, 3), b (3,)), as 6 values x, y, z, roll, pitch, yaw (m, degrees),
        or as 7 values x, y, z, qw, qx, qy, qz.
    inputs : InputSet or sequence of int, optional
        The available inputs (an input set, or axis numbers).
    axes, thrusters, failed : sequences, optional
        Or: axis numbers, the thrusters used, the failed thrusters (numbers or names);
        default all thrusters.
    options : PlanOptions, optional
        Scaling, limits, search bounds, path limits.
    decoupling : DecouplingResult, optional
        A precomputed decoupling analysis of these inputs (saves time).

    Returns
    -------
    Plan
        The plan; ``status`` "infeasible" (and ``reason``) when no chain reaches the goal.
    """
    options = options or PlanOptions()
    iset = _inputs(vehicle, inputs, axes, thrusters, failed)
    start_pose = Pose.of(start, "start").pair
    target = Pose.of(goal, "goal")
    goal_pose = target.pair
    goal_values = _given_values(goal, target)
    dec, ctrl = analysis_of(vehicle, iset, decoupling)
    params = parameters_of(vehicle)
    notes: list[str] = []
    if options.time_budget is not None:
        notes.append("planner.time_budget is deprecated and ignored: the search is bounded "
                     "by work (max_chains); time_limit sets an optional wall-clock cap")
    cost = None
    if options.rank_by == "effort":
        def cost(traj: Trajectory) -> float:
            """Control effort ∫‖σ‖² dt (N²·s, moments in N·m counted alike) of the
            in-span wrench the chain asks for."""
            c = dynamic_controls(vehicle, traj, iset, sample_dt=0.1,
                                 potential=options.potential_check)
            w = c.wrench - c.unattainable
            return float(np.trapezoid(np.sum(w * w, axis=1), c.t))

    used = options                   # the options the plan was found with
    limits = PathLimits.for_plan(params, options, start_pose, goal_pose)
    # search and rank with cubic durations; time_chain re-times time-optimal plans
    search_options = (replace(options, scaling="cubic") if options.scaling == "time-optimal"
                      else options)
    # among the chains that reach the goal, prefer those whose unattainable potential
    # wrench cancels itself out (none to cancel when the inputs span every axis)
    drift = (DriftModel(params, iset.unattainable_projector(params.metric), options.max_speed,
                        options.max_angular_speed)
             if iset.annihilator.shape[1] else None)
    res = search_chains(dec, start_pose, goal_pose, search_options, cost=cost, limits=limits,
                        drift=drift)
    if (not res.feasible and not res.cut_by_time and options.stability_ratio is not None
            and options.stability_ratio > RELAXED_STABILITY and limits.min_margin is not None
            and "not reachable" not in res.reason):
        # no chain within the preferred tilt: search once more with the relaxed limit,
        # still statically stable (an ODIN yaw of 180° needs tilts past 60°)
        relaxed = replace(search_options, stability_ratio=RELAXED_STABILITY)
        limits = PathLimits.for_plan(params, relaxed, start_pose, goal_pose)
        second = search_chains(dec, start_pose, goal_pose, relaxed, cost=cost, limits=limits,
                               drift=drift)
        if second.feasible:
            notes.append(f"no chain within the stability ratio {options.stability_ratio:g}; "
                         f"planned with the relaxed ratio {RELAXED_STABILITY:g} (still "
                         "statically stable open loop)")
            res = replace(second, sequences_tried=res.sequences_tried
                          + second.sequences_tried)
            used = replace(options, stability_ratio=RELAXED_STABILITY)
        else:
            res = replace(res, sequences_tried=res.sequences_tried + second.sequences_tried)
    if res.cut_by_time:
        notes.append(f"the search was cut by its time limit ({options.time_limit:g} s): "
                     "the result depends on the machine's speed")
    traj: Trajectory | None = None
    alternatives: tuple[Trajectory, ...] = ()
    chain: Chain | None = None
    assessment: PathAssessment | None = None
    alternative_chains: tuple[Chain, ...] = ()
    err = res.final_pose_error
    if res.trajectory is not None and res.chains:
        ranked = []
        for k, ch in enumerate(res.chains):
            timed, tnotes = time_chain(vehicle, iset, start_pose, ch, options)
            ass = assess_path(params, timed, iset) if timed.segments else None
            base = timed.duration if cost is None else cost(timed)
            moved = ass.predicted_drift if ass is not None else 0.0
            ranked.append((base * (1.0 + moved / DRIFT_SCALE), k, timed, tnotes, ch, ass))
        ranked.sort(key=lambda x: (x[0], x[1]))
        _, _, traj, tnotes, chain, assessment = ranked[0]
        alternatives = tuple(x[2] for x in ranked[1:])
        alternative_chains = tuple(x[4] for x in ranked[1:])
        notes += list(tnotes)
        err = float(np.linalg.norm(target.log_error(Pose(*traj.end_pose()))))
    return Plan(res.feasible, res.reason, vehicle, iset, start_pose, goal_pose, goal_values,
                traj, alternatives, traj.duration if traj is not None else 0.0, err, dec,
                ctrl, res, tuple(notes), chain, assessment, used, alternative_chains)


def segments_chain(trajectory: Trajectory) -> Chain:
    """Explicit segments as a chain of rays: segment i's displacement S_i is parameter i (its
    field stays fixed), so a refinement can re-solve the displacements.

    Parameters
    ----------
    trajectory : Trajectory
        The segments.

    Returns
    -------
    Chain
        The chain.
    """
    fams = [ray_family(seg.component or f"segment {k + 1}", seg.field, -np.inf)
            for k, seg in enumerate(trajectory.segments)]
    return Chain(tuple(fams), np.array([s.displacement for s in trajectory.segments]))


def plan_segments(
    vehicle: Vehicle,
    start: Any,
    segments: Sequence[dict[str, Any]],
    inputs: InputSet,
    *,
    goal: Any = None,
    check_decoupling: bool = True,
    tol: float = 1e-6,
) -> Plan:
    """A plan from explicit segments (the seed's hand-made missions).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    start : tuple or array
        Start pose (as in :func:`plan`).
    segments : sequence of dict
        Each ``{"field": (6,), "displacement": S, "duration": T, "scaling":
        "cubic"|"quintic"}``.
    inputs : InputSet
        The input set.
    goal : tuple or array, optional
        The goal (default where the segments end); the plan is infeasible when the
        segments end elsewhere.
    check_decoupling : bool
        Every field must be decoupling for the inputs.
    tol : float
        Residual allowed in that check.

    Returns
    -------
    Plan
        The plan.

    Raises
    ------
    InputError
        A field that is not decoupling (the message names the segment and the residual).
    """
    start_pose = Pose.of(start, "start").pair
    dec, ctrl = analysis_of(vehicle, inputs)
    segs: list[Segment] = []
    t0 = 0.0
    for k, spec in enumerate(segments):
        v = as_array(spec["field"], f"segments[{k}].field", (6,))
        norm = float(np.linalg.norm(v))
        if norm == 0:
            raise InputError(f"segments[{k}].field: expected a nonzero twist, found zeros")
        v = v / norm
        disp = float(spec["displacement"])
        if disp < 0:
            v, disp = -v, -disp
        if check_decoupling and not dec.is_decoupling(v, tol=tol):
            res = dec.residual(v)
            raise InputError(
                f"segments[{k}].field: expected a decoupling field of {inputs.label}, found "
                f"one with residual {max(res.values()):.3g}")
        kind = spec.get("scaling", "cubic")
        if kind == "min-effort":
            sc = _min_effort(vehicle, v, disp, float(spec["duration"]), inputs,
                             Trajectory(start_pose[0], start_pose[1], tuple(segs)).end_pose())
        else:
            sc = scaling_for(kind, disp, float(spec["duration"]))
        segs.append(Segment(v, disp, sc, t0, spec.get("name", f"segment {k + 1}")))
        t0 += sc.duration
    traj = Trajectory(start_pose[0], start_pose[1], tuple(segs))
    end = Pose(*traj.end_pose())
    target = Pose.of(goal, "goal") if goal is not None else end
    goal_pose = target.pair
    err = float(np.linalg.norm(target.log_error(end)))
    goal_values = _given_values(goal, target) if goal is not None else end.to_values()
    feasible = err < 1e-6 or goal is None
    reason = "" if feasible else (
        f"the segments end {fmt(target.position_error(end), 'm', 3)} and "
        f"{fmt(target.attitude_error_deg(end), '°', 3)} from the goal")
    assessment = assess_path(vehicle, traj, inputs) if segs else None
    return Plan(feasible, reason, vehicle, inputs, start_pose, goal_pose, goal_values, traj,
                (), traj.duration, err, dec, ctrl, None, (), segments_chain(traj) if segs
                else None, assessment, None)


def _min_effort(vehicle: Vehicle, field: Array, displacement: float, duration: float,
                inputs: InputSet, start: tuple[Array, Array]) -> Any:
    """The minimum thrust-squared scaling of one motion for a given duration
    (:func:`geoauv.actuation.min_effort.min_effort_scaling`) as a TimeScaling."""
    zon = Zonotope.from_inputs(vehicle, inputs)
    path = KinematicPath(vehicle, field, displacement, start_rotation=start[0],
                         start_position=start[1])
    res = min_effort_scaling(path, zon, duration)
    return TimeScaling("min-effort", displacement, duration, res.s, res.ds, res.dds)
