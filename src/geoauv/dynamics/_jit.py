"""The Numba decorator used by the compiled model, with an on-disk cache when possible.

``cache=True`` stores the machine code beside the source (``__pycache__``) or, when
that folder is not writable (a system-wide install), in the user's cache folder; with
``NUMBA_CACHE_DIR`` set, there.  If no location is writable at all, Numba refuses to
decorate a caching function; we then compile without a cache (paid again in every
process) rather than fail at import.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

__all__ = ["jit", "prange"]

prange = numba.prange


def jit(parallel: bool = False) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True)`` (``parallel`` for the batch kernels), IEEE arithmetic
    (no fastmath: results must equal the reference to rounding)."""

    def wrap(fn: Callable[..., Any]) -> Any:
        try:
            return numba.njit(cache=True, parallel=parallel, error_model="numpy")(fn)
        except RuntimeError:  # no writable cache location
            return numba.njit(cache=False, parallel=parallel, error_model="numpy")(fn)

    return wrap
