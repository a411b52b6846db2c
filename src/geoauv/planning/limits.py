"""Stretch polynomial time scalings until every thruster stays within its limits.

The speed limits of :class:`~geoauv.planning.planner.PlanOptions` give each segment a
first duration; this module then makes sure the wrench the segment asks for can be
produced by the working thrusters within their [min, max] (issue: "every wrench a plan
asks for is attainable").  For each segment the duration is doubled until the
allocation (:func:`geoauv.actuation.allocate`) of the sampled wrench has no saturation,
then bisected down to 1 %.  Only the part of the wrench inside the input span is
checked: a potential-force part outside it (the seed's 0.65 N of surge) is reported by
the controls, not fixed by going slower.  A segment whose wrench stays unattainable at
any speed (the static compensation alone exceeds the limits) is reported.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.inputs import InputSet
from ..vehicle.model import Vehicle
from .controls import dynamic_controls
from .motion import Segment, Trajectory, motion_pose
from .scaling import scaling_for

__all__ = ["DurationFit", "fit_durations", "segment_attainable", "time_optimal_trajectory",
           "few_switch_schedules"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DurationFit:
    """Result of :func:`fit_durations`: the new trajectory, each segment's duration
    before and after, and the segments that no duration makes attainable."""

    trajectory: Trajectory
    before: tuple[float, ...]
    after: tuple[float, ...]
    unattainable: tuple[int, ...]

    @property
    def stretched(self) -> bool:
        return any(a > b * (1 + 1e-9) for a, b in zip(self.after, self.before, strict=True))


def segment_attainable(vehicle: Vehicle, segment: Segment, start: tuple[Array, Array],
                       inputs: InputSet, *, potential: str = "in-span", drag: str = "mean",
                       samples: int = 41) -> bool:
    """Whether the segment's in-span wrench is within the working thrusters' limits."""
    from ..actuation import allocate

    traj = Trajectory(start[0], start[1], (replace(segment, start_time=0.0),))
    t = np.linspace(0.0, segment.duration, samples)
    c = dynamic_controls(vehicle, traj, inputs, t=t, potential=potential, drag=drag)
    wrench = c.wrench - c.unattainable
    alloc = allocate(vehicle, wrench, working=inputs.working_thrusters(vehicle.thruster_matrix),
                     times=t)
    return not alloc.saturations and alloc.status != "unattainable"


def fit_durations(vehicle: Vehicle, trajectory: Trajectory, inputs: InputSet, *,
                  potential: str = "in-span", drag: str = "mean", max_factor: float = 64.0,
                  rel_tol: float = 0.01) -> DurationFit:
    """Lengthen polynomial-scaled segments until their wrench is attainable."""
    segs: list[Segment] = []
    before, after, bad = [], [], []
    t0 = 0.0
    r, b = trajectory.start_rotation, trajectory.start_position
    for k, seg in enumerate(trajectory.segments):
        before.append(seg.duration)
        kind = seg.scaling.kind
        fitted = seg
        if kind in ("cubic", "quintic") and vehicle.n_thrusters:
            def with_t(t: float, seg: Segment = seg, kind: str = kind) -> Segment:
                return replace(seg, scaling=scaling_for(kind, seg.displacement, t))

            def ok(t: float, r: Array = r, b: Array = b) -> bool:
                return segment_attainable(vehicle, with_t(t), (r, b), inputs,
                                          potential=potential, drag=drag)

            lo = hi = seg.duration
            if not ok(hi):
                while hi < max_factor * seg.duration and not ok(hi * 2.0):
                    hi *= 2.0
                hi *= 2.0
                if hi > max_factor * seg.duration:
                    bad.append(k)
                    hi = seg.duration
                else:
                    lo = hi / 2.0
                    while hi - lo > rel_tol * hi:
                        mid = 0.5 * (lo + hi)
                        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
            fitted = with_t(hi)
        fitted = replace(fitted, start_time=t0)
        segs.append(fitted)
        after.append(fitted.duration)
        t0 += fitted.duration
        r, b = motion_pose(r, b, seg.field, seg.displacement)
    traj = Trajectory(trajectory.start_rotation, trajectory.start_position, tuple(segs))
    return DurationFit(traj, tuple(before), tuple(after), tuple(bad))


def time_optimal_trajectory(vehicle: Vehicle, trajectory: Trajectory, inputs: InputSet, *,
                            potential: str = "in-span") -> tuple[Trajectory, list[str]]:
    """Re-time every segment with its time-optimal rest-to-rest scaling.

    Each kinematic motion becomes the fastest s(t) that keeps the working thrusters within
    their limits with the full dynamics along it (:func:`geoauv.actuation.timeopt.
    time_optimal`, phase-plane method); potential forces are compensated, and with
    ``potential = "in-span"`` their part outside the inputs is dropped.  A segment whose
    time-optimal problem is infeasible keeps its polynomial scaling (noted).
    """
    from ..actuation.path_dynamics import KinematicPath
    from ..actuation.timeopt import time_optimal
    from ..actuation.zonotope import Zonotope
    from .scaling import TimeScaling

    working = inputs.working_thrusters(vehicle.thruster_matrix)
    failed = [k for k in range(vehicle.n_thrusters) if k not in working]
    zon = Zonotope.from_vehicle(vehicle, failed=failed)
    segs: list[Segment] = []
    notes: list[str] = []
    t0 = 0.0
    r, b = trajectory.start_rotation, trajectory.start_position
    for k, seg in enumerate(trajectory.segments):
        path = KinematicPath(vehicle, seg.field, seg.displacement, start_rotation=r,
                             start_position=b, compensate_potential=potential != "off")
        res = time_optimal(path, zon, drop_unattainable_potential=potential != "full")
        if res.status == "optimal" and res.scaling is not None:
            node = res.scaling
            sc = TimeScaling("time-optimal", seg.displacement, float(node.duration),
                             node.s, node.ds, node.dds)
            seg = replace(seg, scaling=sc)
        else:
            notes.append(f"segment {k + 1}: no time-optimal scaling ({res.message}); "
                         f"kept {seg.scaling.kind}")
        segs.append(replace(seg, start_time=t0))
        t0 += seg.duration
        r, b = motion_pose(r, b, seg.field, seg.displacement)
    return Trajectory(trajectory.start_rotation, trajectory.start_position, tuple(segs)), notes


def few_switch_schedules(vehicle: Vehicle, trajectory: Trajectory, inputs: InputSet, k: int,
                         *, potential: str = "in-span") -> list[dict[str, Any]]:
    """Per segment, a piecewise-constant thrust schedule with at most k switchings and
    its duration against the time-optimal one (in the spirit of Chyba et al. 2008).

    Returns one JSON-friendly dict per segment: duration, t_optimal, gap_to_optimal,
    switchings, switch_times, forces (k+1, n), final errors, status and message.
    """
    from ..actuation.path_dynamics import KinematicPath
    from ..actuation.timeopt import few_switch, time_optimal
    from ..actuation.zonotope import Zonotope

    working = inputs.working_thrusters(vehicle.thruster_matrix)
    zon = Zonotope.from_vehicle(vehicle, failed=[j for j in range(vehicle.n_thrusters)
                                                 if j not in working])
    out: list[dict[str, Any]] = []
    r, b = trajectory.start_rotation, trajectory.start_position
    for seg in trajectory.segments:
        path = KinematicPath(vehicle, seg.field, seg.displacement, start_rotation=r,
                             start_position=b, compensate_potential=potential != "off")
        opt = time_optimal(path, zon, drop_unattainable_potential=potential != "full")
        res = few_switch(path, zon, vehicle, k, t_optimal=opt)
        out.append({
            "duration": float(res.duration), "t_optimal": float(res.t_optimal),
            "gap_to_optimal": float(res.gap_to_optimal), "switchings": int(res.switchings),
            "switch_times": [float(x) for x in res.switch_times],
            "forces": [[float(x) for x in row] for row in res.forces],
            "final_position_error": float(res.final_position_error),
            "final_attitude_error_deg": float(res.final_attitude_error_deg),
            "status": res.status, "message": res.message,
        })
        r, b = motion_pose(r, b, seg.field, seg.displacement)
    return out
