"""The one input-checking helper used at every public boundary.

Messages follow one pattern: ``<field>: expected <what>, found <what>``.  Importing it
does not import numpy (the command line checks its arguments with it before any heavy
import); the helpers that need numpy import it when called.
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from .errors import InputError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["MAX_MAGNITUDE", "MAX_RECORDS", "MAX_STEPS", "MAX_WORKERS_PER_CORE", "MIN_STEP",
           "INTEGRATORS", "SCHEDULER_SCHEMES", "as_array", "as_float", "as_int", "check_keys",
           "check_method", "check_scheduler", "check_workers", "describe", "did_you_mean",
           "fail", "max_workers", "numbers_from_text", "size_text"]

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

#: At most this many local Dask workers per core (more is refused; more than the samples
#: of a study is cut to their number: a worker without a sample does nothing).
MAX_WORKERS_PER_CORE = 64
#: The address schemes of a dask.distributed scheduler (an address without a scheme is
#: TCP, e.g. ``10.0.0.5:8786``).
SCHEDULER_SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")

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
    if type(value).__module__ == "numpy" and type(value).__name__ == "ndarray":
        import numpy as np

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
    import numpy as np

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
    if isinstance(value, bool) or not (isinstance(value, int | float) or _numpy_number(value)):
        fail(field, "a number", value, error)
    try:
        x = float(value)
    except OverflowError:
        digits = int(int(value).bit_length() * 0.30103) + 1
        fail(field, "a finite number", f"an integer of about {digits} digits", error)
        raise AssertionError from None  # unreachable, for type checkers
    if not math.isfinite(x):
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
    if isinstance(value, bool) or not (isinstance(value, int)
                                       or _numpy_number(value, integer=True)):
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


def _numpy_number(value: Any, *, integer: bool = False) -> bool:
    """Whether ``value`` is a numpy scalar number (an integer one with ``integer``),
    without importing numpy when the value cannot be one."""
    if not type(value).__module__.startswith("numpy"):
        return False
    import numpy as np

    return isinstance(value, np.integer if integer else np.integer | np.floating)


def check_method(value: Any, field: str = "method",
                 error: type[InputError] = InputError) -> str:
    """An integrator name from :data:`INTEGRATORS`, in any letter case (``rk45`` is
    ``RK45``), checked when it is read, not when the simulation starts.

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
        The name as :data:`INTEGRATORS` spells it.
    """
    names = {m.lower(): m for m in INTEGRATORS}
    if not isinstance(value, str) or value.strip().lower() not in names:
        hint = did_you_mean(value.strip().lower(), names) if isinstance(value, str) else ""
        for low, name in names.items():           # the hint as INTEGRATORS spells it
            hint = hint.replace(f"'{low}'", f"'{name}'")
        fail(field, f"one of {', '.join(INTEGRATORS)} (any letter case){hint}", value, error)
    return names[value.strip().lower()]


def numbers_from_text(text: str, n: int | None, field: str, *,
                      bounded: bool = False) -> list[float]:
    """Comma-separated finite numbers (a command-line value such as ``"1.25,0,2.2"``).

    Parameters
    ----------
    text : the text, numbers separated by commas (spaces ignored).
    n : how many numbers are expected (None: any number).
    field : the field's name, for the error message.
    bounded : also require magnitudes of at most :data:`MAX_MAGNITUDE`.

    Returns
    -------
    list of float
        The numbers.

    Raises
    ------
    InputError
        naming ``field``, for text that is not such a list.
    """
    try:
        values = [float(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated numbers, found {text!r}") from None
    if n is not None and len(values) != n:
        raise InputError(f"{field}: expected {n} comma-separated numbers, found {len(values)}")
    if not all(math.isfinite(x) for x in values):
        raise InputError(f"{field}: expected finite numbers, found {text!r}")
    if bounded and any(abs(v) > MAX_MAGNITUDE for v in values):
        raise InputError(f"{field}: expected numbers of magnitude at most {MAX_MAGNITUDE:g}, "
                         f"found {text!r}")
    return values


def did_you_mean(name: Any, choices: Iterable[str]) -> str:
    """The hint `` (did you mean 'x'?)`` for the choice closest to ``name``, or "".

    Parameters
    ----------
    name : what was given (a non-string gets no hint).
    choices : the accepted names.

    Returns
    -------
    str
        The hint, with a leading space, or the empty string when nothing is close: a
        choice equal to ``name`` but for case, else the closest by
        :func:`difflib.get_close_matches` (its default cutoff 0.6).
    """
    if not isinstance(name, str):
        return ""
    options = list(choices)
    close = ([c for c in options if c.lower() == name.lower()]
             or difflib.get_close_matches(name, options, n=1))
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_keys(table: Mapping[Any, Any], allowed: Sequence[str], path: str, *,
               expected: str | None = None,
               fail_with: Callable[[str, str, str], Any] | None = None) -> None:
    """Reject the first key of a TOML table that is not in ``allowed``.

    Parameters
    ----------
    table : the table read from the file.
    allowed : the known keys.
    path : the table's dotted path ("" for the top level); the bad key's field is
        ``path.key``.
    expected : what the message says was expected (default "one of <allowed>"); a
        "did you mean" hint for the closest known key is appended.
    fail_with : called as ``fail_with(field, expected, found)`` to raise; it must not
        return (default :func:`fail`, raising :class:`InputError`).

    Raises
    ------
    InputError
        (or what ``fail_with`` raises) naming the unknown key.
    """
    raise_ = fail if fail_with is None else fail_with
    for key in table:
        if key not in allowed:
            what = expected if expected is not None else "one of " + ", ".join(allowed)
            raise_(f"{path}.{key}" if path else str(key), what + did_you_mean(str(key), allowed),
                   f"unknown key '{key}'")
            raise AssertionError(f"fail_with returned for the unknown key {key!r}")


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


def max_workers() -> int:
    """The most local Dask workers a study starts on this machine.

    Returns
    -------
    int
        :data:`MAX_WORKERS_PER_CORE` per core.
    """
    return MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers: Any, field: str = "workers") -> int:
    """A local cluster's number of workers: a positive integer of at most
    :func:`max_workers`.

    Parameters
    ----------
    workers : the number asked for.
    field : the field named in the message.

    Returns
    -------
    int
        ``workers``.

    Raises
    ------
    InputError
        Not a positive integer, or more than :func:`max_workers`.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"{field}: expected a positive integer, found {workers!r}")
    cap = max_workers()
    if workers > cap:
        raise InputError(f"{field}: expected at most {cap:,} local workers "
                         f"({MAX_WORKERS_PER_CORE} per core, {os.cpu_count() or 1} core(s) "
                         f"here), found {workers:,}; use a Dask cluster (--scheduler) for more")
    return workers


def check_scheduler(address: Any, field: str = "scheduler") -> None:
    """Refuse a scheduler address no Dask client can connect to (an unknown scheme, no
    host), before any work.

    Parameters
    ----------
    address : ``tcp://HOST:PORT``, ``HOST:PORT`` or another dask.distributed address (a
        ``distributed.Client`` is accepted as it is).
    field : the field named in the message.

    Raises
    ------
    InputError
        A malformed address.
    """
    if not isinstance(address, str):
        return
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in SCHEDULER_SCHEMES or not rest or any(c.isspace() for c in rest):
        raise InputError(f"{field}: expected a Dask scheduler address such as "
                         f"tcp://10.0.0.5:8786 (schemes: {', '.join(SCHEDULER_SCHEMES)}), "
                         f"found {address!r}")


def _shape_text(shape: Sequence[int | None]) -> str:
    inner = ", ".join("n" if s is None else str(s) for s in shape)
    return "(" + inner + (",)" if len(shape) == 1 else ")")
