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

The terms are written once, in compiled code (:mod:`geoauv.dynamics.compiled`); the
functions here validate and broadcast their arguments and call it.  The planner
(inverse dynamics), the allocator and the simulator all go through them; no formula
of the dynamics is written anywhere else.  Every function accepts a leading batch
axis (…) on all its state arguments and on the parameters.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array
from ..geometry.se3 import coadjoint
from ..geometry.so3 import cross3
from ..vehicle.model import Vehicle
from . import compiled
from .compiled import flat, members, pack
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


#: id(vehicle) → (weak reference to the vehicle, its parameters): the parameters of
#: every live vehicle, built once; an entry leaves when its vehicle is collected.
_PARAMETERS: dict[int, tuple[weakref.ref[Vehicle], ModelParameters]] = {}


def parameters_of(model: Vehicle | ModelParameters) -> ModelParameters:
    """The array parameters of a vehicle, or the parameters given.

    Parameters
    ----------
    model : Vehicle or ModelParameters
        A vehicle (its parameters are built once per vehicle object and kept while it
        lives) or parameters (returned as they are).

    Returns
    -------
    ModelParameters
        The parameters the dynamics functions consume.
    """
    if isinstance(model, ModelParameters):
        return model
    key = id(model)
    entry = _PARAMETERS.get(key)
    if entry is not None and entry[0]() is model:
        return entry[1]
    params = ModelParameters.from_vehicle(model)

    def forget(_: object, key: int = key) -> None:
        _PARAMETERS.pop(key, None)

    _PARAMETERS[key] = (weakref.ref(model, forget), params)
    return params


def _mv(matrix: Array, vector: Array) -> Array:
    """Batched matrix–vector product (…, a, b) @ (…, b) → (…, a)."""
    if matrix.ndim == 2:
        return vector @ matrix.T
    return np.einsum("...ij,...j->...i", matrix, vector)


def _apply(kernel: Any, params: ModelParameters, rotation: Array, twist: Array,
           third: Array, drag_coefficients: Array | None) -> Array:
    """Run a compiled many-state kernel of :mod:`.compiled` with numpy broadcasting of
    the states, the parameters' batch axis and the drag coefficients."""
    rows, tx, ty, tn, flags = pack(params)
    shape, dc, use_dc = _broadcast(params, drag_coefficients, rotation.shape[:-2],
                                   twist.shape[:-1], third.shape[:-1])
    out = np.empty((dc.shape[0], 6))
    kernel(rows, members(params, shape), tx, ty, tn, flags, flat(rotation, shape, (3, 3)),
           flat(twist, shape, (6,)), flat(third, shape, (6,)), dc, use_dc, out)
    return out.reshape(shape + (6,))


def _broadcast(params: ModelParameters, drag_coefficients: Array | None,
               *state_shapes: tuple[int, ...]) -> tuple[tuple[int, ...], Array, bool]:
    """The batch shape the states, the parameters and the drag coefficients broadcast
    to; the drag coefficients flattened to it, (n, 6) (zeros when None); whether they
    replace the drag tables."""
    shapes = [*state_shapes, params.batch_shape]
    if drag_coefficients is not None:
        drag_coefficients = np.asarray(drag_coefficients, dtype=float)
        shapes.append(drag_coefficients.shape[:-1])
    shape = np.broadcast_shapes(*shapes)
    n = int(np.prod(shape, dtype=int))
    dc = np.zeros((n, 6)) if drag_coefficients is None else flat(drag_coefficients, shape, (6,))
    return shape, dc, drag_coefficients is not None


def restoring_wrench(params: ModelParameters, rotation: Array) -> Array:
    """Gravity and buoyancy wrench about O_B in the body frame (seed Eqs. 2.34–2.35).

    The returned vector is −g(η), i.e. the force (W − B) Rᵀe3 and the moment
    r_G × (W Rᵀe3) − r_B × (B Rᵀe3), computed by the compiled model
    (:func:`geoauv.dynamics.compiled.restoring_many`).

    Parameters
    ----------
    params : ModelParameters
        One model or a batch.
    rotation : (…, 3, 3) array
        Body → earth rotations (NED, z down).

    Returns
    -------
    (…, 6) ndarray
        N and N·m.
    """
    rows, _, _, _, flags = pack(params)
    rotation = np.asarray(rotation, dtype=float)
    shape = np.broadcast_shapes(rotation.shape[:-2], params.batch_shape)
    out = np.empty((int(np.prod(shape, dtype=int)), 6))
    compiled.restoring_many(rows, members(params, shape), flags,
                            flat(rotation, shape, (3, 3)), out)
    return out.reshape(shape + (6,))


def fluid_twist(params: ModelParameters, rotation: Array, twist: Array) -> Array:
    """Twist relative to the water, ξ_r = (ν − Rᵀ v_c, Ω).

    Parameters
    ----------
    params : ModelParameters
        The model (its ``current`` v_c, earth frame).
    rotation : (…, 3, 3) array
        Body → earth rotations.
    twist : (…, 6) array
        Body twists.

    Returns
    -------
    (…, 6) ndarray
        ξ_r (``twist`` itself when there is no current).
    """
    if not params.has_current:
        return twist
    nu_c = np.einsum("...ji,...j->...i", rotation, np.broadcast_to(params.current,
                                                                    rotation.shape[:-1]))
    return np.concatenate([twist[..., :3] - nu_c, twist[..., 3:]], axis=-1)


