"""Integrators for ġ = g ξ̂, ξ̇ = f(t, g, ξ) on SE(3) × R⁶.

Two independent schemes, so that each can check the other:

* RKMK4 — the Runge–Kutta–Munthe-Kaas method of order 4.  The pose is advanced as
  g_{n+1} = g_n · exp(θ) with θ from classical RK4 applied to θ̇ = dexp⁻¹_{−θ}(ξ),
  using the truncated series ξ + ½[θ, ξ] + 1/12 [θ, [θ, ξ]] (enough for order 4).  R
  stays orthogonal to rounding error at every step, with no renormalisation.  Its
  stages are compiled once (:mod:`geoauv.simulation.kernels`) and used by the fixed-step
  simulators for one vehicle or a batch; :func:`rkmk4_step` runs the same stages for
  any Python right-hand side (tests, other models).
* the pose as (b, q) with a unit quaternion, for scipy's adaptive ``OdeSolver``:
  ḃ = R(q) ν, q̇ = ½ q ⊗ (0, Ω); q is normalised whenever it is read, so its drift in
  norm never reaches the dynamics (:func:`geoauv.simulation.kernels.quat_rhs`).

Euler angles are never integrated (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from . import kernels

__all__ = ["Dynamics", "rkmk4_step"]

Array = NDArray[np.float64]
Dynamics = Callable[[float, Array, Array, Array], Array]

_C = (0.0, 0.5, 0.5, 1.0)


def rkmk4_step(
    f: Dynamics, t: float, h: float, rotation: Array, position: Array, twist: Array
) -> tuple[Array, Array, Array]:
    """One RKMK4 step of size h for one state, with any Python right-hand side.

    The stages are the compiled ones of the simulators (:func:`kernels.stage_state`,
    :func:`kernels.stage_slope`, :func:`kernels.finish`).

    Parameters
    ----------
    f : Callable
        f(t, R, b, ξ) → ξ̇ (6,).
    t : float
        Time at the start of the step, s.
    h : float
        Step, s.
    rotation : (3, 3) array
        Body → earth rotation at t.
    position : (3,) array
        Position at t, m.
    twist : (6,) array
        Body twist at t.

    Returns
    -------
    tuple of ndarray
        (R, b, ξ) at t + h.
    """
    rot = np.ascontiguousarray(rotation, dtype=np.float64)
    pos = np.ascontiguousarray(position, dtype=np.float64)
    xi = np.ascontiguousarray(twist, dtype=np.float64)
    kt, kx, th, rs, bs, xs, tmp = kernels.stage_scratch()
    for s in range(4):
        kernels.stage_state(s, h, rot, pos, xi, kt, kx, th, rs, bs, xs)
        acc = np.ascontiguousarray(f(t + _C[s] * h, rs.copy(), bs.copy(), xs.copy()),
                                   dtype=np.float64)
        kernels.stage_slope(s, th, xs, acc, kt, kx, tmp)
    r_new = np.empty((3, 3))
    b_new = np.empty(3)
    x_new = np.empty(6)
    kernels.finish(h, rot, pos, xi, kt, kx, th, r_new, b_new, x_new)
    return r_new, b_new, x_new
