"""Two arithmetics, one switch: floating point (numpy) or exact (sympy).

The connection (:mod:`geoauv.geometry.connection`), the Lie algebra operations of
:mod:`geoauv.geometry.se3`, the decoupling analysis and the quadric decomposition
(:mod:`geoauv.analysis`) each run one algorithm on either kind of number.  This module
is the one place that tells the two kinds apart (:func:`is_exact`), decides which one a
computation uses (:func:`choose_exact`), converts decimal data to exact rationals
(:func:`rational_matrix`), reads floats that are the rounding of simple numbers as
those numbers (:func:`exact_number`, :func:`exact_matrix`) and holds the
component-wise twist helpers that let one formula evaluate on both
(:func:`twist_components`, :func:`assemble_twist`, :func:`cross`).  sympy is imported
only when exact numbers are actually in play.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._optional import require

__all__ = [
    "SNAP_DENOMINATOR",
    "SNAP_ROOTS",
    "SNAP_TOLERANCE",
    "any_exact",
    "assemble_twist",
    "choose_exact",
    "cross",
    "exact_matrix",
    "exact_number",
    "exact_representable",
    "is_exact",
    "rational_matrix",
    "short_decimal",
    "twist_components",
]


def is_exact(value: Any) -> bool:
    """Whether ``value`` is a sympy object (an exact number, symbol or matrix).

    Parameters
    ----------
    value : object
        Anything: a float, a numpy array, a sympy number or Matrix.

    Returns
    -------
    bool
        True for sympy objects; False for floats, numpy arrays and sequences.
    """
    return type(value).__module__.startswith("sympy")


def any_exact(*values: Any) -> bool:
    """Whether some value is exact (see :func:`is_exact`).

    Parameters
    ----------
    *values : object
        The operands of a computation.

    Returns
    -------
    bool
        True when at least one operand is a sympy object.
    """
    return any(is_exact(v) for v in values)


def short_decimal(x: float, digits: int = 10) -> bool:
    """Whether a float is (the binary rounding of) a decimal with few digits.

    Parameters
    ----------
    x : float
        The number.
    digits : int
        Largest number of significant decimal digits (and of negative exponent).

    Returns
    -------
    bool
        True when ``repr(x)`` has at most ``digits`` significant digits, e.g. 4.7467
        or 196.0, so that the decimal it shows can be taken as the exact value.
    """
    text = repr(float(x)).lower()
    if "e" in text:
        mantissa, exponent = text.split("e")
        if int(exponent) < -digits:
            return x == 0.0
        text = mantissa
    significant = text.replace("-", "").replace(".", "").lstrip("0")
    return len(significant) <= digits


#: Largest relative distance between a float and the exact number it is read as: a few
#: units in the last place, what a short computation (a product, a quotient, a column
#: scaled by its largest entry) leaves of a simple number.
SNAP_TOLERANCE = 8 * 2.0**-52
#: Largest denominator of a fraction a float is read as (121450/981 = 1214.5 N / 9.81).
SNAP_DENOMINATOR = 10_000
#: The square roots a float may be a rational multiple of (cos 45°, cos 30°, ...).
SNAP_ROOTS = (2, 3, 6)


def _decimal_text(x: float) -> str | None:
    """The decimal with at most 10 significant digits that ``x`` is the rounding of."""
    if short_decimal(x):
        return repr(float(x))
    text = f"{x:.10g}"
    if abs(float(text) - x) <= SNAP_TOLERANCE * abs(x):
        return text
    return None


def exact_number(x: float, kinds: str = "algebraic") -> Any:
    """The simple exact number a float is the rounding of, or None.

    Parameters
    ----------
    x : float
        The number.
    kinds : "decimal", "rational" or "algebraic"
        What ``x`` may be read as: a decimal with at most 10 significant digits
        (:func:`short_decimal`, or within :data:`SNAP_TOLERANCE` of one, e.g.
        0.05399999999999999 → 0.054); also a fraction p/q with q ≤
        :data:`SNAP_DENOMINATOR` ("rational", e.g. 123.80224260958205 → 121450/981);
        also a rational multiple of √2, √3 or √6 ("algebraic", e.g.
        0.7071067811865475 → √2/2).  Each within :data:`SNAP_TOLERANCE` (relative).

    Returns
    -------
    sympy number or None
        The exact value, or None when ``x`` is none of these (it is then not read as
        exact: exact arithmetic would solve a different problem).
    """
    import sympy

    x = float(x)
    if not np.isfinite(x):
        return None
    text = _decimal_text(x)
    if text is not None:
        return sympy.Rational(text)
    if kinds == "decimal":
        return None
    near = Fraction(x).limit_denominator(SNAP_DENOMINATOR)
    if abs(float(near) - x) <= SNAP_TOLERANCE * abs(x):
        return sympy.Rational(near.numerator, near.denominator)
    if kinds == "rational":
        return None
    for root in SNAP_ROOTS:
        scale = float(np.sqrt(root))
        near = Fraction(x / scale).limit_denominator(SNAP_DENOMINATOR)
        if abs(float(near) * scale - x) <= SNAP_TOLERANCE * abs(x):
            return sympy.Rational(near.numerator, near.denominator) * sympy.sqrt(root)
    return None


def exact_matrix(values: ArrayLike, name: str, kinds: str = "algebraic",
                 labels: Sequence[str] | None = None) -> Any:
    """The exact matrix float data stand for (:func:`exact_number` entry by entry).

    Parameters
    ----------
    values : array_like, 1-D or 2-D
        Float data (a vector becomes one row).
    name : str
        What the data are, for the error message (e.g. "metric").
    kinds : "decimal", "rational" or "algebraic"
        What an entry may be read as (see :func:`exact_number`).
    labels : sequence of str, optional
        Names of the columns, for the error message (e.g. thruster names).

    Returns
    -------
    sympy.Matrix
        Same shape (rows, columns).

    Raises
    ------
    InputError
        An entry has no simple exact value; the message names it.
    """
    import sympy

    from ..errors import InputError

    a = np.atleast_2d(np.asarray(values, dtype=float))
    out = []
    for (i, j), x in np.ndenumerate(a):
        v = exact_number(float(x), kinds)
        if v is None:
            where = f"[{i}, {j}]" if labels is None else f"[{i}] of {labels[j]}"
            what = {"decimal": "a decimal of at most 10 significant digits",
                    "rational": "a short decimal or a fraction with denominator "
                                f"<= {SNAP_DENOMINATOR}",
                    "algebraic": "a short decimal, a fraction with denominator "
                                 f"<= {SNAP_DENOMINATOR} or such a multiple of "
                                 + ", ".join(f"sqrt {r}" for r in SNAP_ROOTS)}[kinds]
            raise InputError(
                f"{name}: expected exact data ({what}, to {SNAP_TOLERANCE:.1e} relative), "
                f"found {float(x)!r} at {where}")
        out.append(v)
    return sympy.Matrix(a.shape[0], a.shape[1], out)


def exact_representable(*arrays: ArrayLike) -> bool:
    """Whether exact arithmetic is available and meaningful for these float data.

    Parameters
    ----------
    *arrays : array_like
        The numeric data of a computation.

    Returns
    -------
    bool
        True when sympy is installed and every number is a short decimal, or the
        rounding of one (:func:`exact_number` with ``kinds="decimal"``).
    """
    if not all(_decimal_text(float(x)) is not None
               for a in arrays for x in np.ravel(np.asarray(a, dtype=float))):
        return False                  # checked first: no sympy import for float data
    try:
        import sympy  # noqa: F401
    except ImportError:
        return False
    return True


def choose_exact(exact: bool | str | None, *data: Any) -> bool:
    """The numeric/exact switch of every computation that has both.

    Parameters
    ----------
    exact : bool, "auto" or None
        True or False: as given.  None: exact iff some datum is already exact
        (sympy).  "auto": exact when some datum is exact, or when sympy is installed and
        every number of the (float) data is a short decimal
        (:func:`exact_representable`).
    *data : object
        The data of the computation (numpy arrays, sympy matrices).

    Returns
    -------
    bool
        True for exact (sympy) arithmetic, False for floating point.

    Raises
    ------
    MissingDependencyError
        ``exact=True`` without sympy installed (``pip install 'geoauv[exact]'``).
    """
    if exact is None:
        return any_exact(*data)
    if isinstance(exact, str) and exact == "auto":
        if any_exact(*data):
            return True
        return exact_representable(*data)
    if exact:
        # asked for exact arithmetic: without sympy that is a missing extra, said so
        require("sympy", "exact arithmetic (exact=True, --exact yes)", "exact")
    return bool(exact)


def rational_matrix(values: ArrayLike) -> Any:
    """Exact rational matrix of float data, each entry the decimal its ``repr`` shows.

    Parameters
    ----------
    values : array_like, 1-D or 2-D
        Float data (a vector becomes one row).

    Returns
    -------
    sympy.Matrix
        The entries as ``sympy.Rational(repr(x))``, same shape (rows, columns).
    """
    import sympy

    a = np.atleast_2d(np.asarray(values, dtype=float))
    return sympy.Matrix(a.shape[0], a.shape[1],
                        [sympy.Rational(repr(float(x))) for x in a.ravel()])


def twist_components(x: Any) -> list[Any]:
    """The six components of a twist or wrench, of either arithmetic.

    Parameters
    ----------
    x : ndarray (..., 6), sympy 6×1 / 1×6 Matrix or sequence of 6
        The vector.

    Returns
    -------
    list
        Six entries: arrays of shape (...) for numpy input, scalars otherwise.
    """
    if isinstance(x, np.ndarray):
        return [x[..., i] for i in range(6)]
    if is_exact(x) and hasattr(x, "shape"):
        return list(x)[:6]  # a sympy 6×1 / 1×6 Matrix, read in one pass
    return [x[i] for i in range(6)]


def assemble_twist(components: Sequence[Any], exact: bool) -> Any:
    """Inverse of :func:`twist_components`.

    Parameters
    ----------
    components : sequence of 6
        Entries (arrays of one shape, or scalars).
    exact : bool
        Build a sympy 6×1 Matrix (True) or a float array (..., 6) (False).

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        The vector.
    """
    if exact:
        import sympy

        return sympy.Matrix(list(components))
    return np.stack([np.asarray(c, dtype=float) for c in components], axis=-1)


def cross(a: Sequence[Any], b: Sequence[Any]) -> list[Any]:
    """Component-wise cross product a × b of two 3-vectors of either arithmetic.

    Parameters
    ----------
    a, b : sequence of 3
        Entries (arrays broadcasting together, or scalars).

    Returns
    -------
    list of 3
        The components of a × b.
    """
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
