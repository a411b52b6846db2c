"""The one display rule for numbers people read (docs/conventions.md, "Numbers people read").

A computed value below the *resolution* of its unit is floating-point round-off, not a
result: the CLI, the reports, the figures and the Monte-Carlo report print and plot it
as 0.  The resolutions (:data:`RESOLUTION`) are

- 1e-9 m, m/s, s, N, N·m (and any other SI unit not listed, :data:`DEFAULT_RESOLUTION`);
- 1e-6° and 1e-6 °/s (1.745e-8 rad, rad/s);
- 1e-6 of the largest component for the components of a direction, such as a unit
  twist field (:func:`direction`), and for the parts of a breakdown such as a wrench's
  peak per axis (:func:`significant`).

A spread of samples narrower than the resolution is no spread: histograms say
"no spread" instead of drawing an axis at 1e-15 (:func:`no_spread`).  Files keep full
precision; only −0.0 is written as 0.0 (:func:`geoauv.io.finite_json`).

:func:`fmt` is the one formatter of numbers for people; ``geoauv.report.html.fmt`` is
the same function.  This module is part of the base layer (nothing but the standard
library and numpy), so every layer formats with it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["ANGLE_RESOLUTION", "DEFAULT_RESOLUTION", "DIRECTION_RESOLUTION", "RESOLUTION",
           "direction", "fmt", "no_spread", "resolution", "shown", "significant"]

#: the resolution of lengths, times, forces and every SI unit not in :data:`RESOLUTION`
DEFAULT_RESOLUTION = 1e-9
#: degrees (and degrees per second)
ANGLE_RESOLUTION = 1e-6
#: the components of a direction (a unit field), relative to its largest component
DIRECTION_RESOLUTION = 1e-6

#: unit → the smallest magnitude that is a value, not round-off
RESOLUTION: dict[str, float] = {
    "m": DEFAULT_RESOLUTION, "m/s": DEFAULT_RESOLUTION, "s": DEFAULT_RESOLUTION,
    "N": DEFAULT_RESOLUTION, "N·m": DEFAULT_RESOLUTION, "N or N·m": DEFAULT_RESOLUTION,
    "°": ANGLE_RESOLUTION, "deg": ANGLE_RESOLUTION, "°/s": ANGLE_RESOLUTION,
    "deg/s": ANGLE_RESOLUTION,
    "rad": math.radians(ANGLE_RESOLUTION), "rad/s": math.radians(ANGLE_RESOLUTION),
}


def resolution(unit: str | None) -> float:
    """The resolution of ``unit``: below it a value is displayed as 0.

    Parameters
    ----------
    unit : a unit as printed ("m", "°", "N·m", "deg/s" …); text after the unit, such
        as "m (distance)", is ignored; None or an unlisted unit: 1e-9.

    Returns
    -------
    float
        The resolution, in ``unit``.
    """
    if not unit:
        return DEFAULT_RESOLUTION
    if unit in RESOLUTION:
        return RESOLUTION[unit]
    return RESOLUTION.get(unit.split()[0], DEFAULT_RESOLUTION)


def shown(x: Any, unit: str | None = None) -> Any:
    """``x`` as it is displayed: 0.0 where its magnitude is below the resolution of
    ``unit`` (and for −0.0), unchanged elsewhere.

    Parameters
    ----------
    x : a number, None, or an array / sequence of numbers (NaN and infinities pass).
    unit : the unit of ``x`` (:func:`resolution`).

    Returns
    -------
    float, None or numpy.ndarray
        A float for a number, an array (float) for a sequence or array.
    """
    if x is None:
        return None
    res = resolution(unit)
    if isinstance(x, (list, tuple, np.ndarray)):
        a = np.asarray(x, dtype=float)
        return np.where(np.abs(a) < res, 0.0, a)
    v = float(x)
    return 0.0 if abs(v) < res else v


def direction(v: Any) -> Any:
    """The components of a direction (such as a unit twist field) as displayed:
    those below :data:`DIRECTION_RESOLUTION` of the largest are 0.

    Parameters
    ----------
    v : a vector.

    Returns
    -------
    numpy.ndarray
        The vector (float) with round-off components set to 0.
    """
    a = np.asarray(v, dtype=float).ravel()
    top = float(np.max(np.abs(a))) if a.size and np.all(np.isfinite(a)) else 0.0
    return np.where(np.abs(a) < DIRECTION_RESOLUTION * top, 0.0, a) + 0.0


def significant(parts: Any) -> dict[str, float]:
    """The parts of a breakdown (such as a wrench's peak per axis) that are not round-off
    next to the largest: those at least :data:`DIRECTION_RESOLUTION` of it and not
    below the resolution of their unit.

    Parameters
    ----------
    parts : mapping of name → (value, unit), e.g. ``{"surge": (0.919, "N"), "sway":
        (1.3e-08, "N")}``.

    Returns
    -------
    dict
        name → value of the parts kept, in their order.
    """
    vals = {k: float(v) for k, (v, _) in parts.items() if v is not None}
    top = max((abs(v) for v in vals.values()), default=0.0)
    return {k: v for k, v in vals.items()
            if shown(v, parts[k][1]) != 0.0 and abs(v) >= DIRECTION_RESOLUTION * top}


def no_spread(values: Any, unit: str | None = None) -> str | None:
    """"no spread (all within …)" when the finite ``values`` span less than the
    resolution of ``unit`` (every sample the same, up to round-off), else None.

    Parameters
    ----------
    values : the samples.
    unit : their unit (:func:`resolution`).

    Returns
    -------
    str or None
        The text a histogram shows instead of an axis at the round-off.
    """
    a = np.asarray(values, dtype=float).ravel()
    a = a[np.isfinite(a)]
    res = resolution(unit)
    if a.size == 0 or float(np.ptp(a)) >= res:
        return None
    centre = float(shown(0.5 * (a.min() + a.max()), unit))
    return (f"no spread (all {a.size} within {fmt(res, unit)} of {fmt(centre, unit)})"
            if a.size > 1 else f"one sample, at {fmt(centre, unit)}")


# ---------------------------------------------------------------------------- formatting
def _trim(s: str) -> str:
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def fmt(x: Any, unit: str | None = None, digits: int = 4) -> str:
    """Format a value for people (plain text, not escaped).

    Floats below the resolution of ``unit`` print as "0" (:func:`resolution`; 1e-9
    without a unit), keep ``digits`` significant digits but never lose integer digits
    (``123456.7 → "123457"``), drop trailing zeros (``2.50 → "2.5"``) and switch to
    scientific notation outside 1e-4 ≤ |x| < 1e7 (``1.234e-05``; ``0.000539``). Integers are printed
    exactly; ``None`` is "—", NaN "NaN", infinities "∞"/"−∞", booleans "yes"/"no".
    Sequences and arrays are formatted element-wise in brackets.

    Parameters
    ----------
    x : a number, bool, None, or a sequence / array of them.
    unit : appended after a space (directly after "°"); None for none.
    digits : significant digits of floats.

    Returns
    -------
    str
        The text.
    """
    s = _fmt_value(x, digits, resolution(unit))
    if unit and s != "—":
        s = f"{s}{unit}" if unit in ("°", "′", "″") else f"{s} {unit}"
    return s


def _fmt_value(x: Any, digits: int, res: float) -> str:
    digits = max(1, int(digits))
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        v = float(x)
        if math.isnan(v):
            return "NaN"
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        if abs(v) < res:
            return "0"
        a = abs(v)
        if 1e-4 <= a < 1e7:
            decimals = max(0, digits - 1 - math.floor(math.log10(a)))
            s = _trim(f"{v:.{decimals}f}")
            if s != "0":
                return s
        mant, _, exp = f"{v:.{digits - 1}e}".partition("e")
        return f"{_trim(mant)}e{exp}"
    if isinstance(x, complex):
        return (f"{_fmt_value(x.real, digits, res)}{'+' if x.imag >= 0 else '−'}"
                f"{_fmt_value(abs(x.imag), digits, res)}j")
    if isinstance(x, np.ndarray):
        return _fmt_value(x.tolist(), digits, res) if x.ndim else \
            _fmt_value(x.item(), digits, res)
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt_value(v, digits, res) for v in x) + "]"
    return str(x)
