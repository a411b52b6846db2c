"""Two arithmetics, one switch: floating point (numpy) or exact (sympy).

The connection (:mod:`geoauv.geometry.connection`), the Lie algebra operations of
:mod:`geoauv.geometry.se3`, the decoupling analysis and the quadric decomposition
(:mod:`geoauv.analysis`) each run one algorithm on either kind of number.  This module
is the one place that tells the two kinds apart (:func:`is_exact`), decides which one a
computation uses (:func:`choose_exact`), converts decimal data to exact rationals
(:func:`rational_matrix`) and holds the component-wise twist helpers that let one
formula evaluate on both (:func:`twist_components`, :func:`assemble_twist`,
:func:`cross`).  sympy is imported only when exact numbers are actually in play.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "any_exact",
    "assemble_twist",
    "choose_exact",
    "cross",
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


def exact_representable(*arrays: ArrayLike) -> bool:
    """Whether exact arithmetic is available and meaningful for these float data.

    Parameters
    ----------
    *arrays : array_like
        The numeric data of a computation.

    Returns
    -------
    bool
        True when sympy is installed and every number is a short decimal
        (:func:`short_decimal`).
    """
    try:
        import sympy  # noqa: F401
    except ImportError:
        return False
    return all(short_decimal(x) for a in arrays for x in np.ravel(np.asarray(a, dtype=float)))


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
    """
    if exact is None:
        return any_exact(*data)
    if isinstance(exact, str) and exact == "auto":
        if any_exact(*data):
            return True
        return exact_representable(*data)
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
