"""Actuation effort: the thrust-squared integral and, given a power model, energy.

∫ Σ_k u_k(t)² dt (N²·s) is the usual effort measure of a thrust schedule (it is what
the minimum-norm allocation minimises sample by sample).  Electrical energy needs a
power model P(u) in W for each thruster; no preset has one, so it is an argument: a
callable, or polynomial coefficients of P(|u|) (one polynomial for every thruster, or
one per thruster).

Two readings of the samples (``hold``):

* ``hold=False`` (default): samples of a continuous signal, integrated by the
  trapezoid rule.
* ``hold=True``: a piecewise-constant schedule, value k held on [t_k, t_{k+1}); the
  last value is held until ``end`` (default: the last time, i.e. it contributes 0).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float, fail
from ..errors import ScheduleError

__all__ = ["EnergyReport", "actuation_energy", "thrust_squared_integral"]

Array = NDArray[np.float64]

PowerModel = Callable[[Array], Any] | Sequence[float] | Sequence[Sequence[float]]


def _check(times: Any, forces: Any) -> tuple[Array, Array]:
    t = as_array(times, "times", (None,), error=ScheduleError)
    u = as_array(forces, "forces", error=ScheduleError)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape[0] != t.size:
        fail("forces", f"an array of shape ({t.size}, n) matching times", f"shape {u.shape}",
             ScheduleError)
    if t.size == 0:
        fail("times", "at least one time", "none", ScheduleError)
    if np.any(np.diff(t) <= 0):
        fail("times", "strictly increasing times", t, ScheduleError)
    return t, u


def _integrate(t: Array, y: Array, hold: bool, end: float | None) -> Array:
    """Column integrals of y (n_t, n) over t."""
    if hold:
        stops = np.append(t[1:], t[-1] if end is None else end)
        return np.asarray(np.sum(y * (stops - t)[:, None], axis=0), dtype=float)
    if t.size < 2:
        return np.zeros(y.shape[1])
    dt = np.diff(t)[:, None]
    return np.asarray(np.sum(0.5 * (y[1:] + y[:-1]) * dt, axis=0), dtype=float)


def _end(t: Array, end: float | None, hold: bool) -> float | None:
    if end is None:
        return None
    e = as_float(end, "end", error=ScheduleError)
    if not hold:
        fail("end", "no end time for sampled (hold=False) forces", e, ScheduleError)
    if e < t[-1]:
        fail("end", f"a time >= the last sample {t[-1]:g} s", e, ScheduleError)
    return e


def thrust_squared_integral(times: Any, forces: Any, *, hold: bool = False,
                            end: float | None = None) -> tuple[Array, float]:
    """∫ u_k² dt per thruster and summed.

    Parameters
    ----------
    times : (n_t,) s, strictly increasing.
    forces : (n_t, n) or (n_t,) thruster forces, N.
    hold : read the forces as a piecewise-constant schedule (see the module docstring).
    end : s, end of the last held value (hold=True only).

    Returns
    -------
    per_thruster : (n,) N²·s.
    total : N²·s, the sum over thrusters.
    """
    t, u = _check(times, forces)
    per = _integrate(t, u * u, hold, _end(t, end, hold))
    return per, float(per.sum())


def _power_function(power: PowerModel, n: int) -> Callable[[Array], Array]:
    if callable(power):
        fn = power

        def call(u: Array) -> Array:
            p = np.asarray(fn(u), dtype=float)
            if p.shape != u.shape:
                fail("power", f"a callable returning watts of shape {u.shape}",
                     f"shape {p.shape}", ScheduleError)
            return p

        return call
    seq = list(power)
    if not seq:
        fail("power", "polynomial coefficients of P(|u|) in W", seq, ScheduleError)
    if all(isinstance(c, int | float | np.integer | np.floating) for c in seq):
        coef = np.tile(as_array(seq, "power", (None,), error=ScheduleError), (n, 1))
        polys = [coef[k] for k in range(n)]
    else:
        if len(seq) != n:
            fail("power", f"one coefficient list per thruster ({n})", f"{len(seq)} lists",
                 ScheduleError)
        polys = [as_array(c, f"power[{k}]", (None,), error=ScheduleError)
                 for k, c in enumerate(seq)]

    def poly(u: Array) -> Array:
        a = np.abs(u)
        return np.column_stack([np.polynomial.polynomial.polyval(a[:, k], polys[k])
                                for k in range(n)])

    return poly


@dataclass(frozen=True)
class EnergyReport:
    """Effort of a thrust schedule.

    thrust_squared : (n,) N²·s per thruster.  total_thrust_squared : N²·s.
    energy_wh : (n,) Wh per thruster, or None without a power model.
    total_energy_wh : Wh, or None.
    duration : s covered.  hold : how the samples were read.
    """

    thrust_squared: Array
    total_thrust_squared: float
    energy_wh: Array | None
    total_energy_wh: float | None
    duration: float
    hold: bool

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (units in the key names).

        Returns
        -------
        dict
        """
        return {
            "thrust_squared_N2s": self.thrust_squared.tolist(),
            "total_thrust_squared_N2s": self.total_thrust_squared,
            "energy_Wh": None if self.energy_wh is None else self.energy_wh.tolist(),
            "total_energy_Wh": self.total_energy_wh,
            "duration_s": self.duration,
            "hold": self.hold,
        }


def actuation_energy(
    times: Any,
    forces: Any,
    *,
    power: PowerModel | None = None,
    hold: bool = False,
    end: float | None = None,
) -> EnergyReport:
    """Thrust-squared integral and, with a power model, energy of a thrust schedule.

    Parameters
    ----------
    times : (n_t,) s.
    forces : (n_t, n) N (e.g. ``Allocation.forces``).
    power : None, a callable forces (n_t, n) N → power (n_t, n) W, a sequence of
        coefficients c_j of P(|u|) = Σ c_j |u|^j W shared by every thruster, or a
        sequence of n such sequences.
    hold, end : how the samples are read (module docstring).

    Returns
    -------
    EnergyReport
        ``thrust_squared`` (n,) N²·s and total; ``energy_wh`` (n,) Wh and total when a
        power model is given (energy = ∫ P dt / 3600).
    """
    t, u = _check(times, forces)
    stop = _end(t, end, hold)
    per = _integrate(t, u * u, hold, stop)
    duration = float((t[-1] if stop is None else stop) - t[0])
    e_wh: Array | None = None
    total: float | None = None
    if power is not None:
        p = _power_function(power, u.shape[1])(u)
        if not np.all(np.isfinite(p)):
            fail("power", "finite watts", "NaN or inf", ScheduleError)
        e_wh = _integrate(t, p, hold, stop) / 3600.0
        total = float(e_wh.sum())
    return EnergyReport(per, float(per.sum()), e_wh, total, duration, hold)
