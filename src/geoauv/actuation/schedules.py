"""Piecewise-constant control schedules.

The seed ran its planned controls as steps on a time grid (seed §5.5, Tables 9 and
12: one wrench per interval).  :func:`discretise` turns sampled values (wrenches
(n_t, 6) or thruster forces (n_t, n)) into such steps.  How much the stepping changes
the flight is measured on the simulator, above this layer
(:mod:`geoauv.mission.stepping`: ``discretisation_error``, ``choose_step``).

Grid: intervals [g_j, g_{j+1}) with g_j = t_0 + j·step; the last interval ends at the
last sample time and may be shorter.  The step values are read with
``geoauv.simulation.piecewise_constant`` semantics (value j holds on [g_j, g_{j+1}),
the last one after the last grid time).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float, fail
from ..errors import ScheduleError

__all__ = [
    "STEP_MODES",
    "check_samples",
    "discretise",
    "interpolate_rows",
]

Array = NDArray[np.float64]

#: How :func:`discretise` forms a step: the interval's mean, or sample-and-hold.
STEP_MODES = ("mean", "hold")


def check_samples(times: Any, values: Any, name: str = "values") -> tuple[Array, Array]:
    """Validated samples: at least two strictly increasing times and matching values.

    Parameters
    ----------
    times : (n_t,) s.
    values : (n_t,) or (n_t, k) samples.
    name : the field named in the error for ``values``.

    Returns
    -------
    times : (n_t,) float array.
    values : (n_t,) or (n_t, k) float array.

    Raises
    ------
    ScheduleError
        Naming the field, what was expected and what was found.
    """
    t = as_array(times, "times", (None,), error=ScheduleError)
    v = as_array(values, name, error=ScheduleError)
    if v.ndim not in (1, 2) or v.shape[0] != t.shape[0]:
        fail(name, f"an array of shape ({t.shape[0]},) or ({t.shape[0]}, k) matching times",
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


def interpolate_rows(t: Array, v: Array, x: Array) -> Array:
    """Every column of v (n_t, k), linear in t (n_t,), at the times x (m,): (m, k).

    Parameters
    ----------
    t : (n_t,) increasing sample times.
    v : (n_t, k) samples.
    x : (m,) query times (held at the ends outside [t_0, t_end]).

    Returns
    -------
    (m, k) array
    """
    return np.column_stack([np.interp(x, t, v[:, c]) for c in range(v.shape[1])])


def discretise(times: Any, values: Any, step: float, mode: str = "mean",
               breaks: Any = None) -> tuple[Array, Array]:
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
    breaks : (b,) s, optional
        Times where a step must start (e.g. segment boundaries, where the control jumps):
        the grid restarts at every break, so each stretch between breaks has its own
        steps, the last one possibly shorter (one shorter than 10⁻⁹ step is merged
        into the next), as :func:`geoauv.planning.controls.control_grid` samples.

    Returns
    -------
    grid_times : (m,) s, the interval starts (m = ⌈(t_end − t_0)/step⌉ without breaks).
    step_values : (m,) or (m, k), the value on each interval (same units as values).
    """
    t, v = check_samples(times, values)
    step = as_float(step, "step", minimum=0.0, strict_minimum=True, error=ScheduleError)
    if mode not in STEP_MODES:
        fail("mode", "'mean' or 'hold'", mode, ScheduleError)
    flat = v.ndim == 1
    v2 = v[:, None] if flat else v
    edges = _grid(float(t[0]), float(t[-1]), step)
    if breaks is not None:
        b = np.asarray(breaks, dtype=float).ravel()
        cuts = np.unique(np.concatenate([[t[0]], b[(b > t[0]) & (b < t[-1])], [t[-1]]]))
        edges = np.unique(np.concatenate([_grid(float(a), float(c), step)
                                          for a, c in zip(cuts[:-1], cuts[1:], strict=True)]))
        keep = np.concatenate([np.diff(edges) > 1e-9 * step, [True]])
        keep[0] = True
        edges = edges[keep]
    if mode == "hold":
        out = interpolate_rows(t, v2, edges[:-1])
    else:
        cum = _cumulative(t, v2)
        integral = _integral_at(t, v2, cum, edges)
        out = np.diff(integral, axis=0) / np.diff(edges)[:, None]
    return edges[:-1].copy(), (out[:, 0] if flat else out)
