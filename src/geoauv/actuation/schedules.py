"""Piecewise-constant control schedules and the error that the stepping introduces.

The seed ran its planned controls as steps on a time grid (seed §5.5, Tables 9 and
12: one wrench per interval).  :func:`discretise` turns sampled values (wrenches
(n_t, 6) or thruster forces (n_t, n)) into such steps; :func:`discretisation_error`
simulates the continuous and the stepped control from the same initial state and
compares the final poses; :func:`choose_step` picks the largest step whose error stays
under a bound.

Grid: intervals [g_j, g_{j+1}) with g_j = t_0 + j·step; the last interval ends at the
last sample time and may be shorter.  The step values are read with
``geoauv.simulation.piecewise_constant`` semantics (value j holds on [g_j, g_{j+1}),
the last one after the last grid time).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float, fail
from ..errors import ScheduleError
from ..vehicle.model import Vehicle

__all__ = [
    "DEFAULT_STEP_CANDIDATES",
    "DiscretisationError",
    "StepChoice",
    "choose_step",
    "discretisation_error",
    "discretise",
]

Array = NDArray[np.float64]

#: Candidate steps (s) tried by :func:`choose_step` unless others are given.
DEFAULT_STEP_CANDIDATES = (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0)

_MODES = ("mean", "hold")


def _samples(times: Any, values: Any) -> tuple[Array, Array]:
    t = as_array(times, "times", (None,), error=ScheduleError)
    v = as_array(values, "values", error=ScheduleError)
    if v.ndim not in (1, 2) or v.shape[0] != t.shape[0]:
        fail("values", f"an array of shape ({t.shape[0]},) or ({t.shape[0]}, k) matching times",
             f"shape {v.shape}", ScheduleError)
    if t.size < 2:
        fail("times", "at least 2 sample times", t.size, ScheduleError)
    if np.any(np.diff(t) <= 0):
        fail("times", "strictly increasing times", t, ScheduleError)
    return t, v


def _grid(t0: float, t1: float, step: float) -> Array:
    """Interval edges t0, t0 + step, …, t1 (the last interval may be shorter)."""
    m = max(1, int(np.ceil((t1 - t0) / step - 1e-9)))
    edges = np.asarray(t0 + step * np.arange(m + 1), dtype=np.float64)
    edges[-1] = t1
    return edges


def _cumulative(t: Array, v: Array) -> Array:
    """∫_{t0}^{t_i} of the piecewise-linear interpolant at every sample, (n_t, k)."""
    dt = np.diff(t)[:, None]
    inc = 0.5 * (v[1:] + v[:-1]) * dt
    return np.asarray(np.vstack([np.zeros((1, v.shape[1])), np.cumsum(inc, axis=0)]),
                      dtype=np.float64)


def _integral_at(t: Array, v: Array, cum: Array, x: Array) -> Array:
    """Exact integral of the linear interpolant from t0 to each x (t0 ≤ x ≤ t_end)."""
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
    h = (x - t[i])[:, None]
    slope = (v[i + 1] - v[i]) / (t[i + 1] - t[i])[:, None]
    return cum[i] + v[i] * h + 0.5 * slope * h * h


def _interp_rows(t: Array, v: Array, x: Array) -> Array:
    return np.column_stack([np.interp(x, t, v[:, c]) for c in range(v.shape[1])])


def discretise(times: Any, values: Any, step: float, mode: str = "mean"
               ) -> tuple[Array, Array]:
    """Piecewise-constant steps of sampled values.

    Parameters
    ----------
    times : (n_t,) s, strictly increasing sample times.
    values : (n_t,) or (n_t, k) samples, e.g. wrenches (n_t, 6) in N, N·m or thruster
        forces (n_t, n) in N; linear between samples.
    step : s, > 0, the step length.
    mode : "mean" — each step is the mean of the (linearly interpolated) values over its
        interval (exact integral of the interpolant / interval length), so the impulse
        ∫ w dt is preserved on every interval; "hold" — sample-and-hold of the value at
        each interval's start.

    Returns
    -------
    grid_times : (m,) s, the interval starts (m = ⌈(t_end − t_0)/step⌉).
    step_values : (m,) or (m, k), the value on each interval (same units as values).
    """
    t, v = _samples(times, values)
    step = as_float(step, "step", minimum=0.0, strict_minimum=True, error=ScheduleError)
    if mode not in _MODES:
        fail("mode", "'mean' or 'hold'", mode, ScheduleError)
    flat = v.ndim == 1
    v2 = v[:, None] if flat else v
    edges = _grid(float(t[0]), float(t[-1]), step)
    if mode == "hold":
        out = _interp_rows(t, v2, edges[:-1])
    else:
        cum = _cumulative(t, v2)
        integral = _integral_at(t, v2, cum, edges)
        out = np.diff(integral, axis=0) / np.diff(edges)[:, None]
    return edges[:-1].copy(), (out[:, 0] if flat else out)


# ---------------------------------------------------------------------------
# error of the stepping, by simulation
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class DiscretisationError:
    """Final-pose difference between a continuous control and its steps.

    step : s.  mode : "mean" or "hold".
    position_error : m, ‖b_stepped − b_continuous‖ at the final time.
    attitude_error_deg : deg, rotation angle of R_continuousᵀ R_stepped.
    goal_position_error, goal_attitude_error_deg : (continuous, stepped) errors against
        the goal pose, or None without a goal.
    grid_times, step_values : the schedule simulated ((m,), (m, 6)).
    continuous, stepped : the two SimulationResults.
    Errors are inf when either simulation did not succeed.
    """

    step: float
    mode: str
    position_error: float
    attitude_error_deg: float
    goal_position_error: tuple[float, float] | None
    goal_attitude_error_deg: tuple[float, float] | None
    grid_times: Array
    step_values: Array
    continuous: Any
    stepped: Any

    def within(self, bound_position: float, bound_attitude_deg: float) -> bool:
        """Both errors at most the bounds (m, deg)."""
        return bool(self.position_error <= bound_position
                    and self.attitude_error_deg <= bound_attitude_deg)

    def to_json(self) -> dict[str, Any]:
        """Summary (no trajectories) as a JSON-ready dict."""
        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        out: dict[str, Any] = {
            "step": self.step,
            "mode": self.mode,
            "steps": int(self.grid_times.size),
            "position_error": num(self.position_error),
            "attitude_error_deg": num(self.attitude_error_deg),
            "continuous_status": self.continuous.status,
            "stepped_status": self.stepped.status,
        }
        if self.goal_position_error is not None and self.goal_attitude_error_deg is not None:
            out["goal"] = {
                "continuous": {"position_error": num(self.goal_position_error[0]),
                               "attitude_error_deg": num(self.goal_attitude_error_deg[0])},
                "stepped": {"position_error": num(self.goal_position_error[1]),
                            "attitude_error_deg": num(self.goal_attitude_error_deg[1])},
            }
        return out


def _angle_deg(ra: Array, rb: Array) -> float:
    """Rotation angle (deg) of raᵀ rb."""
    from ..geometry.so3 import rotation_angle

    return float(np.degrees(rotation_angle(ra, rb)))


def _goal(goal: Any) -> tuple[Array, Array] | None:
    if goal is None:
        return None
    if not isinstance(goal, Sequence | tuple) or len(goal) != 2:
        fail("goal", "a pose (R (3, 3), b (3,))", goal)
    r = as_array(goal[0], "goal.rotation", (3, 3))
    b = as_array(goal[1], "goal.position", (3,))
    return r, b


def _simulate_continuous(vehicle: Vehicle, t: Array, w: Array, *, initial_pose: Any,
                         initial_twist: Any, dt: float, method: str) -> Any:
    from ..simulation import simulate, wrench_function

    def fn(time: float) -> Array:
        return _interp_rows(t, w, np.array([time]))[0]

    ctl = dataclasses.replace(wrench_function(fn), breakpoints=t[1:-1].copy(),
                              description="continuous wrench (linear between samples)")
    return simulate(vehicle, float(t[-1] - t[0]), ctl, initial_pose=initial_pose,
                    initial_twist=initial_twist, dt=dt, method=method, t0=float(t[0]))


def _compare(vehicle: Vehicle, t: Array, w: Array, step: float, mode: str, continuous: Any,
             goal: tuple[Array, Array] | None, *, initial_pose: Any, initial_twist: Any,
             dt: float, method: str) -> DiscretisationError:
    from ..simulation import piecewise_constant, simulate

    grid, values = discretise(t, w, step, mode)
    stepped = simulate(vehicle, float(t[-1] - t[0]), piecewise_constant(grid, values),
                       initial_pose=initial_pose, initial_twist=initial_twist, dt=dt,
                       method=method, t0=float(t[0]))
    ok = continuous.success and stepped.success
    inf = float("inf")
    if ok:
        pos = float(np.linalg.norm(stepped.positions[-1] - continuous.positions[-1]))
        att = _angle_deg(continuous.rotations[-1], stepped.rotations[-1])
    else:
        pos, att = inf, inf
    gp: tuple[float, float] | None = None
    ga: tuple[float, float] | None = None
    if goal is not None:
        rg, bg = goal
        gp_list, ga_list = [], []
        for run in (continuous, stepped):
            if run.success:
                gp_list.append(float(np.linalg.norm(run.positions[-1] - bg)))
                ga_list.append(_angle_deg(rg, run.rotations[-1]))
            else:
                gp_list.append(inf)
                ga_list.append(inf)
        gp = (gp_list[0], gp_list[1])
        ga = (ga_list[0], ga_list[1])
    return DiscretisationError(step, mode, pos, att, gp, ga, grid, values, continuous, stepped)


def _wrench_samples(times: Any, continuous_wrench: Any) -> tuple[Array, Array]:
    t, w = _samples(times, continuous_wrench)
    if w.ndim != 2 or w.shape[1] != 6:
        fail("continuous_wrench", f"an array of shape ({t.size}, 6)", f"shape {w.shape}",
             ScheduleError)
    return t, w


def discretisation_error(
    vehicle: Vehicle,
    times: Any,
    continuous_wrench: Any,
    step: float,
    mode: str = "mean",
    initial_pose: tuple[Any, Any] | None = None,
    initial_twist: Any = None,
    goal: tuple[Any, Any] | None = None,
    *,
    dt: float = 0.01,
    method: str = "rkmk4",
) -> DiscretisationError:
    """Simulate a sampled wrench and its piecewise-constant steps; compare final poses.

    Parameters
    ----------
    vehicle : the vehicle.
    times : (n_t,) s, strictly increasing; the run goes from times[0] to times[-1].
    continuous_wrench : (n_t, 6) body wrench samples (N, N·m), applied linearly
        interpolated between samples (a ``wrench_function`` whose breakpoints are the
        sample times).
    step : s, step of the schedule.  mode : "mean" or "hold" (:func:`discretise`).
    initial_pose : (R (3, 3), b (3,) m), default identity at the origin.
    initial_twist : (6,) body twist, default rest.
    goal : optional goal pose (R (3, 3), b (3,) m); both runs are compared with it too.
    dt, method : simulator step (s) and method (``geoauv.simulation.simulate``).

    Returns
    -------
    DiscretisationError
        ``position_error`` (m) and ``attitude_error_deg`` (deg) stepped vs continuous,
        and the errors of each run against the goal.
    """
    t, w = _wrench_samples(times, continuous_wrench)
    step = as_float(step, "step", minimum=0.0, strict_minimum=True, error=ScheduleError)
    if mode not in _MODES:
        fail("mode", "'mean' or 'hold'", mode, ScheduleError)
    g = _goal(goal)
    cont = _simulate_continuous(vehicle, t, w, initial_pose=initial_pose,
                                initial_twist=initial_twist, dt=dt, method=method)
    return _compare(vehicle, t, w, step, mode, cont, g, initial_pose=initial_pose,
                    initial_twist=initial_twist, dt=dt, method=method)


@dataclass(frozen=True)
class StepChoice:
    """Outcome of :func:`choose_step`.

    step : s, the largest candidate within both bounds, or None if none is.
    error : the :class:`DiscretisationError` of that step (None if none).
    candidates : the steps tried, ascending.  errors : one DiscretisationError each.
    bound_position : m.  bound_attitude_deg : deg.  mode : "mean" or "hold".
    """

    step: float | None
    error: DiscretisationError | None
    candidates: tuple[float, ...]
    errors: tuple[DiscretisationError, ...]
    bound_position: float
    bound_attitude_deg: float
    mode: str

    @property
    def feasible(self) -> bool:
        return self.step is not None

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "mode": self.mode,
            "bound_position": self.bound_position,
            "bound_attitude_deg": self.bound_attitude_deg,
            "candidates": [e.to_json() for e in self.errors],
        }


def choose_step(
    vehicle: Vehicle,
    times: Any,
    continuous_wrench: Any,
    *,
    bound_position: float,
    bound_attitude_deg: float,
    candidates: Sequence[float] = DEFAULT_STEP_CANDIDATES,
    mode: str = "mean",
    initial_pose: tuple[Any, Any] | None = None,
    initial_twist: Any = None,
    goal: tuple[Any, Any] | None = None,
    dt: float = 0.01,
    method: str = "rkmk4",
) -> StepChoice:
    """The largest candidate step whose simulated discretisation error is within bounds.

    Every candidate is simulated (the error need not grow monotonically with the step)
    against one simulation of the continuous control; the largest step with
    ``position_error ≤ bound_position`` (m) and ``attitude_error_deg ≤
    bound_attitude_deg`` (deg) is chosen.  Other parameters are those of
    :func:`discretisation_error`.

    Returns
    -------
    StepChoice
        ``step`` (s) or None when no candidate meets the bounds, with every
        candidate's errors.
    """
    t, w = _wrench_samples(times, continuous_wrench)
    bp = as_float(bound_position, "bound_position", minimum=0.0)
    ba = as_float(bound_attitude_deg, "bound_attitude_deg", minimum=0.0)
    if mode not in _MODES:
        fail("mode", "'mean' or 'hold'", mode, ScheduleError)
    steps = sorted({as_float(c, "candidates", minimum=0.0, strict_minimum=True)
                    for c in candidates})
    if not steps:
        fail("candidates", "at least one step", list(candidates))
    g = _goal(goal)
    cont = _simulate_continuous(vehicle, t, w, initial_pose=initial_pose,
                                initial_twist=initial_twist, dt=dt, method=method)
    errors = tuple(_compare(vehicle, t, w, s, mode, cont, g, initial_pose=initial_pose,
                            initial_twist=initial_twist, dt=dt, method=method)
                   for s in steps)
    good = [e for e in errors if e.within(bp, ba)]
    best = good[-1] if good else None
    return StepChoice(None if best is None else best.step, best, tuple(steps), errors, bp, ba,
                      mode)
