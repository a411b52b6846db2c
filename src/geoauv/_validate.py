"""The one input-checking helper used at every public boundary.

Messages follow one pattern: ``<field>: expected <what>, found <what>``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

__all__ = ["MAX_MAGNITUDE", "MAX_RECORDS", "MAX_STEPS", "MIN_STEP", "INTEGRATORS", "as_array",
           "as_float", "as_int", "check_method", "describe", "fail", "size_text"]

#: Largest magnitude of a number in an input file (SI units: m, s, kg, N, rad ...); larger
#: values are unit mistakes and overflow the model's products.
MAX_MAGNITUDE = 1e9
#: Largest number of recorded samples / control samples of one run.
MAX_RECORDS = 10_000_000
#: Largest number of fixed integration steps of one run.
MAX_STEPS = 100_000_000
#: Smallest time step (s) of a mission's simulation and controls (its duration is only
#: known once planned, so the step itself is bounded).
MIN_STEP = 1e-4

#: Integrator names accepted by the simulator: the fixed-step Lie-group method, then the
#: adaptive ``scipy.integrate.solve_ivp`` methods (names as scipy spells them).
INTEGRATORS = ("rkmk4", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def describe(value: Any) -> str:
    """A short description of a value for an error message.

    Parameters
    ----------
    value : object
        The value found.

    Returns
    -------
    str
        Its repr (cut at 60 characters), or an array's shape (and values when small).
    """
    if isinstance(value, np.ndarray):
        if value.size <= 8:
            return f"array of shape {value.shape} {np.array2string(value, precision=4)}"
        return f"array of shape {value.shape}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def fail(field: str, expected: str, found: Any, error: type[InputError] = InputError) -> None:
    """Raise ``error`` with the standard one-line message.

    Parameters
    ----------
    field : str
        The name of the field, as the user wrote it.
    expected : str
        What was expected, in words.
    found : object
        What was found (a string is used as it is, anything else through
        :func:`describe`).
    error : type of InputError
        The exception class raised.

    Raises
    ------
    InputError
        Always: "field: expected …, found …".
    """
    found_text = found if isinstance(found, str) else describe(found)
    raise error(f"{field}: expected {expected}, found {found_text}")


def as_array(
    value: Any,
    field: str,
    shape: Sequence[int | None] | None = None,
    *,
    finite: bool = True,
    error: type[InputError] = InputError,
) -> NDArray[np.float64]:
    """Convert ``value`` to a float array and check its shape and finiteness.

    Parameters
    ----------
    value : array_like
        The value given.
    field : str
        Its name, for the error message.
    shape : sequence of int or None, optional
        The expected shape; entries of None match any length; None accepts any shape.
    finite : bool
        Reject NaN and infinities.
    error : type of InputError
        The exception class raised.

    Returns
    -------
    ndarray of float64
        The value as an array.

    Raises
    ------
    InputError
        Not numeric, wrong shape or not finite.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except OverflowError:
        fail(field, "finite numbers", "an integer too large for a float", error)
        raise AssertionError from None  # unreachable, for type checkers
    except (TypeError, ValueError, RecursionError):
        fail(field, "numbers" if shape is None else f"an array of shape {_shape_text(shape)}",
             value, error)
        raise AssertionError from None  # unreachable, for type checkers
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            want is None or have == want for have, want in zip(arr.shape, shape, strict=False)
        )
        if not ok:
            fail(field, f"an array of shape {_shape_text(shape)}", f"shape {arr.shape}", error)
    if finite and not np.all(np.isfinite(arr)):
        fail(field, "finite numbers", value if arr.size <= 8 else "NaN or infinite entries",
             error)
    return arr


def as_float(
    value: Any,
    field: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    strict_minimum: bool = False,
    error: type[InputError] = InputError,
) -> float:
    """Convert to a finite float and check its range.

    Parameters
    ----------
    value : int or float
        The value given (a bool is refused).
    field : str
        Its name, for the error message.
    minimum, maximum : float, optional
        Bounds (inclusive unless ``strict_minimum``).
    strict_minimum : bool
        Require value > minimum.
    error : type of InputError
        The exception class raised.

    Returns
    -------
    float
        The value.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        fail(field, "a number", value, error)
    try:
        x = float(value)
    except OverflowError:
        digits = int(int(value).bit_length() * 0.30103) + 1
        fail(field, "a finite number", f"an integer of about {digits} digits", error)
        raise AssertionError from None  # unreachable, for type checkers
    if not np.isfinite(x):
        fail(field, "a finite number", value, error)
    if minimum is not None:
        if strict_minimum and not x > minimum:
            fail(field, f"a number > {minimum:g}", value, error)
        if not strict_minimum and not x >= minimum:
            fail(field, f"a number >= {minimum:g}", value, error)
    if maximum is not None and not x <= maximum:
        fail(field, f"a number <= {maximum:g}", value, error)
    return x


def as_int(
    value: Any,
    field: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    error: type[InputError] = InputError,
) -> int:
    """Convert to an int (no silent truncation of floats) and check its range.

    Parameters
    ----------
    value : int
        The value given; an integral float is accepted, a bool is refused.
    field : str
        Its name, for the error message.
    minimum, maximum : int, optional
        Inclusive bounds.
    error : type of InputError
        The exception class raised.

    Returns
    -------
    int
        The value.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            fail(field, "an integer", value, error)
    n = int(value)
    if minimum is not None and n < minimum:
        fail(field, f"an integer >= {minimum}", value, error)
    if maximum is not None and n > maximum:
        fail(field, f"an integer <= {maximum}", value, error)
    return n


def check_method(value: Any, field: str = "method",
                 error: type[InputError] = InputError) -> str:
    """An integrator name from :data:`INTEGRATORS` (checked when it is read, not when the
    simulation starts).

    Parameters
    ----------
    value : str
        The name given.
    field : str
        Its name, for the error message.
    error : type of InputError
        The exception class raised.

    Returns
    -------
    str
        The name.
    """
    if not isinstance(value, str) or value not in INTEGRATORS:
        close = [m for m in INTEGRATORS if isinstance(value, str) and m.lower() == value.lower()]
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        fail(field, f"one of {', '.join(INTEGRATORS)}{hint}", value, error)
    return str(value)


def size_text(n_bytes: float) -> str:
    """A byte count for a message: ``"1.2 GiB"``.

    Parameters
    ----------
    n_bytes : float
        A number of bytes.

    Returns
    -------
    str
        Three significant digits and a binary unit.
    """
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n_bytes < 1024 or unit == "PiB":
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1024
    raise AssertionError("unreachable")  # pragma: no cover


def _shape_text(shape: Sequence[int | None]) -> str:
    inner = ", ".join("n" if s is None else str(s) for s in shape)
    return "(" + inner + (",)" if len(shape) == 1 else ")")
