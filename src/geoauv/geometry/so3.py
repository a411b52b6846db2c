"""SO(3): hat/vee, exponential and logarithm in closed form (docs/conventions.md)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["hat3"]


def hat3(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """(…, 3) vector → (…, 3, 3) skew matrix with hat3(w) @ v = w × v."""
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out
