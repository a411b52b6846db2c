"""What a kinematic chain leaves out of the dynamics, measured before it is flown.

A chain of decoupling motions is exact in the planner's model; the vehicle is not told
about three things the abstraction ignores, and this module measures each along a
timed trajectory (sampled every ``dt``):

* **open-loop stability** — the attitude-error stiffness μ of the restoring moment
  (:func:`geoauv.dynamics.stability.attitude_margin`); where μ < 0 an attitude error
  grows like exp(√−μ · t) (ODIN rolled past 90°);
* **the potential wrench the inputs cannot give** — the part of the gravity/buoyancy
  compensation (seed Eq. 5.46) outside the input span, which the ``in-span`` policy
  drops and the ``full`` policy asks for in vain: its peak (N, N·m), its impulse
  (N·s, N·m·s) and the displacement it would cause on a free body, G⁻¹∫∫w dt² (m);
* **depth** — the shallowest point of the path (NED z, m; below 0 is above the
  surface).

Planners rank candidate chains with :attr:`PathAssessment.predicted_drift`; verdicts
quote the unattainable axis and any unstable stretch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.inputs import ATTITUDE_LEVER, InputSet
from ..dynamics.equations import parameters_of, restoring_wrench
from ..dynamics.parameters import ModelParameters
from ..dynamics.stability import attitude_margin
from ..errors import InputError
from ..vehicle.model import AXIS_NAMES, Vehicle
from .motion import Trajectory

__all__ = ["MAX_PATH_SAMPLES", "PathAssessment", "assess_path", "unstable_intervals"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PathAssessment:
    """Open-loop properties of a timed chain (see the module doc).

    min_margin : 1/s², smallest attitude-error stiffness along the path.
    max_divergence_rate : 1/s, √max(0, −min_margin).
    unstable : ((t0, t1, max rate 1/s, growth factor), …) stretches where μ < 0.
    max_tilt_deg : largest angle between body z and the vertical, degrees.
    min_depth : m, shallowest NED z of the path.
    out_of_span_peak : (6,) N and N·m, peak per axis of the potential wrench outside the
        input span.  out_of_span_impulse : (6,) N·s and N·m·s, its time integral.
    predicted_drift : m, ‖(D, ℓΘ)‖ with D, Θ = ∫₀^T (T − t) R (G⁻¹ w_out)_{ν, Ω} dt — how
        far the dropped wrench would push and turn a free body (no drag) by the end of
        the chain, the rotation weighed by ℓ = ``ATTITUDE_LEVER`` (0.1 m per 2°).
    """

    min_margin: float
    max_divergence_rate: float
    unstable: tuple[tuple[float, float, float, float], ...]
    max_tilt_deg: float
    min_depth: float
    out_of_span_peak: Array
    out_of_span_impulse: Array
    predicted_drift: float

    def worst_out_of_span_axis(self) -> tuple[str, float, float]:
        """The largest unattainable component.

        Returns
        -------
        tuple
            (axis name, peak N or N·m, impulse N·s or N·m·s).
        """
        k = int(np.argmax(np.abs(self.out_of_span_peak)))
        return AXIS_NAMES[k], float(self.out_of_span_peak[k]), float(self.out_of_span_impulse[k])

    def to_json(self) -> dict[str, Any]:
        """The assessment as JSON-ready values.

        Returns
        -------
        dict
            The attributes, per-axis ones keyed by axis name.
        """
        return {
            "min_attitude_margin_per_s2": float(self.min_margin),
            "max_divergence_rate_per_s": float(self.max_divergence_rate),
            "unstable": [{"start": a, "end": b, "max_rate_per_s": r, "growth": g}
                         for a, b, r, g in self.unstable],
            "max_tilt_deg": float(self.max_tilt_deg),
            "min_depth": float(self.min_depth),
            "out_of_span_peak": {AXIS_NAMES[i]: float(x)
                                 for i, x in enumerate(self.out_of_span_peak)},
            "out_of_span_impulse": {AXIS_NAMES[i]: float(x)
                                    for i, x in enumerate(self.out_of_span_impulse)},
            "predicted_drift": float(self.predicted_drift),
        }


def unstable_intervals(t: Array, margin: Array) -> tuple[tuple[float, float, float, float], ...]:
    """Stretches of t where the attitude margin is negative.

    Parameters
    ----------
    t : (n,) array
        Times, s.
    margin : (n,) array
        μ at those times, 1/s².

    Returns
    -------
    tuple of tuple
        (start, end, max rate 1/s, growth exp(∫rate dt)) per stretch.
    """
    rate = np.sqrt(np.maximum(0.0, -np.asarray(margin, dtype=float)))
    bad = rate > 1e-9
    out = []
    k = 0
    while k < t.size:
        if not bad[k]:
            k += 1
            continue
        j = k
        while j + 1 < t.size and bad[j + 1]:
            j += 1
        lo, hi = max(k - 1, 0), min(j + 1, t.size - 1)
        seg_t, seg_r = t[lo:hi + 1], rate[lo:hi + 1]
        growth = float(np.exp(np.trapezoid(seg_r, seg_t))) if seg_t.size > 1 else 1.0
        out.append((float(t[k]), float(t[j]), float(rate[k:j + 1].max()), growth))
        k = j + 1
    return tuple(out)


#: The most samples of one path check (at its 0.1 s: a chain of 1e5 s, 28 h; its flight
#: could not be recorded either): a longer chain is refused before it is sampled.
MAX_PATH_SAMPLES = 1_000_000


def assess_path(vehicle: Vehicle | ModelParameters, trajectory: Trajectory, inputs: InputSet,
                *, dt: float = 0.1) -> PathAssessment:
    """Measure a timed chain's open-loop stability, out-of-span potential wrench and depth
    (module doc).

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model.
    trajectory : Trajectory
        The timed chain.
    inputs : InputSet
        The input set (its span decides what is out of span).
    dt : float
        Sampling step, s (segment ends are included).

    Returns
    -------
    PathAssessment
        The measures.

    Raises
    ------
    InputError
        A chain longer than :data:`MAX_PATH_SAMPLES` samples (a tiny speed limit).
    """
    params = parameters_of(vehicle)
    total = trajectory.duration
    if not total / dt <= MAX_PATH_SAMPLES:
        raise InputError(f"plan: expected a chain of at most {MAX_PATH_SAMPLES * dt:g} s (its "
                         f"path is checked every {dt:g} s, at most {MAX_PATH_SAMPLES:,} "
                         f"samples), found one of {total:.3g} s; raise [planner] max_speed "
                         "or max_angular_speed, or shorten the segments")
    n = max(2, int(np.ceil(total / dt)) + 1)
    t = np.unique(np.concatenate([np.linspace(0.0, total, n), trajectory.boundaries]))
    st = trajectory.sample(t)
    rots, pos = st["rotations"], st["positions"]
    mu = attitude_margin(params, rots)
    tilt = np.degrees(np.arccos(np.clip(rots[:, 2, 2], -1.0, 1.0)))
    comp = -restoring_wrench(params, rots)
    out = comp @ inputs.unattainable_projector(params.metric).T
    peak = out[np.argmax(np.abs(out), axis=0), np.arange(6)]
    impulse = np.trapezoid(out, t, axis=0) if t.size > 1 else np.zeros(6)
    # what the dropped part would do to a free body: G ẍ = −w_out (the compensation is
    # missing, so the body feels the restoring wrench's out-of-span part), in the earth
    # frame, twice integrated: D = ∫ (T − t) a(t) dt and Θ likewise for the rotation (as
    # planning.planner.DriftModel), one length with Θ weighed by ATTITUDE_LEVER
    body = -(out @ np.asarray(params.metric_inv, dtype=float).T)
    acc = np.einsum("nij,nj->ni", rots, body[:, :3])
    alpha = np.einsum("nij,nj->ni", rots, body[:, 3:])
    w = (total - t)[:, None]
    disp = np.trapezoid(w * acc, t, axis=0) if t.size > 1 else np.zeros(3)
    turn = np.trapezoid(w * alpha, t, axis=0) if t.size > 1 else np.zeros(3)
    drift = float(np.linalg.norm(np.concatenate([disp, ATTITUDE_LEVER * turn])))
    return PathAssessment(float(mu.min()), float(np.sqrt(max(0.0, -mu.min()))),
                          unstable_intervals(t, mu), float(tilt.max()), float(pos[:, 2].min()),
                          np.asarray(peak, dtype=float), np.asarray(impulse, dtype=float),
                          drift)

