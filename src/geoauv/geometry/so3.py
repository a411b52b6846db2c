"""SO(3): hat/vee, exponential, logarithm and Jacobians in closed form.

Frames, units and orderings follow ``docs/conventions.md``. Every function is a plain
function on numpy arrays and is vectorised over any leading batch axes: a ``(..., 3)``
input gives a ``(..., 3, 3)`` output with the same leading axes, and so on. No
function loops over the batch in Python.

Numerical safety
----------------
The closed forms contain coefficients such as ``(θ - sin θ) / θ³`` that are 0/0 at
θ = 0 and lose accuracy to cancellation well before that (the relative error of the
closed form grows like ``eps / θ²``). Each coefficient is therefore evaluated from its
Taylor series in ``θ²`` below a threshold between 1 and 3 rad (chosen per coefficient
so that the closed form above it is accurate to ~1e-15 relative; the series has enough
terms for a truncation error below 1e-17) and from the closed form, written without
cancellation where possible, above it. Checked against 100-digit arithmetic on a dense
sample of θ in [1e-12, 1e5], every coefficient is within 5e-16 relative of exact.

The logarithm measures the angle with ``atan2(sin θ, cos θ)`` (accurate at 0 and at π)
and takes the axis from the symmetric part of ``R`` once θ > π/2, so it stays accurate
up to and including θ = π.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from math import comb, factorial

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import fail

__all__ = [
    "cross3",
    "rotation_angle",
    "hat3",
    "vee3",
    "exp_so3",
    "log_so3",
    "left_jacobian_so3",
    "left_jacobian_inv_so3",
    "right_jacobian_so3",
    "right_jacobian_inv_so3",
    "project_to_so3",
]

# --------------------------------------------------------------------------------------
# Coefficient functions of θ (shared with se3.py)
# --------------------------------------------------------------------------------------

# Each coefficient uses its Taylor series below its own angle (rad), chosen so that the
# closed form above it loses less than ~1e-15 to cancellation; 16 terms are more than
# enough on each interval for a truncation error below 1e-17.
_N_TERMS = 16
_LIM_A = 1.0
_LIM_B = 1.0
_LIM_C = 2.0
_LIM_D = 3.0
_LIM_E = 3.0
_LIM_G = 1.5


def _bernoulli(n_max: int) -> list[Fraction]:
    """Exact Bernoulli numbers B_0..B_n_max (B_1 = -1/2)."""
    b = [Fraction(1)]
    for m in range(1, n_max + 1):
        b.append(-sum((comb(m + 1, k) * b[k] for k in range(m)), Fraction(0)) / (m + 1))
    return b


_B = _bernoulli(2 * _N_TERMS + 2)

# Series coefficients in t = θ²: f(θ) = Σ_k coeff[k] t^k.
# sin θ / θ
_SER_A = [float(Fraction((-1) ** k, factorial(2 * k + 1))) for k in range(_N_TERMS)]
# (1 - cos θ) / θ²
_SER_B = [float(Fraction((-1) ** k, factorial(2 * k + 2))) for k in range(_N_TERMS)]
# (θ - sin θ) / θ³
_SER_C = [float(Fraction((-1) ** k, factorial(2 * k + 3))) for k in range(_N_TERMS)]
# (cos θ - 1 + θ²/2) / θ⁴
_SER_D = [float(Fraction((-1) ** k, factorial(2 * k + 4))) for k in range(_N_TERMS)]
# (2θ - 3 sin θ + θ cos θ) / (2 θ⁵)
_SER_E = [float(Fraction((-1) ** k * (k + 1), factorial(2 * k + 5))) for k in range(_N_TERMS)]
# (1 - (θ/2) cot(θ/2)) / θ²  =  Σ_{n≥1} |B_2n| θ^(2n-2) / (2n)!
_SER_G = [float(abs(_B[2 * n]) / factorial(2 * n)) for n in range(1, _N_TERMS + 1)]


def _horner(t: NDArray[np.float64], coeffs: Sequence[float]) -> NDArray[np.float64]:
    out = np.full_like(t, coeffs[-1])
    for c in coeffs[-2::-1]:
        out = out * t + c
    return out


def _split(theta: NDArray[np.float64], limit: float) -> tuple[
        NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Mask θ < limit of the series region, θ² there (0 elsewhere), θ elsewhere (1 there)."""
    small = theta < limit
    t = np.where(small, theta * theta, 0.0)
    safe = np.where(small, 1.0, theta)
    return small, t, safe


