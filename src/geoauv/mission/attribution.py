"""What did most to a miss: counterfactual flights, one cause removed at a time.

A flown mission that misses its goal usually has several candidate causes: thrusters
that saturate, the part of the potential wrench the inputs cannot give (dropped under
the ``in-span`` policy, uncompensated under ``off``, unattainable under ``full``), a
motion that asks a wrench outside the inputs, the piecewise-constant steps of the
schedule.  Each is measured the only way that counts — by the vehicle: the same
schedule is flown again on the full model with that one cause taken away, and its
**share** of the miss is how much closer the counterfactual flight ends, in units of the
tolerance (the larger of position error / position tolerance and attitude error /
attitude tolerance).  The verdict leads with the largest share.

Counterfactual flights (each on the schedule's own time grid, as a body wrench, with
the mission's integrator and step):

* ``saturation`` — the allocation's minimum-norm forces without the thrust limits;
* ``missing-potential`` — the flown wrench plus the part of the potential compensation
  the inputs could not give (also after the plan ends, at the goal);
* ``not-decoupling`` — the flown wrench plus the motion's own wrench outside the inputs;
* ``discretisation`` — the same allocated forces, linearly interpolated between the
  control samples instead of held in steps.

Removing one cause from a refined plan can also make the flight worse (the refinement
aimed the chain to absorb that very drift): such a negative share means the cause did
not produce the miss, and it is reported as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..actuation.schedules import discretise
from ..geometry.pose import Pose
from ..planning.api import Plan
from ..simulation import piecewise_constant, simulate, wrench_function
from .flight import Flight
from .spec import Mission

__all__ = ["Share", "attribute_miss", "COUNTERFACTUALS"]

Array = NDArray[np.float64]

#: what each counterfactual flight removes, in words
COUNTERFACTUALS = {
    "saturation": "without the thrust limits",
    "missing-potential": "with the potential wrench the inputs could not give",
    "not-decoupling": "with the motion's own wrench outside the inputs",
    "discretisation": "with the thrust varying continuously instead of in steps",
}


@dataclass(frozen=True)
class Share:
    """One counterfactual flight and how much of the miss its cause accounts for.

    kind : a key of :data:`COUNTERFACTUALS`.  final_position_error : m and
    final_attitude_error_deg : degrees, of the counterfactual flight against the goal.
    share : how much closer (in tolerance units: the larger of the two errors over its
    tolerance) it ends than the flown mission; positive when the cause made the miss
    worse.  reached : whether the counterfactual flight is within the tolerance.
    """

    kind: str
    final_position_error: float
    final_attitude_error_deg: float
    share: float
    reached: bool

    @property
    def text(self) -> str:
        """``"without the thrust limits the flight ends 0.03 m and 0.2° from the goal"``."""
        return (f"{COUNTERFACTUALS[self.kind]} the flight ends "
                f"{_short(self.final_position_error)} m and "
                f"{_short(self.final_attitude_error_deg)}° from the goal")

    def to_json(self) -> dict[str, Any]:
        """The share as JSON-ready values.

        Returns
        -------
        dict
            kind, final_position_error (m), final_attitude_error_deg, share, reached, text.
        """
        return {"kind": self.kind, "final_position_error": self.final_position_error,
                "final_attitude_error_deg": self.final_attitude_error_deg,
                "share": self.share, "reached": self.reached, "text": self.text}


def _short(x: float) -> str:
    return "0" if abs(x) < 1e-9 else f"{x:.3g}"


def _miss(mission: Mission, pos: float, att: float) -> float:
    tol = mission.tolerance
    return max(pos / tol.position, att / tol.attitude_deg)


def _steps(schedule: Any, plan: Plan, values: Array, rest: Array) -> Array:
    """``values`` (at the control samples) stepped on the schedule's grid, as the
    schedule's forces were (same step, mode and breaks), the rest row appended."""
    controls = schedule.controls
    assert plan.trajectory is not None
    _, stepped = discretise(controls.t, values, float(schedule.step), schedule.mode,
                            breaks=plan.trajectory.boundaries)
    n = schedule.t.size
    out = np.empty((n, values.shape[1]))
    m = min(n, stepped.shape[0])
    out[:m] = stepped[:m]
    out[m:] = rest
    return out


