"""The one dynamics model: forward and inverse dynamics of a submerged rigid body.

Body-frame Kirchhoff / Euler–Poincaré form on SE(3) (seed Eqs. 2.36–2.38, 2.41–2.42,
2.79, 2.90; docs/conventions.md):

.. math::

    G \\dot\\xi = \\mathrm{ad}_\\xi^T M_{RB}\\,\\xi + \\mathrm{ad}_{\\xi_r}^T M_A\\,\\xi_r
                 - M_A (\\Omega\\times\\nu_c, 0) - D_L \\xi_r - D_Q(\\xi_r)
                 + w_{rest}(R) + w,

with G = M_RB + M_A, ξ = (ν, Ω) the body twist, ξ_r = (ν − Rᵀv_c, Ω) the twist
relative to a steady, uniform, irrotational current v_c (earth frame) and
ν_c = Rᵀ v_c.  Without current this is G ξ̇ = ad_ξᵀ G ξ − D(ξ) + w_rest + w, i.e.
Newton's law with the Levi-Civita acceleration ∇_γ'γ' = ξ̇ − G⁻¹ ad_ξᵀ G ξ of seed
Eq. 2.50.  The added-mass terms act on the relative velocity (Fossen's form
M_RB ν̇ + C_RB(ν)ν + M_A ν̇_r + C_A(ν_r)ν_r + D(ν_r)ν_r + g = τ); writing C_A(ν)ν
instead is the classic mistake, which makes a vehicle at rest in the water
accelerate.

The planner (inverse dynamics), the allocator and the simulator all call these
functions; no formula of the dynamics is written anywhere else.  Every function
accepts a leading batch axis (…) on all its state arguments and on the parameters.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array
from ..geometry.se3 import coadjoint
from ..geometry.so3 import cross3
from ..vehicle.model import Vehicle
from .parameters import ModelParameters

__all__ = [
    "coadjoint",
    "restoring_wrench",
    "damping_wrench",
    "fluid_twist",
    "body_acceleration",
    "inverse_dynamics",
    "kinetic_energy",
    "spatial_momentum",
    "parameters_of",
]

Array = NDArray[np.float64]
_E3 = np.array([0.0, 0.0, 1.0])


def parameters_of(model: Vehicle | ModelParameters) -> ModelParameters:
    """The array parameters of a vehicle (cached on the vehicle) or the parameters given."""
    if isinstance(model, ModelParameters):
        return model
    cached = model.__dict__.get("_model_parameters")
    if cached is None:
        cached = ModelParameters.from_vehicle(model)
        model.__dict__["_model_parameters"] = cached
    return cached


def _mv(matrix: Array, vector: Array) -> Array:
    """Batched matrix–vector product (…, a, b) @ (…, b) → (…, a).

    A shared (unbatched) matrix takes the fast ``vector @ matrixᵀ`` route."""
    if matrix.ndim == 2:
        return vector @ matrix.T
    return np.einsum("...ij,...j->...i", matrix, vector)


def restoring_wrench(params: ModelParameters, rotation: Array) -> Array:
    """Gravity and buoyancy wrench about O_B in the body frame, (…, 6), N and N·m.

    Seed Eqs. 2.34–2.35: the returned vector is −g(η), i.e. the force
    (W − B) Rᵀe3 and the moment r_G × (W Rᵀe3) − r_B × (B Rᵀe3); rotation (…, 3, 3)
    is body → earth (NED, z down).
    """
    down = rotation[..., 2, :]  # Rᵀ e3: the earth's "down" in body coordinates
    w = np.asarray(params.weight)[..., None]
    b = np.asarray(params.buoyancy)[..., None]
    force = (w - b) * down
    moment = -cross3(params.cb, b * down)
    if params.has_cg_offset:
        moment = moment + cross3(params.cg, w * down)
    return np.concatenate([force, moment], axis=-1)


def fluid_twist(params: ModelParameters, rotation: Array, twist: Array) -> Array:
    """Twist relative to the water, ξ_r = (ν − Rᵀ v_c, Ω), (…, 6)."""
    if not params.has_current:
        return twist
    nu_c = np.einsum("...ji,...j->...i", rotation, np.broadcast_to(params.current,
                                                                    rotation.shape[:-1]))
    return np.concatenate([twist[..., :3] - nu_c, twist[..., 3:]], axis=-1)


def damping_wrench(
    params: ModelParameters, relative_twist: Array, drag_coefficients: Array | None = None
) -> Array:
    """Dissipative wrench D_L ξ_r + D_Q(ξ_r), (…, 6), to be subtracted (seed Eq. 2.76).

    D_Q(ξ)_i = D_i ξ_i |ξ_i|, D_i from the speed tables at |ξ_i| unless
    ``drag_coefficients`` (…, 6) fixes them (e.g. at a segment's mean speed).
    """
    coeff = (params.drag_coefficients(relative_twist) if drag_coefficients is None
             else drag_coefficients)
    return _mv(params.linear_damping, relative_twist) + coeff * relative_twist * np.abs(
        relative_twist)


def _rhs_without_inertia(
    params: ModelParameters, rotation: Array, twist: Array,
    drag_coefficients: Array | None = None,
) -> Array:
    """All body-frame terms except G ξ̇ and the control wrench, (…, 6)."""
    rel = fluid_twist(params, rotation, twist)
    if params.has_current:
        out = coadjoint(twist, _mv(params.rigid_metric, twist))
        out = out + coadjoint(rel, _mv(params.added_mass, rel))
    else:
        # ξ_r = ξ: the two Kirchhoff terms combine into ad_ξᵀ G ξ
        out = coadjoint(twist, _mv(params.metric, twist))
    if params.has_current:
        nu_c = twist[..., :3] - rel[..., :3]
        transport = np.concatenate(
            [cross3(twist[..., 3:], nu_c), np.zeros(twist.shape[:-1] + (3,))], axis=-1)
        out = out - _mv(params.added_mass, transport)
    out = out - damping_wrench(params, rel, drag_coefficients)
    return out + restoring_wrench(params, rotation)


def body_acceleration(
    vehicle: Vehicle | ModelParameters,
    rotation: Any,
    twist: Any,
    wrench: Any,
    *,
    drag_coefficients: Array | None = None,
) -> Array:
    """Body acceleration ξ̇ (…, 6) of the full nonlinear model.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters (batched parameters give a batched result).
    rotation : (…, 3, 3) body → earth rotation (NED).
    twist : (…, 6) body twist (ν, Ω), m/s and rad/s.
    wrench : (…, 6) control wrench (force N, moment N·m) in the body frame about O_B.
    drag_coefficients : optional (…, 6) quadratic drag coefficients overriding the tables.
    """
    params = parameters_of(vehicle)
    rotation = as_array(rotation, "rotation", (*([None] * (np.ndim(rotation) - 2)), 3, 3))
    twist = as_array(twist, "twist", (*([None] * (np.ndim(twist) - 1)), 6))
    wrench = as_array(wrench, "wrench", (*([None] * (np.ndim(wrench) - 1)), 6))
    return _mv(params.metric_inv,
               _rhs_without_inertia(params, rotation, twist, drag_coefficients) + wrench)


def acceleration_unchecked(params: ModelParameters, rotation: Array, twist: Array,
                           wrench: Array) -> Array:
    """:func:`body_acceleration` without input checks, for the integrators' inner loop."""
    return _mv(params.metric_inv, _rhs_without_inertia(params, rotation, twist) + wrench)


def inverse_dynamics(
    vehicle: Vehicle | ModelParameters,
    rotation: Any,
    twist: Any,
    acceleration: Any,
    *,
    drag_coefficients: Array | None = None,
) -> Array:
    """Control wrench (…, 6) that produces ``acceleration`` at this state.

    The exact inverse of :func:`body_acceleration` (same terms, one definition):
    w = G ξ̇ − [ad_ξᵀ M_RB ξ + ad_ξrᵀ M_A ξ_r − … − D(ξ_r) + w_rest(R)].
    Along a kinematic motion ξ = V ṡ, ξ̇ = V s̈ this is the dynamic control of seed
    Eqs. 4.10 / 5.44 including the potential-force compensation of Eq. 5.46.
    """
    params = parameters_of(vehicle)
    rotation = np.asarray(rotation, dtype=float)
    twist = np.asarray(twist, dtype=float)
    acceleration = np.asarray(acceleration, dtype=float)
    return _mv(params.metric, acceleration) - _rhs_without_inertia(
        params, rotation, twist, drag_coefficients)


def kinetic_energy(vehicle: Vehicle | ModelParameters, twist: Any) -> Array:
    """T = ½ ξᵀ G ξ (…,), J (seed Eq. 2.45)."""
    params = parameters_of(vehicle)
    twist = np.asarray(twist, dtype=float)
    return 0.5 * np.einsum("...i,...i->...", twist, _mv(params.metric, twist))


def spatial_momentum(vehicle: Vehicle | ModelParameters, rotation: Any, position: Any,
                     twist: Any) -> Array:
    """Momentum (p, π) in the earth frame, (…, 6): p = R P, π = R Π + b × p (seed §2.4.1).

    Conserved in the absence of external forces (no drag, W = B, CG = CB, no control).
    """
    params = parameters_of(vehicle)
    rotation = np.asarray(rotation, dtype=float)
    position = np.asarray(position, dtype=float)
    mu = _mv(params.metric, np.asarray(twist, dtype=float))
    p = _mv(rotation, mu[..., :3])
    pi = _mv(rotation, mu[..., 3:]) + cross3(position, p)
    return np.concatenate([p, pi], axis=-1)
