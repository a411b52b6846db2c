"""Control inputs for the simulator: a body wrench as a function of time.

Every input is turned into a :class:`ControlInput`: ``wrench(t)`` gives the body
wrench (…, 6) at time t, ``breakpoints`` lists the times where it jumps (the
fixed-step integrator puts a step boundary there so that its order is not lost), and
``thrust(t)`` gives the thruster forces when the input is a thruster command.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array
from ..errors import ScheduleError

__all__ = ["ControlInput", "ThrusterLaw", "constant_wrench", "wrench_function",
           "piecewise_constant", "thruster_input", "as_control_input"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ThrusterLaw:
    """Thruster commands that the compiled stepping loop evaluates itself (no Python
    between the steps): the fixed-step simulators use it instead of the callables of the
    :class:`ControlInput` that carries it, which stay its reference (they give the
    recorded wrenches and drive the adaptive integrators).

    At a stage at time t in state (R, b, ξ) the thrusters are commanded

        u = clip(u_ff(t) + A (−K_p(t) e − K_d(t) (ξ − ξ_ref(t))), lower, upper),
        e = log(g_ref(t)⁻¹ g)            (the feedback term only with ``allocation``)

    and give f = clip(deadband(gain · u), lower, upper) (|x| < deadband → 0), so the body
    wrench is B f.  u_ff holds ``forces[k]`` on [times[k], times[k+1]).

    times : (k,) s.  forces : (k, n), or (k, N, n) per member.  thruster_matrix : B (6, n).
    lower, upper : (n,) N.  gain, deadband : (n,) or (N, n), default 1 and 0.
    allocation : (n, 6) A Π_W, or None for no feedback.  reference : a table with
    ``times`` (m,), ``rotations``, ``positions``, ``twists`` read at the nearest time
    (as :meth:`geoauv.mission.tracking.Reference.at`).  kp, kd : (6, 6), or (K, 6, 6) held
    on [gain_times[j], gain_times[j+1]).  track_deviation : also report the largest
    |b − b_ref| at the step starts (``BatchSimulationResult.max_tracking_deviation``).
    """

    times: Array
    forces: Array
    thruster_matrix: Array
    lower: Array
    upper: Array
    gain: Array | None = None
    deadband: Array | None = None
    allocation: Array | None = None
    reference: Any = None
    kp: Array | None = None
    kd: Array | None = None
    gain_times: Array | None = None
    track_deviation: bool = False


@dataclass(frozen=True)
class ControlInput:
    """A control wrench source.

    wrench : callable t → (…, 6) body wrench (N, N·m).
    breakpoints : (k,) times (s) of discontinuities.
    thrust : optional callable t → (…, n) thruster forces (N) that produced the wrench.
    description : short text for summaries.
    feedback : optional state feedback (t, R, b, ξ) → (…, 6) body wrench, added to
        ``wrench(t)`` by the simulators at every evaluation of the dynamics (R (…, 3, 3),
        b (…, 3), ξ (…, 6) the current state; a batch passes (N, …) arrays).  It must be
        continuous in the state; jumps in time belong in ``breakpoints``.  The recorded
        ``wrenches`` of a simulation include it.
    wrench_at_times : optional vectorised ``wrench``: times (k,) → (k, …, 6), equal to
        stacking ``wrench(t)``; the simulators use it to fill a block of steps at once.
    thrust_at_times : optional vectorised ``thrust``, times (k,) → (k, …, n).
    law : optional :class:`ThrusterLaw` equal to ``wrench`` (+ ``feedback``), which the
        fixed-step simulators evaluate in their compiled loop.
    """

    wrench: Callable[[float], Array]
    breakpoints: Array
    thrust: Callable[[float], Array] | None = None
    description: str = ""
    feedback: Callable[[float, Array, Array, Array], Array] | None = None
    wrench_at_times: Callable[[Array], Array] | None = None
    thrust_at_times: Callable[[Array], Array] | None = None
    law: ThrusterLaw | None = None

    def thrusts(self, times: Array) -> Array | None:
        """``thrust`` at many times, (k, …, n), or None for an input without thrusters.

        Parameters
        ----------
        times : (k,) s.

        Returns
        -------
        The stacked thruster forces (N), or None.
        """
        if self.thrust is None:
            return None
        return _at_times(self.thrust, self.thrust_at_times, times)

    def wrenches(self, times: Array) -> Array:
        """``wrench`` at many times.

        Parameters
        ----------
        times : (k,) array
            Times, s.

        Returns
        -------
        (k, …, 6) ndarray
            The wrench at each time (``wrench_at_times`` when given, else one call per time).
        """
        return _at_times(self.wrench, self.wrench_at_times, times)


def _at_times(one: Callable[[float], Array], many: Callable[[Array], Array] | None,
              times: Array) -> Array:
    """``many(times)`` when given, else ``one`` at each time, stacked (k, …)."""
    times = np.asarray(times, dtype=float)
    if many is not None:
        return np.asarray(many(times), dtype=float)
    return np.array([np.asarray(one(float(t)), dtype=float) for t in times])


def constant_wrench(wrench: Any) -> ControlInput:
    """A constant body wrench.

    Parameters
    ----------
    wrench : (6,) or (N, 6) array
        Force (N) and moment (N·m), body frame, about O_B.

    Returns
    -------
    ControlInput
        The input (no breakpoints).
    """
    w = as_array(wrench, "wrench", (*([None] * (np.ndim(wrench) - 1)), 6), error=ScheduleError)
    return ControlInput(lambda t: w, np.zeros(0), description="constant wrench",
                        wrench_at_times=lambda ts: np.broadcast_to(w, np.shape(ts) + w.shape))


def wrench_function(fn: Callable[[float], Any]) -> ControlInput:
    """A user function of time as the control wrench; assumed smooth.

    Parameters
    ----------
    fn : Callable
        t → wrench (6,) or (N, 6).

    Returns
    -------
    ControlInput
        The input (no breakpoints).
    """

    def call(t: float) -> Array:
        return np.asarray(fn(t), dtype=float)

    return ControlInput(call, np.zeros(0), description="wrench function")


def _hold(times: Array, values: Array) -> Callable[[float], Array]:
    """Sample-and-hold lookup: value k applies on [times[k], times[k+1])."""

    def at(t: float) -> Array:
        k = int(np.searchsorted(times, t, side="right")) - 1
        return values[min(max(k, 0), len(times) - 1)]

    return at


def _hold_many(times: Array, values: Array) -> Callable[[Array], Array]:
    """:func:`_hold` at many times at once, (k, …)."""

    def at(ts: Array) -> Array:
        k = np.searchsorted(times, ts, side="right") - 1
        return values[np.clip(k, 0, len(times) - 1)]

    return at


def _check_schedule(times: Any, values: Any, width: int | None, name: str
                    ) -> tuple[Array, Array]:
    t = as_array(times, f"{name}.times", (None,), error=ScheduleError)
    v = np.asarray(values, dtype=float)
    if v.ndim < 2 or v.shape[0] != t.shape[0]:
        raise ScheduleError(
            f"{name}.values: expected shape ({t.shape[0]}, …) matching times, found {v.shape}")
    if width is not None and v.shape[-1] != width:
        raise ScheduleError(
            f"{name}.values: expected {width} columns, found {v.shape[-1]}")
    if not np.all(np.isfinite(v)):
        raise ScheduleError(f"{name}.values: expected finite numbers, found NaN or inf")
    if t.size == 0:
        raise ScheduleError(f"{name}.times: expected at least one time, found none")
    if np.any(np.diff(t) <= 0):
        raise ScheduleError(f"{name}.times: expected strictly increasing times, found {t}")
    return t, v


def piecewise_constant(times: Any, values: Any) -> ControlInput:
    """Piecewise-constant wrench: ``values[k]`` (…, 6) holds on [times[k], times[k+1]).

    The last value holds after the last time (the seed's Tables 9 and 12 end with a zero
    row).  Before ``times[0]`` the first value applies.

    Parameters
    ----------
    times : (k,) array
        Strictly increasing switching times, s.
    values : (k, 6) or (k, N, 6) array
        The wrench of each step.

    Returns
    -------
    ControlInput
        The input, its breakpoints the switching times after the first.

    Raises
    ------
    ScheduleError
        Shapes that do not match, non-finite values or times not increasing.
    """
    t, v = _check_schedule(times, values, 6, "schedule")
    return ControlInput(_hold(t, v), t[1:].copy(), description=f"schedule of {len(t)} steps",
                        wrench_at_times=_hold_many(t, v))


def thruster_input(
    thruster_matrix: Array,
    thrust: Any,
    times: Any | None = None,
    *,
    limits: tuple[Array, Array] | None = None,
) -> ControlInput:
    """Thruster forces mapped to a wrench through the thruster matrix B (6, n).

    Parameters
    ----------
    thruster_matrix : (6, n) or (N, 6, n) array
        B, column k the wrench of a unit force of thruster k.
    thrust : array or Callable
        A constant (n,) / (N, n), a callable t → forces, or, with ``times``, a
        piecewise-constant schedule (k, n) / (k, N, n).
    times : (k,) array, optional
        Switching times of a schedule, s.
    limits : tuple of arrays, optional
        (min, max) forces: the forces are clipped to what the thrusters can give.

    Returns
    -------
    ControlInput
        The input; its ``thrust`` gives the (clipped) forces.
    """
    b = np.asarray(thruster_matrix, dtype=float)
    n = b.shape[-1]
    many: Callable[[Array], Array] | None = None
    if callable(thrust):
        fn: Callable[[float], Array] = lambda t: np.asarray(thrust(t), dtype=float)  # noqa: E731
        breaks = np.zeros(0)
    elif times is not None:
        tt, vv = _check_schedule(times, thrust, n, "thrust schedule")
        fn = _hold(tt, vv)
        many = _hold_many(tt, vv)
        breaks = tt[1:].copy()
    else:
        u = as_array(thrust, "thrust", (*([None] * (np.ndim(thrust) - 1)), n),
                     error=ScheduleError)
        fn = lambda t: u  # noqa: E731
        many = lambda ts: np.broadcast_to(u, np.shape(ts) + u.shape)  # noqa: E731
        breaks = np.zeros(0)
    if limits is not None:
        lo, hi = (np.asarray(x, dtype=float) for x in limits)
        raw = fn
        fn = lambda t: np.clip(raw(t), lo, hi)  # noqa: E731
        if many is not None:
            raw_many = many
            many = lambda ts: np.clip(raw_many(ts), lo, hi)  # noqa: E731

    bt = np.ascontiguousarray(np.swapaxes(b, -1, -2))

    def wrench(t: float) -> Array:
        if b.ndim == 2:         # the same product as wrench_many, to the last bit
            return np.asarray(fn(t) @ bt)
        return np.einsum("...ij,...j->...i", b, fn(t))

    wrench_many = None
    if many is not None and b.ndim == 2:
        forces = many

        def wrench_many(ts: Array) -> Array:
            return forces(ts) @ bt

    law = None
    if not callable(thrust) and b.ndim == 2:
        lo_, hi_ = ((np.full(n, -np.inf), np.full(n, np.inf)) if limits is None
                    else (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in limits))
        if times is not None:
            law = ThrusterLaw(tt, vv, b, np.array(lo_), np.array(hi_))
        else:
            law = ThrusterLaw(np.zeros(1), u[None], b, np.array(lo_), np.array(hi_))
    return ControlInput(wrench, breaks, thrust=fn, description=f"{n} thrusters",
                        wrench_at_times=wrench_many, thrust_at_times=many, law=law)


def as_control_input(value: Any) -> ControlInput:
    """The control of a simulation as a :class:`ControlInput`.

    Parameters
    ----------
    value : ControlInput, Callable, array or None
        A ControlInput (returned as it is), a callable t → wrench, a (6,)/(N, 6) constant
        wrench, or None (zero wrench).

    Returns
    -------
    ControlInput
        The input.
    """
    if value is None:
        return constant_wrench(np.zeros(6))
    if isinstance(value, ControlInput):
        return value
    if callable(value):
        return wrench_function(value)
    return constant_wrench(value)
