"""Integrators for ġ = g ξ̂, ξ̇ = f(t, g, ξ) on SE(3) × R⁶.

Two independent schemes, so that each can check the other:

* :func:`rkmk4_step` — the Runge–Kutta–Munthe-Kaas method of order 4.  The pose is
  advanced as g_{n+1} = g_n · exp(θ) with θ from classical RK4 applied to
  θ̇ = dexp⁻¹_{−θ}(ξ), using the truncated series ξ + ½[θ, ξ] + 1/12 [θ, [θ, ξ]]
  (enough for order 4).  R stays orthogonal to rounding error at every step, with no
  renormalisation, and the scheme is fully vectorised over a batch of vehicles.
* :func:`quaternion_rhs` — the pose as (b, q) with a unit quaternion, for scipy's
  adaptive ``solve_ivp``: ḃ = R(q) ν, q̇ = ½ q ⊗ (0, Ω); q is normalised whenever it is
  read, so its drift in norm never reaches the dynamics.

Euler angles are never integrated (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..geometry.rotations import rotation_from_quaternion
from ..geometry.se3 import bracket
from ..geometry.se3 import exp as se3_exp
from ..geometry.so3 import cross3

__all__ = ["Dynamics", "rkmk4_step", "quaternion_rhs"]

Array = NDArray[np.float64]
Dynamics = Callable[[float, Array, Array, Array], Array]


def _dexpinv(theta: Array, xi: Array) -> Array:
    """θ̇ for g = g_n exp(θ) moving with body twist ξ, to third order in θ."""
    b1 = bracket(theta, xi)
    return xi + 0.5 * b1 + bracket(theta, b1) / 12.0


def _advance(rotation: Array, position: Array, theta: Array) -> tuple[Array, Array]:
    """g · exp(θ) for g = (R, b)."""
    dr, db = se3_exp(theta)
    return rotation @ dr, position + np.einsum("...ij,...j->...i", rotation, db)


def rkmk4_step(
    f: Dynamics, t: float, h: float, rotation: Array, position: Array, twist: Array
) -> tuple[Array, Array, Array]:
    """One RKMK4 step of size h.  f(t, R, b, ξ) returns ξ̇ (…, 6)."""
    k1x = f(t, rotation, position, twist)
    k1t = twist
    th = 0.5 * h * k1t
    x2 = twist + 0.5 * h * k1x
    r2, b2 = _advance(rotation, position, th)
    k2x = f(t + 0.5 * h, r2, b2, x2)
    k2t = _dexpinv(th, x2)
    th = 0.5 * h * k2t
    x3 = twist + 0.5 * h * k2x
    r3, b3 = _advance(rotation, position, th)
    k3x = f(t + 0.5 * h, r3, b3, x3)
    k3t = _dexpinv(th, x3)
    th = h * k3t
    x4 = twist + h * k3x
    r4, b4 = _advance(rotation, position, th)
    k4x = f(t + h, r4, b4, x4)
    k4t = _dexpinv(th, x4)
    theta = (h / 6.0) * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
    new_twist = twist + (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    new_rotation, new_position = _advance(rotation, position, theta)
    return new_rotation, new_position, new_twist


def quaternion_rhs(f: Dynamics) -> Callable[[float, Array], Array]:
    """Right-hand side for solve_ivp on the state y = (b (3), q (4), ξ (6))."""

    def rhs(t: float, y: Array) -> Array:
        b, q, xi = y[0:3], y[3:7], y[7:13]
        q = q / np.linalg.norm(q)
        r = rotation_from_quaternion(q)
        nu, om = xi[:3], xi[3:]
        w, v = q[0], q[1:]
        qdot = 0.5 * np.concatenate([[-v @ om], w * om + cross3(v, om)])
        return np.concatenate([r @ nu, qdot, f(t, r, b, xi)])

    return rhs
