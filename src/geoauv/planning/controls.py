"""Dynamic controls along scaled kinematic motions (seed Eqs. 4.10, 5.44–5.46).

Along a segment ξ = V ṡ and ξ̇ = V s̈, and the wrench the actuators must give is the
model's inverse dynamics (:func:`geoauv.dynamics.inverse_dynamics`, the same function
the simulator inverts):

    σ(t) = G(V s̈ + ∇̃_V V ṡ²) + D_L V ṡ − w_rest(R(t))

— the dynamic part of Eq. 4.10 / 5.44 with drag inside the modified connection, plus
the compensation −w_rest of the potential forces of Eq. 2.79 (the seed's "subtract
σ_pot", Eq. 5.46).  The dynamic part lies in the input span W by construction (V is
decoupling); the compensation need not: with ODIN's vertical thrusters only, holding a
30° pitch needs 0.65 N of surge (Eq. 5.46), which no input can give.  That part is
reported (size over time) and the ``potential`` policy decides what the plan asks for.

Drag coefficients from a speed table are evaluated at each segment's mean speed (the
seed's way, default) or at the instantaneous speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.inputs import InputSet
from ..dynamics.equations import inverse_dynamics, parameters_of, restoring_wrench
from ..dynamics.parameters import ModelParameters
from ..errors import InfeasibleError, InputError
from ..vehicle.model import AXIS_NAMES, Vehicle
from .motion import Trajectory

__all__ = ["Controls", "dynamic_controls", "POTENTIAL_POLICIES", "DRAG_MODES", "control_grid"]

Array = NDArray[np.float64]

#: "full": compensate all of the potential forces (the part outside W is then asked of
#: the actuators anyway and reported); "in-span": compensate only its part inside W and
#: drop the rest; "off": no compensation (the seed's footnote 8 for near-neutral buoyancy).
POTENTIAL_POLICIES = ("full", "in-span", "off")
DRAG_MODES = ("mean", "instantaneous")


@dataclass(frozen=True)
class Controls:
    """Sampled control wrenches of a trajectory (body frame, N and N·m).

    t : (n,) s.  wrench : (n, 6) what the plan asks of the actuators.
    dynamic : (n, 6) the inertial, Coriolis and damping part.
    compensation : (n, 6) the potential-force compensation included in ``wrench``.
    unattainable : (n, 6) the part of ``wrench`` outside the input span W.
    dropped : (n, 6) compensation left out under the ``in-span`` policy.
    potential : the policy used; drag : the drag mode used.
    """

    t: Array
    wrench: Array
    dynamic: Array
    compensation: Array
    unattainable: Array
    dropped: Array
    potential: str
    drag: str

    @property
    def max_unattainable(self) -> float:
        """Largest norm of the out-of-span wrench over the samples."""
        return float(np.max(np.linalg.norm(self.unattainable, axis=1))) if self.t.size else 0.0

    @property
    def max_dropped(self) -> float:
        """Largest norm of the dropped compensation over the samples."""
        return float(np.max(np.linalg.norm(self.dropped, axis=1))) if self.t.size else 0.0

    def unattainable_summary(self) -> dict[str, Any]:
        """Peak magnitude per axis of the out-of-span part (what the seed calls the 0.65 N of
        surge it cannot apply).

        Returns
        -------
        dict
            ``max_norm``, ``peak_per_axis`` (axis name → N or N·m) and ``impulse`` (6,)
            of the out-of-span part (the dropped part under the ``in-span`` policy).
        """
        part = self.unattainable if self.potential != "in-span" else self.dropped
        peaks = np.max(np.abs(part), axis=0) if self.t.size else np.zeros(6)
        return {
            "max_norm": float(np.max(np.linalg.norm(part, axis=1))) if self.t.size else 0.0,
            "peak_per_axis": {AXIS_NAMES[i]: float(peaks[i]) for i in range(6)},
            "impulse": [float(x) for x in np.atleast_1d(np.trapezoid(part, self.t, axis=0))]
            if self.t.size > 1 else [0.0] * 6,
        }

    def to_json(self) -> dict[str, Any]:
        """The sampled wrench as JSON-ready values.

        Returns
        -------
        dict
            ``t`` (n,) and ``wrench`` (n, 6).
        """
        return {"t": [float(x) for x in self.t],
                "wrench": [[float(x) for x in row] for row in self.wrench]}


def control_grid(trajectory: Trajectory, dt: float) -> Array:
    """Sample times start, start + dt, … of every segment, and the end time.

    The grid restarts at every segment boundary, where a rest-to-rest control jumps (a
    cubic's acceleration is ±6S/T² at its ends).  The thruster schedule uses the same
    steps (:func:`geoauv.actuation.schedules.discretise` with the boundaries as
    breaks), so its sample-and-hold values are these samples themselves, never an
    interpolation across a jump, and the flown schedule moves continuously with the
    segments' durations.  A sample closer than 10⁻⁹ dt to the next boundary is merged
    into it.

    Parameters
    ----------
    trajectory : Trajectory
        The chain.
    dt : float
        Step, s, > 0.

    Returns
    -------
    (n,) ndarray
        Times, s.
    """
    if not dt > 0:
        raise InputError(f"sample_dt: expected a positive number, found {dt}")
    bounds = trajectory.boundaries
    parts = [np.zeros(1)]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        n = max(1, int(np.ceil((b - a) / dt - 1e-9)))
        parts.append(a + dt * np.arange(1, n + 1))
        parts[-1][-1] = b
    grid = np.unique(np.concatenate(parts))
    keep = np.concatenate([np.diff(grid) > 1e-9 * dt, [True]])
    keep[-1] = True
    grid = grid[keep]
    grid[-1] = bounds[-1]
    return np.asarray(grid, dtype=np.float64)


def _segment_drag(params: ModelParameters, trajectory: Trajectory, idx: Array, mode: str
                  ) -> Array | None:
    if mode == "instantaneous" or not params.drag_tables:
        return None
    per_segment = np.array([params.drag_coefficients(seg.mean_speeds())
                            for seg in trajectory.segments])
    return per_segment[np.clip(idx, 0, len(trajectory.segments) - 1)]


def dynamic_controls(
    vehicle: Vehicle | ModelParameters,
    trajectory: Trajectory,
    inputs: InputSet,
    *,
    t: Any = None,
    sample_dt: float = 0.05,
    potential: str = "full",
    drag: str = "mean",
    on_unattainable: str = "report",
    tol: float = 1e-6,
) -> Controls:
    """Control wrenches along a trajectory.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (unbatched).
    trajectory : Trajectory
        The chain of scaled kinematic motions.
    inputs : InputSet
        The input set (its span W decides what is attainable).
    t : (n,) array, optional
        Sample times, default every ``sample_dt`` with segment boundaries.
    sample_dt : float
        s.
    potential : str
        One of :data:`POTENTIAL_POLICIES`.
    drag : str
        "mean" (table coefficients at each segment's mean speed, the seed's way) or
        "instantaneous".
    on_unattainable : str
        "report", or "fail": raise InfeasibleError when the plan asks for a wrench
        outside W larger than ``tol``.
    tol : float
        N, N·m.

    Returns
    -------
    Controls
        The sampled wrenches and their parts.

    Raises
    ------
    InputError
        An unknown policy or mode.
    InfeasibleError
        ``on_unattainable="fail"`` and an unattainable wrench.
    """
    if potential not in POTENTIAL_POLICIES:
        raise InputError(f"potential: expected one of {POTENTIAL_POLICIES}, found {potential!r}")
    if drag not in DRAG_MODES:
        raise InputError(f"drag: expected one of {DRAG_MODES}, found {drag!r}")
    if on_unattainable not in ("report", "fail"):
        raise InputError("on_unattainable: expected 'report' or 'fail', "
                         f"found {on_unattainable!r}")
    params = parameters_of(vehicle)
    times = control_grid(trajectory, sample_dt) if t is None else np.asarray(t, dtype=float)
    st = trajectory.sample(times)
    coeff = _segment_drag(params, trajectory, st["segment"], drag)
    total = inverse_dynamics(params, st["rotations"], st["twists"], st["accelerations"],
                             drag_coefficients=coeff)
    comp = -restoring_wrench(params, st["rotations"])
    dyn = total - comp
    proj_out = inputs.annihilator @ inputs.annihilator.T
    # the dropped part: the one that accelerates the vehicle least (attitude weighed
    # against position by the verdict tolerances), not the Euclidean projection
    comp_out = comp @ inputs.unattainable_projector(params.metric).T
    dropped = np.zeros_like(comp)
    if potential == "full":
        wrench = total
    elif potential == "in-span":
        wrench = dyn + comp - comp_out
        dropped = comp_out
    else:
        wrench = dyn
        dropped = comp
    unattainable = wrench @ proj_out.T
    result = Controls(times, wrench, dyn, wrench - dyn, unattainable, dropped, potential, drag)
    if on_unattainable == "fail" and result.max_unattainable > tol:
        peaks = result.unattainable_summary()["peak_per_axis"]
        worst = ", ".join(f"{k} {v:.3g}" for k, v in peaks.items() if v > tol)
        raise InfeasibleError(
            f"controls: the plan needs wrench outside the inputs ({inputs.label}): "
            f"peak {worst} (N, N·m); choose potential = 'in-span' to drop it")
    return result
