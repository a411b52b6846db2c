"""``geoauv.plan``: from a start, a goal and an input set to a chain of kinematic
motions with its dynamic controls (seed §4.4, §5.5)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array
from ..analysis.controllability import ControllabilityReport, controllability
from ..analysis.decoupling import DecouplingResult, decoupling_fields
from ..analysis.inputs import InputSet, input_set
from ..errors import InputError
from ..geometry.rotations import euler_from_rotation, rotation_from_euler, rotation_from_quaternion
from ..geometry.se3 import log_error
from ..vehicle.model import Vehicle
from .controls import Controls, dynamic_controls
from .motion import Segment, Trajectory
from .planner import PlanOptions, PlanResult, search_chains
from .scaling import scaling_for

__all__ = ["Plan", "plan", "pose_from_values", "pose_to_values", "plan_segments"]

Array = NDArray[np.float64]


def pose_from_values(values: Any, field: str = "pose") -> tuple[Array, Array]:
    """(R, b) from x, y, z, roll, pitch, yaw (m, degrees) — the CLI's pose format."""
    v = as_array(values, field, (6,))
    return rotation_from_euler(*np.radians(v[3:])), v[:3].copy()


def pose_to_values(pose: tuple[Array, Array]) -> list[float]:
    """x, y, z (m), roll, pitch, yaw (degrees)."""
    return [float(x) for x in pose[1]] + [float(x) for x in np.degrees(
        euler_from_rotation(pose[0]))]


def _as_pose(value: Any, field: str) -> tuple[Array, Array]:
    if isinstance(value, tuple) and len(value) == 2:
        r = as_array(value[0], f"{field}.rotation", (3, 3))
        b = as_array(value[1], f"{field}.position", (3,))
        return r, b
    arr = np.asarray(value, dtype=float)
    if arr.shape == (7,):
        return rotation_from_quaternion(arr[3:]), arr[:3].copy()
    return pose_from_values(value, field)


