"""Thrust ↔ command conversion of one thruster, and PWM for ArduSub.

A :class:`~geoauv.vehicle.model.CommandMap` relates a thruster's command (volts for
ODIN, a normalised input for the T200) to its thrust (N):

* ``kind = "table"``: piecewise linear through the samples (``numpy.interp``); the
  commands are strictly increasing and the thrust is non-decreasing.
* ``kind = "polynomial"``: thrust = Σ c_k u^k, non-decreasing on ``command_range``.

Forward map (:func:`command_to_thrust`): the command is clipped to
``command_range`` (the hardware saturates), the map is evaluated, and inside the
open ``deadband`` interval (lo, hi) the thrust is 0.

Inverse map (:func:`thrust_to_command`): the thrust is clipped to the map's thrust
range [F(range lo), F(range hi)] (flagged in :func:`thrust_to_command_detail`), and the
command is found monotonically — tables exactly (piecewise-linear inverse), polynomials
by vectorised bisection to machine precision (|F(u) − f| ≲ 1e-12 N).  Where several
commands give the same thrust (a flat part of a table, e.g. a deadband written into
the table, or a plateau at the end) the one **nearest to zero** is returned, so thrust 0
inside a flat deadband maps to command 0.  The ``deadband`` field is skipped by the
inverse: thrust 0 maps to command 0, and a nonzero thrust smaller in magnitude than
the thrust at the deadband's edge (which the thruster cannot give) maps to the edge
command (flagged as ``gap``; the thrust actually produced is the edge thrust).

ArduSub (BlueROV2) outputs are PWM pulse widths: :func:`pwm_from_normalised` maps a
normalised input u ∈ [−1, 1] to 1500 µs + 400 µs·u, limited to 1100–1900 µs.  That is
ArduSub's ``AP_Motors6DOF::calc_thrust_to_pwm`` (``1500 + thrust_in * 400`` constrained
to the radio min/max, ArduPilot ``libraries/AP_Motors/AP_Motors6DOF.cpp``).

ArduSub motor order (frame "vectored6dof", BlueROV2 Heavy)
----------------------------------------------------------
``ARDUSUB_VECTORED6DOF_FACTORS`` copies the thrust factors of ``SUB_FRAME_VECTORED_6DOF``
from ``AP_Motors6DOF::setup_motors`` (ArduPilot ``libraries/AP_Motors/AP_Motors6DOF.cpp``,
columns roll, pitch, yaw, throttle, forward, lateral).  Blue Robotics state that
ArduSub's frame factors are written for a positive input pushing along the thruster's
own forward direction, with a negative factor when that direction points against the
vehicle axis (Blue Robotics forum, thread "BlueROV2 Heavy 6-DOF model",
https://discuss.bluerobotics.com/t/bluerov2-heavy-6-dof-model/13065/4), and the
per-motor parameters ``MOTn_DIRECTION`` (±1) reverse an output in software.

What is **not** sourced here, and is an assumption of this module: the sign conventions
of the factor axes.  They are read with ArduPilot's usual body frame (x forward, y
right, z down; roll, pitch, yaw right-handed about those axes) and with *throttle
positive = up* (−z).  Under that reading the factors imply, for a positive motor input,

===== ============ ======================================= ==========================
motor position     force direction (body, NED)             preset thruster, sign
===== ============ ======================================= ==========================
1     front right  (−1, +1, 0)/√2  (backward, starboard)   T1, −1
2     front left   (−1, −1, 0)/√2                          T2, −1
3     rear right   (+1, +1, 0)/√2                          T3, −1
4     rear left    (+1, −1, 0)/√2                          T4, −1
5     front right  (0, 0, +1) (down)                       T5, −1
6     front left   (0, 0, +1)                              T6, −1
7     rear right   (0, 0, +1)                              T7, −1
8     rear left    (0, 0, +1)                              T8, −1
===== ============ ======================================= ==========================

and, comparing sign patterns with the columns of the ``bluerov2-heavy`` preset's
thruster matrix (:func:`derive_ardusub_mapping` does this), ArduSub motor k is preset
thruster Tk with the opposite sense: ArduSub input = −(preset normalised command).
The sign is applied to the normalised command, which is exact for the preset's odd
T200 polynomial; for an asymmetric map give the command map in the motor's own sense.
The table :data:`ARDUSUB_VECTORED6DOF` is therefore a documented default, not a
verified fact about any particular vehicle: the positions, prop handedness and
``MOTn_DIRECTION`` of a real BlueROV2 Heavy must be checked (e.g. with ArduSub's motor
test) and the mapping overridden (``mapping=`` arguments) when they differ.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float, fail
from ..errors import InputError
from ..vehicle.model import CommandMap, Vehicle

__all__ = [
    "ARDUSUB_NEUTRAL_US",
    "ARDUSUB_PWM_RANGE_US",
    "ARDUSUB_US_PER_UNIT",
    "ARDUSUB_VECTORED6DOF",
    "ARDUSUB_VECTORED6DOF_FACTORS",
    "ArduSubMotor",
    "CommandConversion",
    "ardusub_pwm",
    "command_to_thrust",
    "derive_ardusub_mapping",
    "normalised_from_pwm",
    "pwm_from_normalised",
    "thrust_range",
    "thrust_to_command",
    "thrust_to_command_detail",
]

Array = NDArray[np.float64]

#: ArduSub neutral pulse width, µs (AP_Motors6DOF: output 1500 when disarmed).
ARDUSUB_NEUTRAL_US = 1500.0
#: µs per unit of normalised input (AP_Motors6DOF::calc_thrust_to_pwm: 1500 + 400 u).
ARDUSUB_US_PER_UNIT = 400.0
#: Default output limits, µs (ArduSub's motor output range 1100–1900 µs).
ARDUSUB_PWM_RANGE_US = (1100.0, 1900.0)


# ---------------------------------------------------------------------------
# preparation (validated, cached per CommandMap)
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Prepared:
    kind: str
    lo: float                 # command range
    hi: float
    f_lo: float               # thrust at the range ends
    f_hi: float
    knots_u: Array            # table knots restricted to the range (tables only)
    knots_f: Array
    coefficients: Array       # increasing powers (polynomials only)
    db_lo: float
    db_hi: float

    @property
    def has_deadband(self) -> bool:
        return self.db_lo < self.db_hi

    def raw(self, u: Array) -> Array:
        """The map without the deadband, u already inside the range."""
        if self.kind == "table":
            return np.interp(u, self.knots_u, self.knots_f)
        return np.asarray(np.polynomial.polynomial.polyval(u, self.coefficients), dtype=float)


@lru_cache(maxsize=256)
def _prepare(cmap: CommandMap) -> _Prepared:
    if not isinstance(cmap, CommandMap):
        fail("command_map", "a CommandMap", cmap)
    lo, hi = (float(x) for x in cmap.command_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        fail("command_map.command_range", "[lo, hi] with lo < hi", list(cmap.command_range))
    db_lo, db_hi = (float(x) for x in cmap.deadband)
    if not lo <= db_lo <= 0.0 <= db_hi <= hi:
        fail("command_map.deadband", f"[lo, hi] with {lo:g} <= lo <= 0 <= hi <= {hi:g}",
             list(cmap.deadband))
    empty = np.zeros(0)
    if cmap.kind == "table":
        c = np.asarray(cmap.command, dtype=float)
        f = np.asarray(cmap.thrust, dtype=float)
        if c.size < 2 or c.shape != f.shape or not np.all(np.isfinite(c) & np.isfinite(f)):
            fail("command_map", "command and thrust tables of equal length >= 2",
                 f"{c.size} commands, {f.size} thrusts")
        if np.any(np.diff(c) <= 0):
            fail("command_map.command", "strictly increasing commands", c)
        if np.any(np.diff(f) < 0):
            fail("command_map.thrust", "non-decreasing thrust", f)
        if lo < c[0] - 1e-12 or hi > c[-1] + 1e-12:
            fail("command_map.command_range", f"a range inside [{c[0]:g}, {c[-1]:g}]",
                 [lo, hi])
        inner = (c > lo) & (c < hi)
        ku = np.concatenate([[lo], c[inner], [hi]])
        kf = np.concatenate([[np.interp(lo, c, f)], f[inner], [np.interp(hi, c, f)]])
        prep = _Prepared("table", lo, hi, 0.0, 0.0, ku, kf, empty, db_lo, db_hi)
    elif cmap.kind == "polynomial":
        coef = np.asarray(cmap.coefficients, dtype=float)
        if coef.size == 0 or not np.all(np.isfinite(coef)):
            fail("command_map.coefficients", "finite polynomial coefficients", coef)
        grid = np.linspace(lo, hi, 4097)
        deriv = np.polynomial.polynomial.polyval(grid, np.polynomial.polynomial.polyder(coef))
        scale = max(1.0, float(np.max(np.abs(deriv))))
        if np.any(deriv < -1e-9 * scale):
            where = float(grid[int(np.argmin(deriv))])
            fail("command_map.coefficients",
                 f"thrust non-decreasing in the command on [{lo:g}, {hi:g}]",
                 f"a polynomial that decreases near u = {where:.4g}")
        prep = _Prepared("polynomial", lo, hi, 0.0, 0.0, empty, empty, coef, db_lo, db_hi)
    else:
        fail("command_map.kind", "'table' or 'polynomial'", cmap.kind)
        raise AssertionError  # unreachable
    ends = prep.raw(np.array([lo, hi]))
    f_lo, f_hi = float(ends[0]), float(ends[1])
    return _Prepared(prep.kind, lo, hi, f_lo, f_hi, prep.knots_u, prep.knots_f,
                     prep.coefficients, db_lo, db_hi)


def _as_values(value: Any, field: str) -> Array:
    arr = np.asarray(as_array(value, field), dtype=float)
    return arr


# ---------------------------------------------------------------------------
# forward and inverse maps
# ---------------------------------------------------------------------------
def thrust_range(cmap: CommandMap) -> tuple[float, float]:
    """Thrust at the two ends of the map's command range.

    Parameters
    ----------
    cmap : the thruster's CommandMap.

    Returns
    -------
    (f_min, f_max) : N, F(command_range[0]) and F(command_range[1]); thrust requests
        outside [f_min, f_max] are clipped by :func:`thrust_to_command`.
    """
    p = _prepare(cmap)
    return p.f_lo, p.f_hi


def command_to_thrust(cmap: CommandMap, command: Any) -> Array:
    """Thrust (N) for commands (V or normalised), elementwise.

    Parameters
    ----------
    cmap : the thruster's CommandMap.
    command : array of any shape, in ``cmap.unit``; clipped to ``cmap.command_range``.

    Returns
    -------
    Array of the same shape, N; 0 inside the open deadband interval.
    """
    p = _prepare(cmap)
    u = np.clip(_as_values(command, "command"), p.lo, p.hi)
    f = p.raw(u)
    if p.has_deadband:
        f = np.where((u > p.db_lo) & (u < p.db_hi), 0.0, f)
    return np.asarray(f, dtype=float)


@dataclass(frozen=True)
class CommandConversion:
    """Result of :func:`thrust_to_command_detail` (all arrays of the input's shape).

    requested : N, the thrust asked for.
    command : the command (``unit``), inside the command range.
    thrust : N, the thrust that command gives (= requested unless flagged).
    clipped : requested thrust outside the map's thrust range (clipped to its end).
    gap : nonzero requested thrust inside the deadband's gap (mapped to the edge).
    unit : the command unit.
    """

    requested: Array
    command: Array
    thrust: Array
    clipped: NDArray[np.bool_]
    gap: NDArray[np.bool_]
    unit: str

    @property
    def any_clipped(self) -> bool:
        """Whether some requested thrust was outside the map's range."""
        return bool(np.any(self.clipped))


def _table_inverse(p: _Prepared, f: Array) -> Array:
    """Command nearest to 0 among {u : F(u) = f} for a non-decreasing table (f in range)."""
    ku, kf = p.knots_u, p.knots_f
    m = ku.size
    # a = smallest u with F(u) = f; b = largest
    i = np.clip(np.searchsorted(kf, f, side="left"), 1, m - 1)
    df = kf[i] - kf[i - 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(df > 0, ku[i - 1] + (f - kf[i - 1]) / df * (ku[i] - ku[i - 1]), ku[i])
    a = np.where(f <= kf[0], ku[0], a)
    j = np.clip(np.searchsorted(kf, f, side="right") - 1, 0, m - 2)
    dg = kf[j + 1] - kf[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        b = np.where(dg > 0, ku[j] + (f - kf[j]) / dg * (ku[j + 1] - ku[j]), ku[j])
    b = np.where(f >= kf[-1], ku[-1], b)
    b = np.maximum(a, b)
    return np.clip(0.0, a, b)


def _poly_inverse(p: _Prepared, f: Array) -> Array:
    """Monotone inverse of a non-decreasing polynomial by vectorised bisection."""
    lo = np.full(f.shape, p.lo)
    hi = np.full(f.shape, p.hi)
    coef = p.coefficients
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        unchanged = (mid <= lo) | (mid >= hi)
        if np.all(unchanged):
            break
        below = np.polynomial.polynomial.polyval(mid, coef) < f
        lo = np.where(below & ~unchanged, mid, lo)
        hi = np.where(~below & ~unchanged, mid, hi)
    f_lo = np.polynomial.polynomial.polyval(lo, coef)
    f_hi = np.polynomial.polynomial.polyval(hi, coef)
    u = np.where(np.abs(f_lo - f) <= np.abs(f_hi - f), lo, hi)
    # flat stretches cannot occur for a non-constant polynomial; prefer u = 0 on ties
    zero_ok = np.abs(np.polynomial.polynomial.polyval(0.0, coef) - f) <= 0.0
    return np.where(zero_ok & (p.lo <= 0.0) & (p.hi >= 0.0), 0.0, u)


def thrust_to_command_detail(cmap: CommandMap, thrust: Any) -> CommandConversion:
    """Commands for thrusts, with flags for clipped and deadband-gap requests.

    Parameters
    ----------
    cmap : the thruster's CommandMap.
    thrust : array of any shape, N.

    Returns
    -------
    CommandConversion
        ``command`` in ``cmap.unit``, the ``thrust`` it gives, and boolean ``clipped``
        and ``gap`` flags (see the module docstring).
    """
    p = _prepare(cmap)
    req = _as_values(thrust, "thrust")
    raw_lo, raw_hi = (float(x) for x in p.raw(np.array([p.lo, p.hi])))
    span = max(1.0, abs(raw_lo), abs(raw_hi))
    clipped = (req < raw_lo - 1e-12 * span) | (req > raw_hi + 1e-12 * span)
    f = np.clip(req, raw_lo, raw_hi)
    u = _table_inverse(p, f) if p.kind == "table" else _poly_inverse(p, f)
    gap = np.zeros(req.shape, dtype=bool)
    if p.has_deadband:
        inside = (u > p.db_lo) & (u < p.db_hi)
        zero = f == 0.0
        u = np.where(inside & zero, 0.0, u)
        move = inside & ~zero
        u = np.where(move & (f > 0), p.db_hi, np.where(move & (f < 0), p.db_lo, u))
        gap = move
    achieved = command_to_thrust(cmap, u)
    gap = gap & (np.abs(achieved - f) > 1e-12 * span)
    return CommandConversion(req, np.asarray(u, dtype=float), achieved, clipped, gap,
                             cmap.unit)


def thrust_to_command(cmap: CommandMap, thrust: Any) -> Array:
    """Commands giving the thrusts, elementwise (monotone inverse of the map).

    Parameters
    ----------
    cmap : the thruster's CommandMap.
    thrust : array of any shape, N.  Thrust beyond the map's range is clipped to its
        end; use :func:`thrust_to_command_detail` for the flags.

    Returns
    -------
    Array of the same shape, in ``cmap.unit`` (V or normalised), inside
    ``cmap.command_range``; 0 for thrust 0.
    """
    return thrust_to_command_detail(cmap, thrust).command


# ---------------------------------------------------------------------------
# PWM (ArduSub)
# ---------------------------------------------------------------------------
def pwm_from_normalised(
    u: Any,
    *,
    deadband_us: float = 0.0,
    deadband_mode: str = "snap",
    neutral_us: float = ARDUSUB_NEUTRAL_US,
    us_per_unit: float = ARDUSUB_US_PER_UNIT,
    pwm_range_us: tuple[float, float] = ARDUSUB_PWM_RANGE_US,
) -> Array:
    """PWM pulse width (µs) for normalised inputs u ∈ [−1, 1]: 1500 + 400 u by default.

    Parameters
    ----------
    u : array of any shape, normalised input (clipped to [−1, 1]).
    deadband_us : half-width (µs) of an ESC deadband around neutral; 0 = none.
    deadband_mode : "snap" — pulses within the deadband are sent as neutral (the ESC
        would not act on them anyway); "skip" — nonzero inputs are moved past the
        deadband, neutral ± (deadband + (400 − deadband)|u|), so that ±1 still gives
        1900/1100 µs.
    neutral_us, us_per_unit, pwm_range_us : the linear map and the output limits.

    Returns
    -------
    Array of the same shape, µs.
    """
    x = np.clip(_as_values(u, "u"), -1.0, 1.0)
    db = as_float(deadband_us, "deadband_us", minimum=0.0, maximum=us_per_unit)
    if deadband_mode not in ("snap", "skip"):
        fail("deadband_mode", "'snap' or 'skip'", deadband_mode)
    if deadband_mode == "skip" and db > 0.0:
        pwm = neutral_us + np.sign(x) * (db + (us_per_unit - db) * np.abs(x))
    else:
        pwm = neutral_us + us_per_unit * x
        if db > 0.0:
            pwm = np.where(np.abs(pwm - neutral_us) < db, neutral_us, pwm)
    return np.asarray(np.clip(pwm, pwm_range_us[0], pwm_range_us[1]), dtype=float)


def normalised_from_pwm(
    pwm_us: Any,
    *,
    neutral_us: float = ARDUSUB_NEUTRAL_US,
    us_per_unit: float = ARDUSUB_US_PER_UNIT,
) -> Array:
    """Normalised input of pulse widths, the inverse of :func:`pwm_from_normalised`.

    Parameters
    ----------
    pwm_us : array of any shape, µs.
    neutral_us, us_per_unit : the linear map (default 1500 µs, 400 µs per unit).

    Returns
    -------
    Array of the same shape, (pwm − neutral) / us_per_unit clipped to [−1, 1]
    (a deadband applied on the way out is not undone).
    """
    p = _as_values(pwm_us, "pwm_us")
    return np.asarray(np.clip((p - neutral_us) / us_per_unit, -1.0, 1.0), dtype=float)


# ---------------------------------------------------------------------------
# ArduSub vectored 6DOF frame
# ---------------------------------------------------------------------------
#: Thrust factors of ArduSub's SUB_FRAME_VECTORED_6DOF, motor number → (roll, pitch,
#: yaw, throttle, forward, lateral), as in AP_Motors6DOF::setup_motors (ArduPilot
#: libraries/AP_Motors/AP_Motors6DOF.cpp).
ARDUSUB_VECTORED6DOF_FACTORS: Mapping[int, tuple[float, float, float, float, float, float]] = {
    1: (0.0, 0.0, 1.0, 0.0, -1.0, 1.0),
    2: (0.0, 0.0, -1.0, 0.0, -1.0, -1.0),
    3: (0.0, 0.0, -1.0, 0.0, 1.0, 1.0),
    4: (0.0, 0.0, 1.0, 0.0, 1.0, -1.0),
    5: (1.0, -1.0, 0.0, -1.0, 0.0, 0.0),
    6: (-1.0, -1.0, 0.0, -1.0, 0.0, 0.0),
    7: (1.0, 1.0, 0.0, -1.0, 0.0, 0.0),
    8: (-1.0, 1.0, 0.0, -1.0, 0.0, 0.0),
}


@dataclass(frozen=True)
class ArduSubMotor:
    """One ArduSub output: motor number (1-based, MOT<k>), the preset thruster it drives
    and the sign relating the two: ArduSub normalised input = sign × the preset
    thruster's normalised command."""

    motor: int
    thruster: str
    sign: int


#: Default mapping ArduSub motor → ``bluerov2-heavy`` preset thruster (module docstring:
#: derived from the factor signs under stated assumptions; override for a real vehicle).
ARDUSUB_VECTORED6DOF: tuple[ArduSubMotor, ...] = tuple(
    ArduSubMotor(k, f"T{k}", -1) for k in range(1, 9))


def _factor_wrench_signs(factors: Sequence[float]) -> Array:
    """(6,) wrench-order (surge, sway, heave, roll, pitch, yaw) signs implied by ArduSub
    factors (roll, pitch, yaw, throttle, forward, lateral); throttle positive = up = −z."""
    roll, pitch, yaw, throttle, forward, lateral = (float(x) for x in factors)
    return np.sign(np.array([forward, lateral, -throttle, roll, pitch, yaw]))


def derive_ardusub_mapping(
    vehicle: Vehicle,
    factors: Mapping[int, Sequence[float]] = ARDUSUB_VECTORED6DOF_FACTORS,
) -> tuple[ArduSubMotor, ...]:
    """Match each ArduSub motor to a thruster of ``vehicle`` by sign pattern.

    For each motor, the signs of its nonzero factors (read as in the module docstring)
    are compared with the signs of the same wrench components of every thruster
    column B[:, k]; the thruster (and sense ±1) that agrees on all of them is taken.

    Parameters
    ----------
    vehicle : the vehicle whose thrusters are matched.
    factors : ArduSub motor number → its six factors (roll, pitch, yaw, throttle,
        forward, lateral); default the Vectored-6DOF frame.

    Returns
    -------
    tuple of ArduSubMotor
        One per motor, in motor order.

    Raises
    ------
    InputError
        When a motor matches no thruster or more than one, or two motors match the
        same thruster.
    """
    b = vehicle.thruster_matrix
    out: list[ArduSubMotor] = []
    used: set[int] = set()
    for motor, fac in sorted(factors.items()):
        s = _factor_wrench_signs(fac)
        rows = np.flatnonzero(s)
        matches = []
        for k in range(b.shape[1]):
            col = b[rows, k]
            big = np.abs(col) > 1e-9 * max(1.0, float(np.abs(b[:, k]).max()))
            if not big.all():
                continue
            for sign in (1, -1):
                if np.all(np.sign(sign * col) == s[rows]):
                    matches.append((k, sign))
        if len(matches) != 1:
            found = ", ".join(f"{vehicle.thrusters[k].name} ({sg:+d})" for k, sg in matches)
            raise InputError(f"ardusub mapping: expected one thruster matching motor {motor}, "
                             f"found {len(matches)}" + (f": {found}" if found else ""))
        k, sign = matches[0]
        if k in used:
            raise InputError(f"ardusub mapping: expected distinct thrusters, found "
                             f"{vehicle.thrusters[k].name} matched twice")
        used.add(k)
        out.append(ArduSubMotor(int(motor), vehicle.thrusters[k].name, int(sign)))
    return tuple(out)


def ardusub_pwm(
    vehicle: Vehicle,
    normalised: Any,
    mapping: Sequence[ArduSubMotor] = ARDUSUB_VECTORED6DOF,
    **pwm_options: Any,
) -> Array:
    """ArduSub output pulse widths (µs) in motor order from the vehicle's normalised commands.

    Parameters
    ----------
    vehicle : the vehicle whose thrusters the mapping names.
    normalised : (n_t, n) or (n,) normalised commands in the vehicle's thruster order.
    mapping : ArduSub motor → thruster and sign (default :data:`ARDUSUB_VECTORED6DOF`).
    pwm_options : passed to :func:`pwm_from_normalised` (e.g. ``deadband_us``).

    Returns
    -------
    (n_t, m) or (m,) µs, column j for ``mapping[j].motor``.
    """
    u = _as_values(normalised, "normalised")
    n = vehicle.n_thrusters
    if u.shape[-1:] != (n,) or u.ndim > 2:
        fail("normalised", f"an array of shape (n_t, {n}) or ({n},)", f"shape {u.shape}")
    cols = []
    for m in mapping:
        if m.sign not in (1, -1):
            fail("mapping.sign", "+1 or -1", m.sign)
        k = vehicle.thruster_index(m.thruster)
        cols.append(m.sign * u[..., k])
    return pwm_from_normalised(np.stack(cols, axis=-1), **pwm_options)
