"""SE(3): twists, poses, exponential, logarithm, adjoints and Jacobians.

Plain functions on numpy arrays, vectorised over leading batch axes, with the
conventions of ``docs/conventions.md``:

- a pose g = (R, b) is a rotation ``R`` (..., 3, 3), body → earth, and the position
  ``b`` (..., 3) of O_B in the earth frame (m); as a matrix g = [[R, b], [0, 1]];
- a twist ξ = (ν, Ω) (..., 6) is a body-frame twist, linear part first (m/s, or m for
  a displacement), angular part second (rad/s, or rad); ξ̂ = [[Ω̂, ν], [0, 0]];
- ad_ξ = [[Ω̂, ν̂], [0, Ω̂]] and Ad_g = [[R, b̂ R], [0, R]] in that ordering.

Poses are passed as separate ``(R, b)`` arrays rather than 4×4 matrices;
:func:`pose_matrix` and :func:`exp_matrix` build the 4×4 form when it is wanted.
Coefficients that are 0/0 at zero angle come from their Taylor series at small angles (see
:mod:`geoauv.geometry.so3`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arithmetic import any_exact, assemble_twist, cross, twist_components
from .so3 import (
    _mat,
    _norm,
    _vec,
    coeff_b,
    coeff_c,
    coeff_d,
    coeff_e,
    coeff_g,
    cross3,
    exp_so3,
    hat3,
    log_so3,
    right_jacobian_inv_so3,
    right_jacobian_so3,
    vee3,
)

__all__ = [
    "coadjoint",
    "hat",
    "vee",
    "exp",
    "exp_matrix",
    "log",
    "ad",
    "bracket",
    "Ad",
    "pose_matrix",
    "compose",
    "inverse",
    "log_error",
    "right_jacobian_se3",
    "right_jacobian_inv_se3",
]


def _mv(M: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Batched matrix–vector product (..., n, m) @ (..., m) → (..., n)."""
    out: NDArray[np.float64] = (M @ v[..., None])[..., 0]
    return out


