"""Rest-to-rest time scalings s(t) of a kinematic motion (seed Definition 4.3, §5.5).

A time scaling takes s from 0 to S on [0, T] with zero speed at both ends
(s(0) = 0, s(T) = S, ṡ(0) = ṡ(T) = 0, ṡ > 0 inside), so that the reparametrised
integral curve of a decoupling field starts and ends at rest.

* ``cubic``: s = S(3u² − 2u³), u = t/T — the seed's Mission 1,
  τ′(t) = 15t(8 − t)/512 for S = 2.5 m, T = 8 s.
* ``quintic``: s = S(10u³ − 15u⁴ + 6u⁵), zero acceleration at both ends too — the
  seed's pitch, τθ(t) = πt³(6t² − 75t + 250)/18750 for S = π/6, T = 5 s.
* ``custom``: any user function with its derivatives (checked against the boundary
  conditions).

Durations are given, or derived from a peak speed or a peak acceleration limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_float
from ..errors import InputError

__all__ = ["TimeScaling", "cubic", "quintic", "custom", "scaling_for", "SCALINGS",
           "duration_for_limits"]

Array = NDArray[np.float64]

#: Peak speed and peak acceleration of the unit polynomial scalings, in units of
#: S/T and S/T²: cubic 3/2 and 6; quintic 15/8 and 10/√3.
_PEAKS = {"cubic": (1.5, 6.0), "quintic": (15.0 / 8.0, 10.0 / np.sqrt(3.0))}


@dataclass(frozen=True)
class TimeScaling:
    """s(t) on [0, T] from 0 to S (SI: s; S in the unit of the motion's parameter).

    ``s``, ``ds``, ``dds`` evaluate position, speed and acceleration, vectorised over t;
    outside [0, T] the scaling is held (s = 0 before, S after, zero derivatives).
    """

    kind: str
    displacement: float
    duration: float
    _s: Callable[[Array], Array]
    _ds: Callable[[Array], Array]
    _dds: Callable[[Array], Array]

    def _clip(self, t: Any) -> tuple[Array, Array]:
        t = np.asarray(t, dtype=float)
        inside = (t >= 0.0) & (t <= self.duration)
        return np.clip(t, 0.0, self.duration), inside

    def s(self, t: Any) -> Array:
        """s(t), vectorised (0 before the start, S after the end).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        tc, _ = self._clip(t)
        return np.asarray(self._s(tc), dtype=float)

    def ds(self, t: Any) -> Array:
        """ṡ(t), vectorised (0 outside [0, T]).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        tc, inside = self._clip(t)
        return np.where(inside, self._ds(tc), 0.0)

    def dds(self, t: Any) -> Array:
        """s̈(t), vectorised (0 outside [0, T]).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        tc, inside = self._clip(t)
        return np.where(inside, self._dds(tc), 0.0)

    @property
    def peak_speed(self) -> float:
        """Largest |ṡ| on [0, T] (2001 samples)."""
        t = np.linspace(0.0, self.duration, 2001)
        return float(np.max(np.abs(self.ds(t))))

    @property
    def peak_acceleration(self) -> float:
        """Largest |s̈| on [0, T] (2001 samples)."""
        t = np.linspace(0.0, self.duration, 2001)
        return float(np.max(np.abs(self.dds(t))))

    @property
    def mean_speed(self) -> float:
        """S / T."""
        return self.displacement / self.duration


def _check(displacement: float, duration: float) -> tuple[float, float]:
    s = as_float(displacement, "displacement", minimum=0.0)
    t = as_float(duration, "duration", minimum=0.0, strict_minimum=True)
    return s, t


def cubic(displacement: float, duration: float) -> TimeScaling:
    """s = S(3u² − 2u³), u = t/T (zero speed at the ends).

    Parameters
    ----------
    displacement : S, in the unit of the motion's parameter (≥ 0).
    duration : T, s (> 0).

    Returns
    -------
    TimeScaling
    """
    S, T = _check(displacement, duration)
    return TimeScaling(
        "cubic", S, T,
        lambda t: S * (3 * (t / T) ** 2 - 2 * (t / T) ** 3),
        lambda t: 6 * S / T * ((t / T) - (t / T) ** 2),
        lambda t: 6 * S / T**2 * (1 - 2 * (t / T)),
    )


def quintic(displacement: float, duration: float) -> TimeScaling:
    """s = S(10u³ − 15u⁴ + 6u⁵) (zero speed and acceleration at the ends).

    Parameters
    ----------
    displacement : S, in the unit of the motion's parameter (≥ 0).
    duration : T, s (> 0).

    Returns
    -------
    TimeScaling
    """
    S, T = _check(displacement, duration)
    return TimeScaling(
        "quintic", S, T,
        lambda t: S * (10 * (t / T) ** 3 - 15 * (t / T) ** 4 + 6 * (t / T) ** 5),
        lambda t: 30 * S / T * ((t / T) ** 2 - 2 * (t / T) ** 3 + (t / T) ** 4),
        lambda t: 60 * S / T**2 * ((t / T) - 3 * (t / T) ** 2 + 2 * (t / T) ** 3),
    )


def custom(s: Callable[[Array], Array], ds: Callable[[Array], Array],
           dds: Callable[[Array], Array], duration: float, *, tol: float = 1e-9
           ) -> TimeScaling:
    """A user scaling with its derivatives; checks s(0) = 0, ṡ(0) = ṡ(T) = 0, ṡ ≥ 0
    and that ds and dds are the derivatives of s (central differences).

    Parameters
    ----------
    s, ds, dds : vectorised callables t ↦ s(t), ṡ(t), s̈(t) on [0, T].
    duration : T, s (> 0).
    tol : relative tolerance of the boundary conditions.

    Returns
    -------
    TimeScaling
        kind "custom", S = s(T).

    Raises
    ------
    InputError
        When a condition fails.
    """
    T = as_float(duration, "duration", minimum=0.0, strict_minimum=True)
    t = np.linspace(0.0, T, 401)
    sv, dv, ddv = (np.asarray(f(t), dtype=float) for f in (s, ds, dds))
    S = float(sv[-1])
    scale = max(1.0, abs(S))
    if abs(sv[0]) > tol * scale or abs(dv[0]) > tol * scale / T or abs(dv[-1]) > tol * scale / T:
        raise InputError("scaling: expected s(0) = 0 and zero speed at both ends, found "
                         f"s(0) = {sv[0]:.3g}, s'(0) = {dv[0]:.3g}, s'(T) = {dv[-1]:.3g}")
    if np.any(dv < -tol * scale / T) or S <= 0:
        raise InputError("scaling: expected a non-decreasing s(t) with s(T) > 0")
    h = T * 1e-6
    mid = t[1:-1]
    fd = (np.asarray(s(mid + h)) - np.asarray(s(mid - h))) / (2 * h)
    fdd = (np.asarray(ds(mid + h)) - np.asarray(ds(mid - h))) / (2 * h)
    if (np.max(np.abs(fd - dv[1:-1])) > 1e-5 * scale / T
            or np.max(np.abs(fdd - ddv[1:-1])) > 1e-4 * scale / T**2):
        raise InputError("scaling: expected ds and dds to be the derivatives of s, found a "
                         "mismatch")
    return TimeScaling("custom", S, T, s, ds, dds)


SCALINGS: dict[str, Callable[[float, float], TimeScaling]] = {"cubic": cubic,
                                                              "quintic": quintic}


def duration_for_limits(kind: str, displacement: float, *, max_speed: float | None = None,
                        max_acceleration: float | None = None) -> float:
    """Shortest duration of a ``kind`` scaling whose peak speed and acceleration respect
    the limits.

    Parameters
    ----------
    kind : "cubic" or "quintic".
    displacement : S, in the unit of the motion's parameter.
    max_speed : peak speed limit, S-units per s (optional).
    max_acceleration : peak acceleration limit, S-units per s² (optional; at least
        one of the two).

    Returns
    -------
    float
        T, s.
    """
    if kind not in _PEAKS:
        raise InputError(f"scaling: expected one of {sorted(_PEAKS)}, found {kind!r}")
    if max_speed is None and max_acceleration is None:
        raise InputError("limits: expected max_speed or max_acceleration, found neither")
    v_peak, a_peak = _PEAKS[kind]
    S = abs(float(displacement))
    t = 0.0
    if max_speed is not None:
        t = max(t, v_peak * S / as_float(max_speed, "max_speed", minimum=0.0,
                                         strict_minimum=True))
    if max_acceleration is not None:
        t = max(t, float(np.sqrt(a_peak * S / as_float(max_acceleration, "max_acceleration",
                                                         minimum=0.0, strict_minimum=True))))
    return t


def scaling_for(kind: str, displacement: float, duration: float) -> TimeScaling:
    """A named polynomial scaling.

    Parameters
    ----------
    kind : a key of :data:`SCALINGS` ("cubic", "quintic").
    displacement : S.
    duration : T, s.

    Returns
    -------
    TimeScaling
    """
    try:
        return SCALINGS[kind](displacement, duration)
    except KeyError:
        raise InputError(f"scaling: expected one of {sorted(SCALINGS)}, found {kind!r}") from None
