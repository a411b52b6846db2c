"""The Numba decorator used by the compiled model, with an on-disk cache when possible.

``cache=True`` stores the machine code beside the source (``__pycache__``) or, when
that folder is not writable (a system-wide install), in the user's cache folder; with
``NUMBA_CACHE_DIR`` set, there.  If no location is writable at all, Numba refuses to
decorate a caching function; we then compile without a cache (paid again in every
process) rather than fail at import.
"""

from __future__ import annotations

import functools
import types
from collections.abc import Callable
from typing import Any

import numba

__all__ = ["jit", "prange", "serial_and_parallel", "batch_kernel", "PARALLEL_FROM"]

#: Batches at least this large use the parallel kernels; below, starting Numba's thread
#: pool costs more than it saves.
PARALLEL_FROM = 512

prange = numba.prange


def jit(parallel: bool = False, inline: bool = False) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True)`` (``parallel`` for the batch kernels), IEEE arithmetic (no
    fastmath: results must equal the reference to rounding).

    Parameters
    ----------
    parallel : bool
        Compile with ``parallel=True`` (``prange`` loops run on threads).
    inline : bool
        Inline into compiled callers at Numba's IR level: a call between compiled
        functions otherwise passes every array with reference counting, which cost more
        than the arithmetic of the building blocks here.

    Returns
    -------
    Callable
        The decorator.
    """
    options: dict[str, Any] = {"parallel": parallel, "error_model": "numpy"}
    if inline:
        options["inline"] = "always"

    def wrap(fn: Callable[..., Any]) -> Any:
        try:
            return numba.njit(cache=True, **options)(fn)
        except RuntimeError:  # no writable cache location
            return numba.njit(cache=False, **options)(fn)

    return wrap


def serial_and_parallel(fn: Callable[..., Any]) -> tuple[Any, Any]:
    """Two compiled versions of a loop written with ``prange``: serial (for one vehicle or a
    small batch) and parallel.

    Parameters
    ----------
    fn : Callable
        The loop, as Python source.

    Returns
    -------
    tuple
        (serial, parallel) compiled functions; the serial copy gets its own name so that
        the two are cached apart.
    """
    serial = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_serial",
                                fn.__defaults__, fn.__closure__)
    serial.__qualname__ = fn.__qualname__ + "_serial"
    serial.__doc__ = fn.__doc__
    return jit()(serial), jit(parallel=True)(fn)


def batch_kernel(batch_arg: int) -> Callable[[Callable[..., Any]], Callable[..., None]]:
    """Decorator for a loop over a batch written with ``prange``: compile it serial and
    parallel (:func:`serial_and_parallel`) and return a function that runs the parallel
    copy when the batch is large.

    Parameters
    ----------
    batch_arg : int
        Position of the argument whose leading axis is the batch; at least
        :data:`PARALLEL_FROM` members run in parallel.

    Returns
    -------
    Callable
        The decorator; the decorated function takes the loop's arguments and returns
        None (the loops write their results into output arrays).
    """
    def wrap(fn: Callable[..., Any]) -> Callable[..., None]:
        serial, parallel = serial_and_parallel(fn)

        @functools.wraps(fn)
        def run(*args: Any) -> None:
            n = args[batch_arg].shape[0]
            (parallel if n >= PARALLEL_FROM else serial)(*args)

        return run

    return wrap