def _swap(M: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.swapaxes(M, -1, -2)


def _blocks(a: NDArray[np.float64], b: NDArray[np.float64],
            d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Assemble [[a, b], [0, d]] from (..., 3, 3) blocks (broadcast)."""
    shape = np.broadcast_shapes(a.shape, b.shape, d.shape)[:-2]
    out = np.zeros(shape + (6, 6))
    out[..., :3, :3] = a
    out[..., :3, 3:] = b
    out[..., 3:, 3:] = d
    return out


def _pose(R: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return _mat(R, 3, "R"), _vec(b, 3, "b")


def hat(xi: ArrayLike) -> NDArray[np.float64]:
    """Twist (..., 6) → its 4×4 matrix ξ̂ = [[Ω̂, ν], [0, 0]] in se(3).

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Body-frame twist ξ = (ν, Ω): linear part (m/s or m), angular part (rad/s or rad).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        The matrix ξ̂, same units as ``xi``.
    """
    xi = _vec(xi, 6, "xi")
    out = np.zeros(xi.shape[:-1] + (4, 4))
    out[..., :3, :3] = hat3(xi[..., 3:])
    out[..., :3, 3] = xi[..., :3]
    return out


def vee(X: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`hat`: (..., 4, 4) → twist (..., 6) = (ν, Ω).

    Parameters
    ----------
    X : array_like, shape (..., 4, 4)
        Element of se(3). ν is read from ``X[..., :3, 3]``, Ω from the skew part of
        ``X[..., :3, :3]`` (see :func:`geoauv.geometry.so3.vee3`); the last row is
        ignored.

    Returns
    -------
    ndarray, shape (..., 6)
        The twist ξ = (ν, Ω).
    """
    X = _mat(X, 4, "X")
    return np.concatenate([X[..., :3, 3], vee3(X[..., :3, :3])], axis=-1)


def exp(xi: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exponential map of SE(3): the pose reached by following ξ for unit time.

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Body-frame twist (displacement) ξ = (ν, Ω): ν in m, Ω in rad.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        exp_so3(Ω).
    b : ndarray, shape (..., 3)
        J_l(Ω) ν (m), with J_l the left Jacobian of SO(3), so that
        [[R, b], [0, 1]] = expm(ξ̂). A motion g(s) = g0 · exp(s ξ) keeps the twist ξ
        constant in the body frame.
    """
    xi = _vec(xi, 6, "xi")
    nu = xi[..., :3]
    om = xi[..., 3:]
    theta = _norm(om)
    c1 = coeff_b(theta)[..., None]
    c2 = coeff_c(theta)[..., None]
    on = cross3(om, nu)
    b = nu + c1 * on + c2 * cross3(om, on)
    return exp_so3(om), b


def exp_matrix(xi: ArrayLike) -> NDArray[np.float64]:
    """Exponential map of SE(3) as a 4×4 homogeneous matrix.

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Body-frame twist ξ = (ν, Ω): ν in m, Ω in rad.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        expm(ξ̂) = [[R, b], [0, 1]] with (R, b) = :func:`exp` (ξ).
    """
    return pose_matrix(*exp(xi))


def log(R: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Principal logarithm of SE(3).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).
    b : array_like, shape (..., 3)
        Position (m), earth frame. Broadcast against ``R``'s leading axes.

    Returns
    -------
    ndarray, shape (..., 6)
        ξ = (ν, Ω) with Ω = log_so3(R) (rad, |Ω| ∈ [0, π]) and ν = J_l(Ω)⁻¹ b (m), so
        that ``exp(log(R, b)) == (R, b)``.
    """
    R, b = _pose(R, b)
    om = log_so3(R)
    om, b = np.broadcast_arrays(om, b)
    ob = cross3(om, b)
    g = coeff_g(_norm(om))[..., None]
    nu = b - 0.5 * ob + g * cross3(om, ob)
    return np.concatenate([nu, om], axis=-1)


def ad(xi: ArrayLike) -> NDArray[np.float64]:
    """Adjoint of se(3): the 6×6 matrix of the bracket with ξ.

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Twist ξ = (ν, Ω).

    Returns
    -------
    ndarray, shape (..., 6, 6)
        ad_ξ = [[Ω̂, ν̂], [0, Ω̂]] (seed Eq. 5.10), so that ad_ξ η = [ξ, η] =
        vee(ξ̂ η̂ - η̂ ξ̂).
    """
    xi = _vec(xi, 6, "xi")
    W = hat3(xi[..., 3:])
    return _blocks(W, hat3(xi[..., :3]), W)


def bracket(x: Any, y: Any) -> Any:
    """Lie bracket of two twists, [x, y] = ad_x y (seed Eq. 5.10).

    The one definition, for both arithmetics (:mod:`geoauv.geometry.arithmetic`).

    Parameters
    ----------
    x, y : array_like, shape (..., 6), or sympy 6×1 Matrices
        Twists (ν, Ω), broadcast against each other.

    Returns
    -------
    ndarray, shape (..., 6), or sympy.Matrix (6, 1) when either operand is exact
        (Ω_x × ν_y - Ω_y × ν_x, Ω_x × Ω_y), equal to ``ad(x) @ y`` and to the matrix
        commutator vee(x̂ ŷ - ŷ x̂). E.g. [X1, X5] = X3 with X_i = eye(6)[i - 1].
    """
    if any_exact(x, y):
        a, b = twist_components(x), twist_components(y)
        nx, ox, ny, oy = a[:3], a[3:], b[:3], b[3:]
        linear = [c1 - c2 for c1, c2 in zip(cross(ox, ny), cross(oy, nx), strict=True)]
        return assemble_twist(linear + cross(ox, oy), True)
    x = _vec(x, 6, "x")
    y = _vec(y, 6, "y")
    x, y = np.broadcast_arrays(x, y)
    lin = cross3(x[..., 3:], y[..., :3]) - cross3(y[..., 3:], x[..., :3])
    ang = cross3(x[..., 3:], y[..., 3:])
    return np.concatenate([lin, ang], axis=-1)


def coadjoint(xi: Any, mu: Any) -> Any:
    """ad_ξᵀ μ = (P × Ω, P × ν + Π × Ω) for ξ = (ν, Ω), μ = (P, Π) (seed Eqs. 2.41–2.42).

    The one definition, for both arithmetics (:mod:`geoauv.geometry.arithmetic`).

    Parameters
    ----------
    xi : array_like, shape (..., 6), or sympy 6×1 Matrix
        Body twist (ν, Ω).
    mu : array_like, shape (..., 6), or sympy 6×1 Matrix
        Body momentum (P, Π) (or any covector paired with twists).

    Returns
    -------
    ndarray, shape (..., 6), or sympy.Matrix (6, 1) when either operand is exact
        ad(xi)ᵀ @ mu, written out with cross products (the Kirchhoff terms).
    """
    if any_exact(xi, mu):
        a, m = twist_components(xi), twist_components(mu)
        lin_x, ang_x, lin_m, ang_m = a[:3], a[3:], m[:3], m[3:]
        ang = [c1 + c2 for c1, c2 in zip(cross(lin_m, lin_x), cross(ang_m, ang_x),
                                         strict=True)]
        return assemble_twist(cross(lin_m, ang_x) + ang, True)
    xi = np.asarray(xi, dtype=float)
    mu = np.asarray(mu, dtype=float)
    nu, om = xi[..., :3], xi[..., 3:]
    p, pi = mu[..., :3], mu[..., 3:]
    return np.concatenate([cross3(p, om), cross3(p, nu) + cross3(pi, om)], axis=-1)


def Ad(R: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Adjoint representation of a pose g = (R, b).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).
    b : array_like, shape (..., 3)
        Position (m), earth frame.

    Returns
    -------
    ndarray, shape (..., 6, 6)
        Ad_g = [[R, b̂ R], [0, R]]: maps a body twist ξ to the spatial twist with
        hat(Ad_g ξ) = g ξ̂ g⁻¹.
    """
    R, b = _pose(R, b)
    return _blocks(R, hat3(b) @ R, R)


def pose_matrix(R: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Homogeneous 4×4 matrix of a pose (seed Eq. 2.5).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).
    b : array_like, shape (..., 3)
        Position (m), earth frame.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        g = [[R, b], [0, 1]].
    """
    R, b = _pose(R, b)
    shape = np.broadcast_shapes(R.shape[:-2], b.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = R
    out[..., :3, 3] = b
    out[..., 3, 3] = 1.0
    return out


def compose(R1: ArrayLike, b1: ArrayLike, R2: ArrayLike,
            b2: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Group product g1 · g2.

    Parameters
    ----------
    R1, b1 : array_like, shapes (..., 3, 3) and (..., 3)
        First pose (frame B1 → frame A; b1 in m).
    R2, b2 : array_like, shapes (..., 3, 3) and (..., 3)
        Second pose, expressed in frame B1 (frame B2 → B1).

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        R1 R2.
    b : ndarray, shape (..., 3)
        b1 + R1 b2 (m).
    """
    R1, b1 = _pose(R1, b1)
    R2, b2 = _pose(R2, b2)
    return R1 @ R2, b1 + _mv(R1, b2)


def inverse(R: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Group inverse g⁻¹.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation.
    b : array_like, shape (..., 3)
        Position (m).

    Returns
    -------
    R_inv : ndarray, shape (..., 3, 3)
        Rᵀ.
    b_inv : ndarray, shape (..., 3)
        -Rᵀ b (m).
    """
    R, b = _pose(R, b)
    Rt = _swap(R)
    return Rt, -_mv(Rt, b)


def log_error(R_goal: ArrayLike, b_goal: ArrayLike, R: ArrayLike,
              b: ArrayLike) -> NDArray[np.float64]:
    """SE(3) pose error log(g_goal⁻¹ · g).

    Parameters
    ----------
    R_goal, b_goal : array_like, shapes (..., 3, 3) and (..., 3)
        Goal pose (body → earth; m, earth frame).
    R, b : array_like, shapes (..., 3, 3) and (..., 3)
        Actual pose, same frames. All four broadcast together.

    Returns
    -------
    ndarray, shape (..., 6)
        ξ = (ν, Ω) (m, rad) in the goal's body frame with g = g_goal · exp(ξ); zero iff
        the poses agree. Its Euclidean norm is the "final pose error" used by the
        planner.
    """
    R_goal, b_goal = _pose(R_goal, b_goal)
    R, b = _pose(R, b)
    Rgt = _swap(R_goal)
    return log(Rgt @ R, _mv(Rgt, b - b_goal))


def _q_block(nu: NDArray[np.float64], om: NDArray[np.float64]) -> NDArray[np.float64]:
    """Upper-right block of the SE(3) left Jacobian J_l(ν, Ω).

    Q = Σ_k (Σ_{i+j=k} Ω̂ⁱ ν̂ Ω̂ʲ) / (k+2)!, in closed form
    Q = ν̂/2 + c (Ω̂ν̂ + ν̂Ω̂ + Ω̂ν̂Ω̂) + d (Ω̂²ν̂ + ν̂Ω̂² - 3Ω̂ν̂Ω̂) + e (Ω̂ν̂Ω̂² + Ω̂²ν̂Ω̂)
    with c = (θ - sin θ)/θ³, d = (cos θ - 1 + θ²/2)/θ⁴, e = (2θ - 3 sin θ + θ cos θ)/(2θ⁵).
    """
    theta = _norm(om)
    c = coeff_c(theta)[..., None, None]
    d = coeff_d(theta)[..., None, None]
    e = coeff_e(theta)[..., None, None]
    V = hat3(nu)
    W = hat3(om)
    WV = W @ V
    VW = V @ W
    WVW = WV @ W
    return (0.5 * V + c * (WV + VW + WVW) + d * (W @ WV + VW @ W - 3.0 * WVW)
            + e * (WVW @ W + W @ WVW))


def right_jacobian_se3(xi: ArrayLike) -> NDArray[np.float64]:
    """Right Jacobian of SE(3).

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Twist ξ = (ν, Ω) (m, rad).

    Returns
    -------
    ndarray, shape (..., 6, 6)
        J_r(ξ) = Σ_k (-ad_ξ)ᵏ / (k+1)! = [[J_r(Ω), Q(-ν, -Ω)], [0, J_r(Ω)]], so that
        exp(ξ + δ) ≈ exp(ξ) · exp(J_r(ξ) δ) for small δ, i.e.
        log(exp(ξ)⁻¹ exp(ξ + ε δ)) = ε J_r(ξ) δ + O(ε²). Used to differentiate
        products of exponentials. The left Jacobian is J_l(ξ) = J_r(-ξ).
    """
    xi = _vec(xi, 6, "xi")
    J = right_jacobian_so3(xi[..., 3:])
    return _blocks(J, _q_block(-xi[..., :3], -xi[..., 3:]), J)


def right_jacobian_inv_se3(xi: ArrayLike) -> NDArray[np.float64]:
    """Inverse of the right Jacobian of SE(3).

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Twist ξ = (ν, Ω) (m, rad), |Ω| < 2π (J_r is singular at |Ω| = 2π).

    Returns
    -------
    ndarray, shape (..., 6, 6)
        J_r(ξ)⁻¹ = [[J⁻¹, -J⁻¹ Q J⁻¹], [0, J⁻¹]] with J = J_r(Ω) of SO(3) and
        Q = Q(-ν, -Ω) the upper-right block of :func:`right_jacobian_se3`.
    """
    xi = _vec(xi, 6, "xi")
    Ji = right_jacobian_inv_so3(xi[..., 3:])
    Q = _q_block(-xi[..., :3], -xi[..., 3:])
    return _blocks(Ji, -(Ji @ Q @ Ji), Ji)