def _fly(mission: Mission, plan: Plan, schedule: Any, control: Any) -> tuple[float, float]:
    v = mission.vehicle
    sim = simulate(v, schedule.duration, control, initial_pose=plan.start,
                   dt=float(mission.simulation.dt), method=mission.simulation.method)
    if sim.status != "success":
        return float("inf"), float("inf")
    goal, end = Pose(*plan.goal), Pose(sim.rotations[-1], sim.positions[-1])
    return goal.position_error(end), goal.attitude_error_deg(end)


def attribute_miss(mission: Mission, plan: Plan, flight: Flight, *,
                   threshold: float = 1e-6) -> tuple[Share, ...]:
    """Fly the mission's schedule once per candidate cause with that cause removed.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan flown.
    flight : Flight
        Its open-loop flight (the one the verdict judged).
    threshold : float
        A cause is a candidate when its wrench exceeds this (N or N·m) somewhere.

    Returns
    -------
    tuple of Share
        One per candidate cause, the largest share first (empty for a schedule this
        module cannot re-step: few-switch schedules, or no trajectory).
    """
    schedule = flight.schedule
    if schedule.step is None or plan.trajectory is None or not plan.segments:
        return ()
    v = mission.vehicle
    b = np.asarray(v.thruster_matrix, dtype=float)
    lo, hi = v.thrust_limits
    controls, alloc = schedule.controls, schedule.allocation
    flown = np.clip(schedule.forces, lo, hi) @ b.T
    e0 = _miss(mission, flight.final_position_error, flight.final_attitude_error_deg)
    tol = mission.tolerance
    cases: list[tuple[str, Any]] = []
    if np.any(alloc.saturated):
        unlimited = _steps(schedule, plan, alloc.unconstrained, _rest_unconstrained(schedule, b))
        cases.append(("saturation", piecewise_constant(schedule.t, unlimited @ b.T)))
    missing = controls.unattainable if controls.potential == "full" else controls.dropped
    if controls.t.size > 1 and float(np.abs(missing).max()) > threshold:
        extra = _steps(schedule, plan, missing, missing[-1])
        cases.append(("missing-potential", piecewise_constant(schedule.t, flown + extra)))
    if controls.potential != "full" and controls.t.size > 1 and float(
            np.abs(controls.unattainable).max()) > threshold:
        extra = _steps(schedule, plan, controls.unattainable, np.zeros(6))
        cases.append(("not-decoupling", piecewise_constant(schedule.t, flown + extra)))
    if controls.t.size > 1:
        achieved = np.clip(alloc.forces, lo, hi) @ b.T
        ct, rest_w = controls.t, flown[-1]

        def continuous(t: float) -> Array:
            if t >= ct[-1]:
                return rest_w
            return np.array([np.interp(t, ct, achieved[:, k]) for k in range(6)])

        cases.append(("discretisation", wrench_function(continuous)))
    out = []
    for kind, control in cases:
        pos, att = _fly(mission, plan, schedule, control)
        e = _miss(mission, pos, att)
        out.append(Share(kind, pos, att, e0 - e,
                         bool(pos <= tol.position and att <= tol.attitude_deg)))
    return tuple(sorted(out, key=lambda s: -s.share))


def _rest_unconstrained(schedule: Any, b: Array) -> Array:
    """The minimum-norm forces (no bounds) of the rest wrench asked at the goal, on the
    working thrusters."""
    rest_w = schedule.controls.compensation[-1]
    working = list(schedule.allocation.working)
    u = np.zeros(b.shape[1])
    u[working] = np.linalg.pinv(b[:, working]) @ rest_w
    return u