@dataclass(frozen=True)
class Plan:
    """A planned motion.

    feasible / reason : whether a chain reaches the goal, and why not.
    vehicle : the model planned with.  inputs : the input set.
    start, goal : (R, b) poses.  goal_values : the goal as given (x, y, z, roll, pitch,
    yaw in m and degrees).  trajectory : the chain (None when infeasible).
    alternatives : other chains found, best first.  total_time : s.
    final_pose_error : ‖log(goal⁻¹ · reached)‖ in the planner's model.
    decoupling : the decoupling analysis used; controllability : its verdicts.
    search : statistics of the search (PlanResult) or None for explicit segments.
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

    @property
    def segments(self) -> tuple[Segment, ...]:
        return self.trajectory.segments if self.trajectory is not None else ()

    def controls(self, *, sample_dt: float = 0.05, potential: str = "full",
                 drag: str = "mean", on_unattainable: str = "report",
                 t: Any = None) -> Controls:
        """Dynamic controls of the best chain (see :func:`dynamic_controls`)."""
        if self.trajectory is None:
            raise InputError("plan: expected a feasible plan, found an infeasible one")
        return dynamic_controls(self.vehicle, self.trajectory, self.inputs, t=t,
                                sample_dt=sample_dt, potential=potential, drag=drag,
                                on_unattainable=on_unattainable)

    def to_json(self, *, sample_dt: float = 0.1, potential: str = "full",
                drag: str = "mean") -> dict[str, Any]:
        out: dict[str, Any] = {
            "feasible": self.feasible,
            "vehicle": self.vehicle.name,
            "inputs": self.inputs.label,
            "start": pose_to_values(self.start),
            "goal": [float(x) for x in self.goal_values],
            "segments": [s.to_json() for s in self.segments],
            "total_time": float(self.total_time),
            "final_pose_error": float(self.final_pose_error),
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
            out["search"] = {"sequences_tried": self.search.sequences_tried,
                             "search_time": self.search.search_time}
        if self.feasible and self.trajectory is not None and self.trajectory.segments:
            c = self.controls(sample_dt=sample_dt, potential=potential, drag=drag)
            out["controls"] = c.to_json()
            out["unattainable"] = c.unattainable_summary()
        else:
            out["controls"] = {"t": [], "wrench": []}
        return out


def _controllability_of(vehicle: Vehicle, inputs: InputSet, dec: DecouplingResult
                        ) -> ControllabilityReport:
    """Controllability verdicts of an input set, computed once per decoupling analysis
    (planning many goals with one analysis re-uses them)."""
    cached = dec.__dict__.get("_controllability")
    if cached is None:
        cached = controllability(vehicle.metric, inputs, dec.spans())
        dec.__dict__["_controllability"] = cached
    return cached


def _inputs(vehicle: Vehicle, inputs: Any, axes: Any, thrusters: Any, failed: Any) -> InputSet:
    if isinstance(inputs, InputSet):
        return inputs
    if inputs is not None:
        return input_set(vehicle, axes=list(inputs))
    if axes is None and thrusters is None and failed is None:
        return input_set(vehicle, thrusters=list(range(1, vehicle.n_thrusters + 1)))
    return input_set(vehicle, axes=axes, thrusters=thrusters, failed=failed)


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

    Parameters
    ----------
    vehicle : the vehicle (its metric, drag and thrusters).
    start, goal : poses as (R (3, 3), b (3,)), as 6 values x, y, z, roll, pitch, yaw
        (m, degrees), or as 7 values x, y, z, qw, qx, qy, qz.
    inputs / axes / thrusters / failed : the available inputs (1-based axes or thruster
        numbers); default all thrusters.
    options : :class:`PlanOptions` (scaling, limits, search budget).
    decoupling : a precomputed decoupling analysis of these inputs (saves time).
    """
    options = options or PlanOptions()
    iset = _inputs(vehicle, inputs, axes, thrusters, failed)
    timeopt = options.scaling == "time-optimal"
    if timeopt:
        from dataclasses import replace as _replace

        # search and rank with cubic durations, then re-time the chains
        options = _replace(options, scaling="cubic")
    start_pose = _as_pose(start, "start")
    goal_pose = _as_pose(goal, "goal")
    goal_values = (list(np.asarray(goal, dtype=float)) if not isinstance(goal, tuple)
                   else pose_to_values(goal_pose))
    dec = decoupling or decoupling_fields(vehicle, iset)
    ctrl = _controllability_of(vehicle, iset, dec)
    cost = None
    if options.rank_by == "effort":
        def cost(traj: Trajectory) -> float:
            """Control effort ∫‖σ‖² dt (N²·s, moments in N·m counted alike) of the
            in-span wrench the chain asks for."""
            c = dynamic_controls(vehicle, traj, iset, sample_dt=0.1,
                                 potential=options.potential_check)
            w = c.wrench - c.unattainable
            return float(np.trapezoid(np.sum(w * w, axis=1), c.t))

    res = search_chains(dec, start_pose, goal_pose, options, cost=cost)
    traj = res.trajectory
    alternatives = res.alternatives
    err = res.final_pose_error
    notes: list[str] = []
    if traj is not None and options.fit_to_limits and vehicle.n_thrusters:
        from .limits import fit_durations

        fits = [fit_durations(vehicle, t, iset, potential=options.potential_check)
                for t in (traj, *alternatives)]
        fits.sort(key=lambda f: f.trajectory.duration if cost is None else cost(f.trajectory))
        traj, alternatives = fits[0].trajectory, tuple(f.trajectory for f in fits[1:])
        if fits[0].stretched:
            notes.append("segment durations lengthened so that every thruster stays within "
                         "its limits")
        if fits[0].unattainable:
            notes.append("segments " + ", ".join(str(k + 1) for k in fits[0].unattainable)
                         + " ask for more than the thrusters can give at any speed")
    if traj is not None and timeopt and vehicle.n_thrusters:
        from .limits import time_optimal_trajectory

        timed = [time_optimal_trajectory(vehicle, t, iset, potential=options.potential_check)
                 for t in (traj, *alternatives)]
        timed.sort(key=lambda x: x[0].duration if cost is None else cost(x[0]))
        traj, alternatives = timed[0][0], tuple(x[0] for x in timed[1:])
        notes += timed[0][1]
        notes.append("segments re-timed with time-optimal scalings")
    if traj is not None:
        end = traj.end_pose()
        err = float(np.linalg.norm(log_error(goal_pose[0], goal_pose[1], end[0], end[1])))
    return Plan(res.feasible, res.reason, vehicle, iset, start_pose, goal_pose, goal_values,
                traj, alternatives, traj.duration if traj is not None else 0.0, err, dec,
                ctrl, res, tuple(notes))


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
    """A plan from explicit segments, each ``{"field": (6,), "displacement": S,
    "duration": T, "scaling": "cubic"|"quintic"}`` (the seed's hand-made missions).

    With ``check_decoupling`` every field must be decoupling for the inputs (else a
    one-line InputError names the segment and the residual).
    """
    start_pose = _as_pose(start, "start")
    dec = decoupling_fields(vehicle, inputs)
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
    end = traj.end_pose()
    goal_pose = _as_pose(goal, "goal") if goal is not None else end
    err = float(np.linalg.norm(log_error(goal_pose[0], goal_pose[1], end[0], end[1])))
    ctrl = _controllability_of(vehicle, inputs, dec)
    goal_values = (list(np.asarray(goal, dtype=float)) if goal is not None and not
                   isinstance(goal, tuple) else pose_to_values(goal_pose))
    feasible = err < 1e-6 or goal is None
    reason = "" if feasible else f"the segments end {err:.3g} (SE(3) log norm) from the goal"
    return Plan(feasible, reason, vehicle, inputs, start_pose, goal_pose, goal_values, traj,
                (), traj.duration, err, dec, ctrl, None)


def _min_effort(vehicle: Vehicle, field: Array, displacement: float, duration: float,
                inputs: InputSet, start: tuple[Array, Array]) -> Any:
    """The minimum thrust-squared scaling of one motion for a given duration
    (:func:`geoauv.actuation.min_effort.min_effort_scaling`) as a TimeScaling."""
    from ..actuation.min_effort import min_effort_scaling
    from ..actuation.path_dynamics import KinematicPath
    from ..actuation.zonotope import Zonotope
    from .scaling import TimeScaling

    working = inputs.working_thrusters(vehicle.thruster_matrix)
    zon = Zonotope.from_vehicle(vehicle, failed=[k for k in range(vehicle.n_thrusters)
                                                 if k not in working])
    path = KinematicPath(vehicle, field, displacement, start_rotation=start[0],
                         start_position=start[1])
    res = min_effort_scaling(path, zon, duration)
    return TimeScaling("min-effort", displacement, duration, res.s, res.ds, res.dds)
