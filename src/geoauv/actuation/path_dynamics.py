"""Dynamics along a path: the wrench as an affine function of the path acceleration.

A kinematic motion (seed §5.2) is g(s) = g0 · exp(s V̂) for a constant body twist V,
s ∈ [0, S].  Its body twist is ξ = V ṡ and its body acceleration ξ̇ = V s̈, so the
control wrench that produces it is, from the one dynamics model
(:func:`geoauv.dynamics.equations.inverse_dynamics`),

.. math::

    w(s, \\dot s, \\ddot s) = \\mathrm{ID}\\big(R(s),\\, V\\dot s,\\, V\\ddot s\\big),
    \\qquad R(s) = R_0 \\exp(s\\,\\hat\\Omega_V).

Since ID is G ξ̇ minus terms that do not involve ξ̇, w is affine in s̈:

.. math::

    w = A(s)\\,\\ddot s + r(s, \\dot s), \\qquad
    A = w(s, \\dot s, 1) - w(s, \\dot s, 0), \\quad r = w(s, \\dot s, 0).

Here A = G V and r collects the Coriolis and quadratic drag terms (∝ ṡ², drag
∝ ṡ|ṡ|), the linear damping (∝ ṡ) and the potential forces −w_rest(R(s)); both are
obtained by calling the model twice (s̈ = 0 and s̈ = 1), never by re-deriving it.

:class:`PathDynamics` is the small interface the time-optimal scaling needs
(``length`` and ``affine``), so tests and other planners can supply analytic paths.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float
from ..dynamics.equations import inverse_dynamics, parameters_of, restoring_wrench
from ..dynamics.parameters import ModelParameters
from ..errors import InputError
from ..geometry import se3
from ..geometry.so3 import exp_so3
from ..vehicle.model import Vehicle

__all__ = ["PathDynamics", "KinematicPath"]

Array = NDArray[np.float64]


class PathDynamics:
    """A path s ∈ [0, length] with the wrench w = A(s) s̈ + r(s, ṡ) needed along it.

    Subclasses set ``length`` (> 0) and implement :meth:`affine`; both arrays must be
    computed for a whole batch of (s, ṡ) at once.
    """

    length: float

    def affine(self, s: Any, sdot: Any) -> tuple[Array, Array]:
        """The wrench along the path as an affine function of s̈: w = A s̈ + r.

        Parameters
        ----------
        s : (…,) path positions.
        sdot : (…,) path speeds ṡ (broadcast with s).

        Returns
        -------
        A : (…, 6) N, N·m per unit s̈.
        r : (…, 6) N, N·m: Coriolis, drag and potential terms.
        """
        raise NotImplementedError

    def wrench(self, s: Any, sdot: Any, sddot: Any) -> Array:
        """The wrench A(s) s̈ + r(s, ṡ).

        Parameters
        ----------
        s, sdot, sddot : (…,) path position, speed and acceleration (broadcast).

        Returns
        -------
        (…, 6) array
            N, N·m.
        """
        a, r = self.affine(s, sdot)
        return np.asarray(a * np.asarray(sddot, dtype=float)[..., None] + r, dtype=np.float64)


class KinematicPath(PathDynamics):
    """The kinematic motion g(s) = g0 · exp(s V̂), s ∈ [0, length], of a vehicle.

    Parameters
    ----------
    vehicle : the vehicle (or its ModelParameters).
    twist : (6,) body twist V = (ν, Ω) of the decoupling vector field (per unit s;
        a unit twist makes s the distance in m or the angle in rad).
    length : S > 0, the end of the motion.
    start_rotation : (3, 3) R0 (body → earth) at s = 0 (default identity).
    start_position : (3,) b0 at s = 0 (m, default origin); used only for poses.
    drag_coefficients : optional fixed (6,) quadratic drag coefficients to evaluate
        the drag with (e.g. at a mean speed), instead of the vehicle's speed tables.
    compensate_potential : if False, the restoring (gravity/buoyancy) wrench is left
        out of r (the caller ignores the potential forces).
    """

    def __init__(
        self,
        vehicle: Vehicle | ModelParameters,
        twist: Any,
        length: float,
        start_rotation: Any = None,
        *,
        start_position: Any = None,
        drag_coefficients: Any = None,
        compensate_potential: bool = True,
    ) -> None:
        self.vehicle = vehicle
        self.params = parameters_of(vehicle)
        if self.params.batch_shape:
            raise InputError("vehicle: expected one vehicle, found a batch of parameters")
        v = as_array(twist, "twist", (6,))
        if not np.any(v):
            raise InputError("twist: expected a non-zero twist, found zeros")
        self.twist = v
        self.length = as_float(length, "length", minimum=0.0, strict_minimum=True)
        r0 = np.eye(3) if start_rotation is None else as_array(
            start_rotation, "start_rotation", (3, 3))
        err = float(np.abs(r0.T @ r0 - np.eye(3)).max())
        if err > 1e-6 or np.linalg.det(r0) < 0:
            raise InputError(f"start_rotation: expected a rotation matrix, found "
                             f"orthonormality error {err:.2e}")
        self.start_rotation = r0
        self.start_position = np.zeros(3) if start_position is None else as_array(
            start_position, "start_position", (3,))
        self.drag_coefficients = None if drag_coefficients is None else as_array(
            drag_coefficients, "drag_coefficients", (6,))
        self.compensate_potential = bool(compensate_potential)

    @property
    def name(self) -> str:
        """The vehicle's name (for messages)."""
        return getattr(self.vehicle, "name", "vehicle")

    def rotation(self, s: Any) -> Array:
        """R(s) = R0 · exp_so3(s Ω_V).

        Parameters
        ----------
        s : (…,) path positions.

        Returns
        -------
        (…, 3, 3) array
        """
        s = np.asarray(s, dtype=float)
        return np.asarray(self.start_rotation @ exp_so3(s[..., None] * self.twist[3:]),
                          dtype=np.float64)

    def pose(self, s: Any) -> tuple[Array, Array]:
        """g(s) = g0 · exp(s V̂).

        Parameters
        ----------
        s : (…,) path positions.

        Returns
        -------
        rotation : (…, 3, 3).
        position : (…, 3) m.
        """
        s = np.asarray(s, dtype=float)
        r1, b1 = se3.exp(s[..., None] * self.twist)
        rot, pos = se3.compose(self.start_rotation, self.start_position, r1, b1)
        return np.asarray(rot, dtype=np.float64), np.asarray(pos, dtype=np.float64)

    @property
    def goal(self) -> tuple[Array, Array]:
        """The end pose g(S)."""
        return self.pose(self.length)

    def affine(self, s: Any, sdot: Any) -> tuple[Array, Array]:
        """(A, r) with w = A s̈ + r, from one batched call of inverse_dynamics.

        Parameters
        ----------
        s : (…,) path positions.
        sdot : (…,) path speeds ṡ (broadcast with s).

        Returns
        -------
        A : (…, 6) N, N·m per unit s̈.
        r : (…, 6) N, N·m.
        """
        s_arr, x_arr = np.broadcast_arrays(np.asarray(s, dtype=float),
                                           np.asarray(sdot, dtype=float))
        rot = self.rotation(s_arr)
        xi = x_arr[..., None] * self.twist
        # one batched call: s̈ = 0 and s̈ = 1 stacked on a new leading axis
        rot2 = np.broadcast_to(rot, (2,) + rot.shape)
        xi2 = np.broadcast_to(xi, (2,) + xi.shape)
        acc2 = np.stack([np.zeros_like(xi), np.broadcast_to(self.twist, xi.shape)])
        drag = None if self.drag_coefficients is None else np.broadcast_to(
            self.drag_coefficients, xi2.shape)
        w = inverse_dynamics(self.params, rot2, xi2, acc2, drag_coefficients=drag)
        r = w[0]
        if not self.compensate_potential:
            r = r + restoring_wrench(self.params, rot)
        return np.asarray(w[1] - w[0], dtype=np.float64), np.asarray(r, dtype=np.float64)

    def potential(self, s: Any) -> Array:
        """The potential part −w_rest(R(s)) of r (zero without compensation).

        Parameters
        ----------
        s : (…,) path positions.

        Returns
        -------
        (…, 6) array
            N, N·m.
        """
        rot = self.rotation(np.asarray(s, dtype=float))
        if not self.compensate_potential:
            return np.zeros(rot.shape[:-2] + (6,))
        return np.asarray(-restoring_wrench(self.params, rot), dtype=np.float64)
