"""Open-loop attitude stability of a vehicle held on a planned path.

A plan's dynamic controls compensate the restoring wrench of gravity and buoyancy
along the *nominal* attitude (seed Eqs. 2.34–2.35, 5.46) and give no feedback.  Whether
a small attitude error then decays (oscillates about the path) or grows depends on the
restoring moment's linearisation about the nominal attitude R.

With a = Rᵀe3 (earth "down" in body coordinates) and c = B r_B − W r_G, the restoring
moment is τ(R) = (W r_G − B r_B) × a = a × c.  A body-frame attitude error δ,
R → R exp(δ̂), turns a into a + a × δ, so

    τ(δ) − τ(0) = −K δ,      K = a cᵀ − (a·c) I,

and the restoring force (W − B) a changes by (W − B) a × δ.  Held by a feed-forward
wrench fixed along the path, the error obeys G ẍ = −K₆ x with
K₆ = [[0, −(W − B) â], [0, K]] (x = (position, attitude) error): the translations are
neutral and the attitude block M = (G⁻¹)₂₁ K₆,₁₂ + (G⁻¹)₂₂ K decides.  M a = 0 always
(turning about the vertical changes nothing); its two other eigenvalues μ are the
squared natural frequencies of the attitude error: μ > 0 stable (a pendulum), μ < 0
unstable, growing like exp(√−μ · t).  For ODIN (CB 7 mm above the CG, seed Table 2)
μ = (B·0.007 / j) cos φ at tilt φ: stable below 90°, an inverted pendulum above.

:func:`attitude_margin` returns the smaller μ (1/s²), :func:`divergence_rate` the
growth rate √max(0, −μ) (1/s).  The planner bounds μ from below along every candidate
chain (:mod:`geoauv.planning.planner`); verdicts report where a flown path was unstable.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..errors import InputError
from .parameters import ModelParameters

__all__ = ["attitude_margin", "divergence_rate", "level_margin", "margin_lipschitz"]

Array = NDArray[np.float64]


def _single(params: ModelParameters) -> ModelParameters:
    if params.batch_shape:
        raise InputError("params: expected unbatched parameters, found a batch of "
                         f"{params.batch_shape[0]}")
    return params


def attitude_margin(params: ModelParameters, rotation: Array) -> Array:
    """Smaller nonzero eigenvalue μ (1/s²) of the attitude-error stiffness along R.

    Parameters
    ----------
    params : ModelParameters
        Unbatched model parameters.
    rotation : (…, 3, 3) array
        Body → earth rotations (NED).

    Returns
    -------
    (…,) ndarray
        μ in 1/s²: positive where the restoring moment rights the vehicle, negative where
        it tips it over (complex pairs count by their real part minus |imaginary part|,
        so a flutter is never called stable).
    """
    p = _single(params)
    rot = np.asarray(rotation, dtype=float)
    w, b = float(p.weight), float(p.buoyancy)
    c = b * np.asarray(p.cb, dtype=float) - w * np.asarray(p.cg, dtype=float)
    ginv = np.ascontiguousarray(p.metric_inv, dtype=float)
    down = np.ascontiguousarray(rot[..., 2, :].reshape(-1, 3))      # Rᵀ e3 per rotation
    out = np.empty(down.shape[0])
    _margins(down, c, w - b, ginv, out)
    return out.reshape(rot.shape[:-2])


@jit(group="planner")
def _margins(down: Array, c: Array, net: float, ginv: Array, out: Array) -> None:
    """μ for each row a of ``down``: M = G⁻¹₂₁ (−(W − B) â) + G⁻¹₂₂ (a cᵀ − (a·c) I).

    M a = 0, so the characteristic polynomial is λ (λ² − tr M λ + m₂) and
    μ = ½ (tr M − √|tr² − 4 m₂|)."""
    m = np.empty((3, 3))
    k = np.empty((3, 3))
    h = np.empty((3, 3))
    for n in range(down.shape[0]):
        a0, a1, a2 = down[n, 0], down[n, 1], down[n, 2]
        ac = a0 * c[0] + a1 * c[1] + a2 * c[2]
        for i in range(3):
            for j in range(3):
                k[i, j] = down[n, i] * c[j] - (ac if i == j else 0.0)
        h[0, 0], h[0, 1], h[0, 2] = 0.0, net * a2, -net * a1      # −(W − B) â
        h[1, 0], h[1, 1], h[1, 2] = -net * a2, 0.0, net * a0
        h[2, 0], h[2, 1], h[2, 2] = net * a1, -net * a0, 0.0
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for q in range(3):
                    acc += ginv[3 + i, q] * h[q, j] + ginv[3 + i, 3 + q] * k[q, j]
                m[i, j] = acc
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        m2 = (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0] + m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
              + m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
        out[n] = 0.5 * (tr - np.sqrt(abs(tr * tr - 4.0 * m2)))


def divergence_rate(params: ModelParameters, rotation: Array) -> Array:
    """Growth rate √max(0, −μ) (1/s) of an attitude error held open loop at R.

    Parameters
    ----------
    params : ModelParameters
        Unbatched model parameters.
    rotation : (…, 3, 3) array
        Body → earth rotations (NED).

    Returns
    -------
    (…,) ndarray
        The rate in 1/s, 0 where the attitude is righting (:func:`attitude_margin` ≥ 0).
    """
    mu = attitude_margin(params, rotation)
    return np.sqrt(np.maximum(0.0, -mu))


def level_margin(params: ModelParameters) -> float:
    """μ at the level attitude (R = I): the vehicle's righting stiffness at rest.

    Parameters
    ----------
    params : ModelParameters
        Unbatched model parameters.

    Returns
    -------
    float
        :func:`attitude_margin` at R = I, 1/s².
    """
    return float(attitude_margin(params, np.eye(3)))


def margin_lipschitz(params: ModelParameters) -> float:
    """How fast μ can change as the attitude turns: max |dμ/dθ| (1/s² per rad) over
    every direction of "down" in body coordinates and every direction of turning.

    μ depends on the attitude only through a = Rᵀe3, and a turns by at most the angle
    the body turns, so between two poses of a path a rotation θ apart μ changes by at
    most this constant times θ: the bound the planner's path check uses between its
    samples (:class:`geoauv.planning.planner.PathLimits`).  Estimated by central
    differences (step 10⁻⁴ rad, two tangent directions) at 4,096 points spread evenly
    over the sphere (a Fibonacci lattice), then raised by a quarter to cover the space
    between them.

    Parameters
    ----------
    params : ModelParameters
        Unbatched model parameters.

    Returns
    -------
    float
        The constant, 1/s² per rad.
    """
    p = _single(params)
    w, b = float(p.weight), float(p.buoyancy)
    c = b * np.asarray(p.cb, dtype=float) - w * np.asarray(p.cg, dtype=float)
    ginv = np.ascontiguousarray(p.metric_inv, dtype=float)
    return _lipschitz(tuple(c), w - b, tuple(ginv.ravel()))


@functools.lru_cache(maxsize=64)
def _lipschitz(c: tuple[float, ...], net: float, ginv_flat: tuple[float, ...]) -> float:
    n = 4096
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * k
    r = np.sqrt(1.0 - z * z)
    a = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    helper = np.where(np.abs(a[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    t1 = np.cross(a, helper)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(a, t1)
    h = 1e-4
    cc, ginv = np.array(c), np.array(ginv_flat).reshape(6, 6)
    best = 0.0
    for t in (t1, t2):
        plus = a * np.cos(h) + t * np.sin(h)
        minus = a * np.cos(h) - t * np.sin(h)
        mp, mm = np.empty(n), np.empty(n)
        _margins(np.ascontiguousarray(plus), cc, net, ginv, mp)
        _margins(np.ascontiguousarray(minus), cc, net, ginv, mm)
        best = max(best, float(np.max(np.abs(mp - mm))) / (2 * h))
    return 1.25 * best