def damping_wrench(
    params: ModelParameters, relative_twist: Array, drag_coefficients: Array | None = None
) -> Array:
    """Dissipative wrench D_L ξ_r + D_Q(ξ_r), to be subtracted (seed Eq. 2.76).

    D_Q(ξ)_i = D_i ξ_i |ξ_i|, D_i from the speed tables at |ξ_i| unless
    ``drag_coefficients`` fixes them (e.g. at a segment's mean speed).  Computed by the
    compiled model (:func:`geoauv.dynamics.compiled.damping_many`).

    Parameters
    ----------
    params : ModelParameters
        One model or a batch.
    relative_twist : (…, 6) array
        ξ_r, the twist relative to the water.
    drag_coefficients : (…, 6) array, optional
        Quadratic drag coefficients replacing the tables.

    Returns
    -------
    (…, 6) ndarray
        N and N·m.
    """
    rows, tx, ty, tn, _ = pack(params)
    rel = np.asarray(relative_twist, dtype=float)
    shape, dc, use_dc = _broadcast(params, drag_coefficients, rel.shape[:-1])
    out = np.empty((dc.shape[0], 6))
    compiled.damping_many(rows, members(params, shape), tx, ty, tn, flat(rel, shape, (6,)),
                          dc, use_dc, out)
    return out.reshape(shape + (6,))


def body_acceleration(
    vehicle: Vehicle | ModelParameters,
    rotation: Any,
    twist: Any,
    wrench: Any,
    *,
    drag_coefficients: Array | None = None,
) -> Array:
    """Body acceleration ξ̇ of the full nonlinear model.

    The terms are those of :func:`geoauv.dynamics.compiled.rhs_into` (the one model),
    evaluated state by state in compiled code.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (batched parameters give a batched result).
    rotation : (…, 3, 3) array
        Body → earth rotation (NED).
    twist : (…, 6) array
        Body twist (ν, Ω), m/s and rad/s.
    wrench : (…, 6) array
        Control wrench (force N, moment N·m) in the body frame about O_B.
    drag_coefficients : (…, 6) array, optional
        Quadratic drag coefficients overriding the tables.

    Returns
    -------
    (…, 6) ndarray
        ξ̇, m/s² and rad/s², the arguments broadcast together.

    Raises
    ------
    InputError
        An argument of the wrong shape or not finite.
    """
    params = parameters_of(vehicle)
    rotation = as_array(rotation, "rotation", (*([None] * (np.ndim(rotation) - 2)), 3, 3))
    twist = as_array(twist, "twist", (*([None] * (np.ndim(twist) - 1)), 6))
    wrench = as_array(wrench, "wrench", (*([None] * (np.ndim(wrench) - 1)), 6))
    return _apply(compiled.accel_many, params, rotation, twist, wrench, drag_coefficients)


def inverse_dynamics(
    vehicle: Vehicle | ModelParameters,
    rotation: Any,
    twist: Any,
    acceleration: Any,
    *,
    drag_coefficients: Array | None = None,
) -> Array:
    """Control wrench that produces ``acceleration`` at this state.

    The exact inverse of :func:`body_acceleration` (same terms, one definition):
    w = G ξ̇ − [ad_ξᵀ M_RB ξ + ad_ξrᵀ M_A ξ_r − … − D(ξ_r) + w_rest(R)].  Along a
    kinematic motion ξ = V ṡ, ξ̇ = V s̈ this is the dynamic control of seed Eqs. 4.10 /
    5.44 including the potential-force compensation of Eq. 5.46.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (batched parameters give a batched result).
    rotation : (…, 3, 3) array
        Body → earth rotation.
    twist : (…, 6) array
        Body twist.
    acceleration : (…, 6) array
        Wanted body acceleration ξ̇.
    drag_coefficients : (…, 6) array, optional
        Quadratic drag coefficients overriding the tables.

    Returns
    -------
    (…, 6) ndarray
        The control wrench, N and N·m.
    """
    params = parameters_of(vehicle)
    rotation = np.asarray(rotation, dtype=float)
    twist = np.asarray(twist, dtype=float)
    acceleration = np.asarray(acceleration, dtype=float)
    return _apply(compiled.inverse_many, params, rotation, twist, acceleration,
                  drag_coefficients)


def kinetic_energy(vehicle: Vehicle | ModelParameters, twist: Any) -> Array:
    """T = ½ ξᵀ G ξ (seed Eq. 2.45).

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (batched parameters give a batched result).
    twist : (…, 6) array
        Body twists.

    Returns
    -------
    (…,) ndarray
        J.
    """
    params = parameters_of(vehicle)
    twist = np.asarray(twist, dtype=float)
    return 0.5 * np.einsum("...i,...i->...", twist, _mv(params.metric, twist))


def spatial_momentum(vehicle: Vehicle | ModelParameters, rotation: Any, position: Any,
                     twist: Any) -> Array:
    """Momentum (p, π) in the earth frame: p = R P, π = R Π + b × p (seed §2.4.1).

    Conserved in the absence of external forces (no drag, W = B, CG = CB, no control).

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (batched parameters give a batched result).
    rotation : (…, 3, 3) array
        Body → earth rotations.
    position : (…, 3) array
        Positions of O_B, m.
    twist : (…, 6) array
        Body twists.

    Returns
    -------
    (…, 6) ndarray
        (p, π), N·s and N·m·s.
    """
    params = parameters_of(vehicle)
    rotation = np.asarray(rotation, dtype=float)
    position = np.asarray(position, dtype=float)
    mu = _mv(params.metric, np.asarray(twist, dtype=float))
    p = _mv(rotation, mu[..., :3])
    pi = _mv(rotation, mu[..., 3:]) + cross3(position, p)
    return np.concatenate([p, pi], axis=-1)