def coeff_a(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sin θ / θ`` (→ 1 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), θ ≥ 0.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.
    """
    small, t, s = _split(theta, _LIM_A)
    return np.where(small, _horner(t, _SER_A), np.sin(s) / s)


def coeff_b(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(1 - cos θ) / θ²`` (→ 1/2 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), θ ≥ 0.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.
    """
    small, t, s = _split(theta, _LIM_B)
    h = np.sin(0.5 * s) / s
    return np.where(small, _horner(t, _SER_B), 2.0 * h * h)


def coeff_c(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(θ - sin θ) / θ³`` (→ 1/6 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), θ ≥ 0.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.
    """
    small, t, s = _split(theta, _LIM_C)
    return np.where(small, _horner(t, _SER_C), (s - np.sin(s)) / s**3)


def coeff_d(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(cos θ - 1 + θ²/2) / θ⁴`` (→ 1/24 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), θ ≥ 0.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.
    """
    small, t, s = _split(theta, _LIM_D)
    h = np.sin(0.5 * s)
    return np.where(small, _horner(t, _SER_D), (0.5 * s * s - 2.0 * h * h) / s**4)


def coeff_e(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(2θ - 3 sin θ + θ cos θ) / (2θ⁵)`` (→ 1/120 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), θ ≥ 0.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.
    """
    small, t, s = _split(theta, _LIM_E)
    closed = (2.0 * s - 3.0 * np.sin(s) + s * np.cos(s)) / (2.0 * s**5)
    return np.where(small, _horner(t, _SER_E), closed)


def coeff_g(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(1 - (θ/2) cot(θ/2)) / θ²`` (→ 1/12 at θ = 0), elementwise.

    Parameters
    ----------
    theta : ndarray, shape (...)
        Angle (rad), 0 ≤ θ < 2π.

    Returns
    -------
    ndarray, shape (...)
        The dimensionless coefficient; Taylor series below a threshold angle.

    Singular at θ = 2π (the inverse Jacobians do not exist there).
    """
    small, t, s = _split(theta, _LIM_G)
    half = 0.5 * s
    closed = (1.0 - half * np.cos(half) / np.sin(half)) / (s * s)
    return np.where(small, _horner(t, _SER_G), closed)


# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def _vec(x: ArrayLike, n: int, field: str) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=float)
    if arr.ndim < 1 or arr.shape[-1] != n:
        fail(field, f"an array of shape (..., {n})", f"shape {arr.shape}")
    return arr


def _mat(x: ArrayLike, n: int, field: str) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=float)
    if arr.ndim < 2 or arr.shape[-2:] != (n, n):
        fail(field, f"an array of shape (..., {n}, {n})", f"shape {arr.shape}")
    return arr


def _norm(w: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.sqrt(np.sum(w * w, axis=-1))


def _jacobian(w: NDArray[np.float64], c1: NDArray[np.float64],
              c2: NDArray[np.float64]) -> NDArray[np.float64]:
    """I + c1 ŵ + c2 ŵ² with per-element coefficients.

    Written out entry by entry with ŵ² = w wᵀ − |w|² I: no (…, 3, 3) matrix products,
    which keeps the batch integrator's exponential cheap.
    """
    w = np.asarray(w, dtype=float)
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    sq = x * x + y * y + z * z
    out = np.empty(w.shape[:-1] + (3, 3))
    cx, cy, cz = c1 * x, c1 * y, c1 * z
    bxy, bxz, byz = c2 * x * y, c2 * x * z, c2 * y * z
    out[..., 0, 0] = 1.0 + c2 * (x * x - sq)
    out[..., 1, 1] = 1.0 + c2 * (y * y - sq)
    out[..., 2, 2] = 1.0 + c2 * (z * z - sq)
    out[..., 0, 1] = bxy - cz
    out[..., 1, 0] = bxy + cz
    out[..., 0, 2] = bxz + cy
    out[..., 2, 0] = bxz - cy
    out[..., 1, 2] = byz - cx
    out[..., 2, 1] = byz + cx
    return out


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------


def cross3(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """a × b over the last axis, (…, 3) × (…, 3) → (…, 3) with broadcasting.

    Written out component-wise: ``numpy.cross`` moves axes and converts types on
    every call, which dominates the cost of the batch dynamics.

    Parameters
    ----------
    a, b : array_like, shape (..., 3)
        Vectors, broadcast against each other.

    Returns
    -------
    ndarray, shape (..., 3)
        a × b.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def hat3(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """(…, 3) vector → (…, 3, 3) skew matrix with hat3(w) @ v = w × v.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Vector in any frame (any unit).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Skew-symmetric matrix ŵ, in the same frame and unit, with ŵ v = w × v.
    """
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def vee3(W: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`hat3`: (..., 3, 3) skew matrix → (..., 3) vector.

    Parameters
    ----------
    W : array_like, shape (..., 3, 3)
        Matrix; only its skew-symmetric part ``(W - Wᵀ) / 2`` is used, so that
        ``vee3(hat3(w)) == w`` exactly and, for a rotation ``R`` of angle θ about the
        unit axis n, ``vee3(R) = sin θ · n``.

    Returns
    -------
    ndarray, shape (..., 3)
        The vector w with ``hat3(w) = (W - Wᵀ) / 2``.
    """
    W = _mat(W, 3, "W")
    out = np.empty(W.shape[:-2] + (3,))
    out[..., 0] = 0.5 * (W[..., 2, 1] - W[..., 1, 2])
    out[..., 1] = 0.5 * (W[..., 0, 2] - W[..., 2, 0])
    out[..., 2] = 0.5 * (W[..., 1, 0] - W[..., 0, 1])
    return out


def exp_so3(w: ArrayLike) -> NDArray[np.float64]:
    """Exponential map of SO(3) (Rodrigues' formula).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (rad): angle θ = |w| about the unit axis w / |w|.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        R = exp(ŵ) = I + (sin θ / θ) ŵ + ((1 - cos θ) / θ²) ŵ². If w is a body-frame
        rotation vector, R maps body vectors into the frame the body started in.
    """
    w = _vec(w, 3, "w")
    theta = _norm(w)
    return _jacobian(w, coeff_a(theta), coeff_b(theta))


def log_so3(R: ArrayLike) -> NDArray[np.float64]:
    """Principal logarithm of SO(3).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (assumed orthogonal with det +1; use
        :func:`project_to_so3` first for matrices that have drifted).

    Returns
    -------
    ndarray, shape (..., 3)
        Rotation vector w (rad) with ``exp_so3(w) = R`` and angle |w| ∈ [0, π]. At
        exactly θ = π both ±w are valid; the sign is then that of the (vanishing) skew
        part, or arbitrary.

    Notes
    -----
    The angle is ``atan2(|vee3(R)|, (tr R - 1) / 2)``, accurate over [0, π]. For
    θ ≤ π/2 the axis comes from the skew part, ``w = θ / sin θ · vee3(R)``; for
    θ > π/2 it comes from the symmetric part ``(R + Rᵀ)/2 - cos θ I = (1 - cos θ) n nᵀ``
    (column of the largest diagonal entry, normalised), with the sign fixed by the skew
    part.
    """
    R = _mat(R, 3, "R")
    v = vee3(R)  # sin θ · n
    s = _norm(v)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    theta = np.arctan2(s, c)

    # Skew-part branch (θ ≤ π/2): factor θ / sin θ, series near 0.
    tiny = s < 1e-8
    t = theta * theta
    ratio = np.where(tiny, 1.0 + t / 6.0 + 7.0 * t * t / 360.0,
                     theta / np.where(tiny, 1.0, s))
    w_skew = ratio[..., None] * v

    # Symmetric-part branch (θ > π/2).
    S = 0.5 * (R + np.swapaxes(R, -1, -2)) - c[..., None, None] * np.eye(3)
    diag = np.diagonal(S, axis1=-2, axis2=-1)
    k = np.argmax(diag, axis=-1)
    col = np.take_along_axis(S, k[..., None, None], axis=-1)[..., 0]
    col_norm = _norm(col)
    n = col / np.where(col_norm > 0.0, col_norm, 1.0)[..., None]
    sign = np.where(np.sum(n * v, axis=-1) < 0.0, -1.0, 1.0)
    w_sym = (sign * theta)[..., None] * n

    return np.where((c < 0.0)[..., None], w_sym, w_skew)


def left_jacobian_so3(w: ArrayLike) -> NDArray[np.float64]:
    """Left Jacobian of SO(3).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        J_l(w) = Σ_k ŵᵏ / (k+1)! = I + ((1 - cos θ)/θ²) ŵ + ((θ - sin θ)/θ³) ŵ², so that
        exp(w + δ) ≈ exp(J_l(w) δ) exp(w) for small δ. Dimensionless.
    """
    w = _vec(w, 3, "w")
    theta = _norm(w)
    return _jacobian(w, coeff_b(theta), coeff_c(theta))


def left_jacobian_inv_so3(w: ArrayLike) -> NDArray[np.float64]:
    """Inverse of the left Jacobian of SO(3).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (rad), |w| < 2π (J_l is singular at |w| = 2π).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        J_l(w)⁻¹ = I - ŵ/2 + ((1 - (θ/2) cot(θ/2)) / θ²) ŵ².
    """
    w = _vec(w, 3, "w")
    theta = _norm(w)
    return _jacobian(w, np.full_like(theta, -0.5), coeff_g(theta))


def right_jacobian_so3(w: ArrayLike) -> NDArray[np.float64]:
    """Right Jacobian of SO(3), J_r(w) = J_l(-w).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        J_r(w) = I - ((1 - cos θ)/θ²) ŵ + ((θ - sin θ)/θ³) ŵ², so that
        exp(w + δ) ≈ exp(w) exp(J_r(w) δ) for small δ (body-frame perturbation).
    """
    w = _vec(w, 3, "w")
    theta = _norm(w)
    return _jacobian(w, -coeff_b(theta), coeff_c(theta))


def right_jacobian_inv_so3(w: ArrayLike) -> NDArray[np.float64]:
    """Inverse of the right Jacobian of SO(3), J_r(w)⁻¹ = J_l(-w)⁻¹.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (rad), |w| < 2π.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        J_r(w)⁻¹ = I + ŵ/2 + ((1 - (θ/2) cot(θ/2)) / θ²) ŵ².
    """
    w = _vec(w, 3, "w")
    theta = _norm(w)
    return _jacobian(w, np.full_like(theta, 0.5), coeff_g(theta))


def rotation_angle(Ra: ArrayLike, Rb: ArrayLike) -> NDArray[np.float64]:
    """Angle (rad, in [0, π]) of the rotation Raᵀ Rb taking Ra to Rb, vectorised.

    The attitude error used by every report: ‖log(Raᵀ Rb)‖, robust near 0 and π.

    Parameters
    ----------
    Ra, Rb : array_like, shape (..., 3, 3)
        Rotations, broadcast against each other.

    Returns
    -------
    ndarray, shape (...)
        The angle (rad).
    """
    Ra = np.asarray(Ra, dtype=float)
    Rb = np.asarray(Rb, dtype=float)
    rel = np.einsum("...ji,...jk->...ik", Ra, Rb)
    return np.sqrt(np.sum(log_so3(rel) ** 2, axis=-1))


def project_to_so3(R: ArrayLike) -> NDArray[np.float64]:
    """Nearest rotation matrix in the Frobenius norm.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Any real matrices (typically rotations that have drifted numerically).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        U diag(1, 1, det(U Vᵀ)) Vᵀ from the SVD R = U Σ Vᵀ: orthogonal with det +1.
        For a matrix with negative determinant this is the nearest proper rotation.
    """
    R = _mat(R, 3, "R")
    U, _, Vt = np.linalg.svd(R)
    d = np.sign(np.linalg.det(U @ Vt))
    d = np.where(d == 0.0, 1.0, d)
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt
