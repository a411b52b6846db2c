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

import numpy as np
from numpy.typing import NDArray

from ..actuation.allocation import allocate, minimum_norm_saturates
from ..actuation.path_dynamics import KinematicPath
from ..actuation.timeopt import time_optimal
from ..actuation.zonotope import Zonotope
from ..analysis.inputs import InputSet
from ..vehicle.model import Vehicle
from .controls import dynamic_controls
from .motion import Segment, Trajectory
from .scaling import TimeScaling, scaling_for

__all__ = ["DurationFit", "fit_durations", "segment_attainable", "time_optimal_trajectory"]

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
        """Whether some segment was lengthened."""
        return any(a > b * (1 + 1e-9) for a, b in zip(self.after, self.before, strict=True))


#: s: the attainability check samples a segment at least this finely (half the default
#: control step: a flown schedule allocates every 0.05 s and must not find a peak the
#: check stepped over)
SAMPLE_STEP = 0.025
#: the fine pass samples a segment at most this many times (a segment longer than
#: 100 s is sampled more coarsely than SAMPLE_STEP; memory and time stay bounded)
MAX_SAMPLES = 4001
#: the check keeps every thrust within this share of its limit, a margin for what a
#: smooth wrench may do between its samples
LIMIT_SHARE = 0.98


def segment_attainable(vehicle: Vehicle, segment: Segment, start: tuple[Array, Array],
                       inputs: InputSet, *, potential: str = "in-span", drag: str = "mean",
                       samples: int = 41) -> bool:
    """Whether the segment's in-span wrench is within the working thrusters' limits, at
    each thrust within :data:`LIMIT_SHARE` of its limit: first at ``samples`` points (a
    cheap refusal), then, if those pass, every :data:`SAMPLE_STEP` s (at most
    :data:`MAX_SAMPLES` points).

    Parameters
    ----------
    vehicle : the vehicle.
    segment : one motion (its own duration and scaling).
    start : (R (3, 3), b (3,) m) pose where the segment starts.
    inputs : the input set (its working thrusters are allocated).
    potential, drag : how the controls treat potential forces and drag
        (:func:`geoauv.planning.controls.dynamic_controls`).
    samples : number of wrench samples of the first, coarse pass.

    Returns
    -------
    bool
        No sample saturates a thruster and every sample is attainable.
    """
    traj = Trajectory(start[0], start[1], (replace(segment, start_time=0.0),))
    lo, hi = vehicle.thrust_limits
    limits = (LIMIT_SHARE * np.asarray(lo, dtype=float), LIMIT_SHARE * np.asarray(hi, dtype=float))
    working = inputs.working_thrusters(vehicle.thruster_matrix)
    fine = min(MAX_SAMPLES, int(np.ceil(segment.duration / SAMPLE_STEP)) + 1)
    for n in (int(samples), fine) if fine > samples else (int(samples),):
        t = np.linspace(0.0, segment.duration, n)
        c = dynamic_controls(vehicle, traj, inputs, t=t, potential=potential, drag=drag)
        wrench = c.wrench - c.unattainable
        # a saturation refuses the segment whatever the bounded forces would be: found
        # by one product, before allocate's bounded solves of every saturated sample
        if minimum_norm_saturates(vehicle, wrench, working=working, limits=limits):
            return False
        # no saturation now (the same test as allocate's): what is left is attainability
        if allocate(vehicle, wrench, working=working, times=t,
                    limits=limits).status == "unattainable":
            return False
    return True


def fit_durations(vehicle: Vehicle, trajectory: Trajectory, inputs: InputSet, *,
                  potential: str = "in-span", drag: str = "mean", max_factor: float = 64.0,
                  rel_tol: float = 0.01) -> DurationFit:
    """Lengthen polynomial-scaled segments until their wrench is attainable.

    Parameters
    ----------
    vehicle : the vehicle.
    trajectory : the planned motions (cubic or quintic scalings are lengthened; others
        are kept).
    inputs : the input set.
    potential, drag : as in :func:`segment_attainable`.
    max_factor : largest lengthening tried (×); beyond it the segment is reported.
    rel_tol : relative accuracy of the bisected duration.

    Returns
    -------
    DurationFit
        The new trajectory, the durations before and after, the unattainable segments.
    """
    segs: list[Segment] = []
    before, after, bad = [], [], []
    t0 = 0.0
    starts = trajectory.segment_start_poses()
    for k, seg in enumerate(trajectory.segments):
        r, b = starts[k]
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

    Parameters
    ----------
    vehicle : the vehicle.
    trajectory : the planned motions.
    inputs : the input set (its working thrusters, :meth:`Zonotope.from_inputs`).
    potential : "in-span", "full" or "off" (see above).

    Returns
    -------
    (Trajectory, list of str)
        The re-timed trajectory and notes on segments that kept their scaling.
    """
    zon = Zonotope.from_inputs(vehicle, inputs)
    segs: list[Segment] = []
    notes: list[str] = []
    t0 = 0.0
    starts = trajectory.segment_start_poses()
    for k, seg in enumerate(trajectory.segments):
        r, b = starts[k]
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
    return Trajectory(trajectory.start_rotation, trajectory.start_position, tuple(segs)), notes
