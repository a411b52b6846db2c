"""Attitude parametrisations: ZYX Euler angles and unit quaternions.

Conventions (``docs/conventions.md``): R rotates body vectors into the earth (NED)
frame; Euler angles are (φ roll, θ pitch, ψ yaw) with R = R_z(ψ) R_y(θ) R_x(φ)
(seed Eq. 2.7); quaternions are (w, x, y, z), scalar first, and are returned with
w ≥ 0. Angles are in rad except in the ``*_deg`` wrappers. Every function is
vectorised over leading batch axes.

Euler angles are for input and display only; nothing in geoauv integrates them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import fail
from .so3 import _mat, _vec

__all__ = [
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "rotation_from_euler",
    "euler_from_rotation",
    "euler_deg_to_rotation",
    "rotation_to_euler_deg",
    "quaternion_from_rotation",
    "rotation_from_quaternion",
    "quaternion_multiply",
    "quaternion_normalize",
]

#: |cos θ| below which ``euler_from_rotation`` treats the attitude as gimbal-locked.
GIMBAL_TOLERANCE = 1e-12


def _elementary(a: ArrayLike, i: int, j: int) -> NDArray[np.float64]:
    """Active rotation by angle a in the (i, j) coordinate plane."""
    a = np.asarray(a, dtype=float)
    c = np.cos(a)
    s = np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    out[..., k, k] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rotation_x(a: ArrayLike) -> NDArray[np.float64]:
    """Active rotation about the x axis.

    Parameters
    ----------
    a : array_like, shape (...)
        Angle (rad), right-handed about +x.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        [[1, 0, 0], [0, c, -s], [0, s, c]]. This is the transpose of the seed's
        Eq. 2.6 matrix, which is written passively (earth → body); with these active
        matrices R = rotation_z(ψ) @ rotation_y(θ) @ rotation_x(φ) is Eq. 2.7.
    """
    return _elementary(a, 1, 2)


def rotation_y(a: ArrayLike) -> NDArray[np.float64]:
    """Active rotation about the y axis.

    Parameters
    ----------
    a : array_like, shape (...)
        Angle (rad), right-handed about +y (positive pitch is nose up for y starboard,
        z down).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        [[c, 0, s], [0, 1, 0], [-s, 0, c]]; the transpose of the seed's passive
        Eq. 2.6 matrix (see :func:`rotation_x`).
    """
    return _elementary(a, 2, 0)


def rotation_z(a: ArrayLike) -> NDArray[np.float64]:
    """Active rotation about the z axis.

    Parameters
    ----------
    a : array_like, shape (...)
        Angle (rad), right-handed about +z (positive yaw turns north towards east).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        [[c, -s, 0], [s, c, 0], [0, 0, 1]]; the transpose of the seed's passive
        Eq. 2.6 matrix (see :func:`rotation_x`).
    """
    return _elementary(a, 0, 1)


def rotation_from_euler(phi: ArrayLike, theta: ArrayLike | None = None,
                        psi: ArrayLike | None = None) -> NDArray[np.float64]:
    """Rotation matrix from ZYX Euler angles (seed Eq. 2.7).

    Parameters
    ----------
    phi : array_like, shape (...) or (..., 3)
        Roll φ (rad). If ``theta`` and ``psi`` are omitted, ``phi`` is instead an
        array of shape (..., 3) holding (φ, θ, ψ) in its last axis.
    theta : array_like, shape (...), optional
        Pitch θ (rad), positive nose up.
    psi : array_like, shape (...), optional
        Yaw ψ (rad). The three angles broadcast together.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        R = R_z(ψ) R_y(θ) R_x(φ) (body → earth) =
        [[cψcθ, -sψcφ + cψsθsφ, sψsφ + cψcφsθ],
         [sψcθ, cψcφ + sφsθsψ, -cψsφ + sθsψcφ],
         [-sθ, cθsφ, cθcφ]].
    """
    if theta is None and psi is None:
        angles = _vec(phi, 3, "angles")
        ph, th, ps = angles[..., 0], angles[..., 1], angles[..., 2]
    elif theta is None or psi is None:
        fail("rotation_from_euler", "either (phi, theta, psi) or one (..., 3) array",
             "two of the three angles")
        raise AssertionError  # unreachable
    else:
        ph, th, ps = np.broadcast_arrays(np.asarray(phi, dtype=float),
                                         np.asarray(theta, dtype=float),
                                         np.asarray(psi, dtype=float))
    cf, sf = np.cos(ph), np.sin(ph)
    ct, st = np.cos(th), np.sin(th)
    cp, sp = np.cos(ps), np.sin(ps)
    R = np.empty(ph.shape + (3, 3))
    R[..., 0, 0] = cp * ct
    R[..., 0, 1] = -sp * cf + cp * st * sf
    R[..., 0, 2] = sp * sf + cp * cf * st
    R[..., 1, 0] = sp * ct
    R[..., 1, 1] = cp * cf + sf * st * sp
    R[..., 1, 2] = -cp * sf + st * sp * cf
    R[..., 2, 0] = -st
    R[..., 2, 1] = ct * sf
    R[..., 2, 2] = ct * cf
    return R


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Map atan2 output from [-π, π] to (-π, π]."""
    return np.where(a <= -np.pi, a + 2.0 * np.pi, a)


def euler_from_rotation(R: ArrayLike) -> NDArray[np.float64]:
    """ZYX Euler angles of a rotation matrix (inverse of :func:`rotation_from_euler`).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).

    Returns
    -------
    ndarray, shape (..., 3)
        (φ, θ, ψ) in rad with θ ∈ [-π/2, π/2] and φ, ψ ∈ (-π, π], such that
        ``rotation_from_euler(euler_from_rotation(R)) ≈ R``.

    Notes
    -----
    θ = atan2(-R₂₀, hypot(R₂₁, R₂₂)) and φ = atan2(R₂₁, R₂₂). ψ is then read from
    R R_x(φ)ᵀ = R_z(ψ) R_y(θ), whose second column is (-sin ψ, cos ψ, 0) whatever θ is,
    so the reconstruction stays accurate next to the singularity. At the gimbal
    singularity |θ| = π/2 (detected as hypot(R₂₁, R₂₂) < ``GIMBAL_TOLERANCE``) only
    ψ ∓ φ is defined; the display convention sets φ = 0 and puts the whole rotation
    about the vertical into ψ.
    """
    R = _mat(R, 3, "R")
    r21 = R[..., 2, 1]
    r22 = R[..., 2, 2]
    horiz = np.hypot(r21, r22)
    theta = np.arctan2(-R[..., 2, 0], horiz)
    locked = horiz < GIMBAL_TOLERANCE
    phi = np.where(locked, 0.0, np.arctan2(r21, r22))
    cf, sf = np.cos(phi), np.sin(phi)
    n01 = R[..., 0, 1] * cf - R[..., 0, 2] * sf
    n11 = R[..., 1, 1] * cf - R[..., 1, 2] * sf
    psi = np.arctan2(-n01, n11)
    return np.stack([_wrap(phi), theta, _wrap(psi)], axis=-1)


def euler_deg_to_rotation(phi_deg: ArrayLike, theta_deg: ArrayLike | None = None,
                          psi_deg: ArrayLike | None = None) -> NDArray[np.float64]:
    """:func:`rotation_from_euler` with angles in degrees (for files and the CLI).

    Parameters
    ----------
    phi_deg : array_like, shape (...) or (..., 3)
        Roll (deg), or (roll, pitch, yaw) in the last axis if the others are omitted.
    theta_deg, psi_deg : array_like, shape (...), optional
        Pitch and yaw (deg).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        R = R_z(ψ) R_y(θ) R_x(φ) (body → earth).
    """
    if theta_deg is None and psi_deg is None:
        return rotation_from_euler(np.radians(_vec(phi_deg, 3, "angles_deg")))
    if theta_deg is None or psi_deg is None:
        fail("euler_deg_to_rotation", "either (phi, theta, psi) or one (..., 3) array",
             "two of the three angles")
        raise AssertionError  # unreachable
    return rotation_from_euler(np.radians(np.asarray(phi_deg, dtype=float)),
                               np.radians(np.asarray(theta_deg, dtype=float)),
                               np.radians(np.asarray(psi_deg, dtype=float)))


def rotation_to_euler_deg(R: ArrayLike) -> NDArray[np.float64]:
    """:func:`euler_from_rotation` in degrees (for reports and plots).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).

    Returns
    -------
    ndarray, shape (..., 3)
        (roll, pitch, yaw) in degrees; pitch ∈ [-90, 90], roll and yaw ∈ (-180, 180];
        roll = 0 at the gimbal singularity.
    """
    out: NDArray[np.float64] = np.degrees(euler_from_rotation(R))
    return out


def quaternion_from_rotation(R: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion of a rotation matrix (Shepperd's method).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation (body → earth).

    Returns
    -------
    ndarray, shape (..., 4)
        q = (w, x, y, z), scalar first, unit norm, w ≥ 0, with
        ``rotation_from_quaternion(q) == R``.

    Notes
    -----
    The symmetric matrix K with entries built from R equals 4 q qᵀ; the row of K
    with the largest diagonal entry (among 1 + tr R, 1 + 2R_ii - tr R) is divided by
    its norm, which never divides by a small number. A slightly non-orthogonal R still
    gives a unit quaternion.
    """
    R = _mat(R, 3, "R")
    r00, r01, r02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    r10, r11, r12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    r20, r21, r22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    tr = r00 + r11 + r22
    K = np.empty(R.shape[:-2] + (4, 4))
    K[..., 0, 0] = 1.0 + tr
    K[..., 1, 1] = 1.0 + 2.0 * r00 - tr
    K[..., 2, 2] = 1.0 + 2.0 * r11 - tr
    K[..., 3, 3] = 1.0 + 2.0 * r22 - tr
    K[..., 0, 1] = K[..., 1, 0] = r21 - r12
    K[..., 0, 2] = K[..., 2, 0] = r02 - r20
    K[..., 0, 3] = K[..., 3, 0] = r10 - r01
    K[..., 1, 2] = K[..., 2, 1] = r01 + r10
    K[..., 1, 3] = K[..., 3, 1] = r02 + r20
    K[..., 2, 3] = K[..., 3, 2] = r12 + r21
    k = np.argmax(np.diagonal(K, axis1=-2, axis2=-1), axis=-1)
    row = np.take_along_axis(K, k[..., None, None], axis=-2)[..., 0, :]
    q = row / np.sqrt(np.sum(row * row, axis=-1))[..., None]
    q = np.where(q[..., :1] < 0.0, -q, q)
    return q


def quaternion_normalize(q: ArrayLike) -> NDArray[np.float64]:
    """Scale quaternions to unit norm.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions (w, x, y, z), scalar first.

    Returns
    -------
    ndarray, shape (..., 4)
        q / |q| (the sign is kept).

    Raises
    ------
    geoauv.errors.InputError
        If any quaternion is zero or not finite.
    """
    q = _vec(q, 4, "q")
    n = np.sqrt(np.sum(q * q, axis=-1))
    if not np.all(np.isfinite(n) & (n > 0.0)):
        fail("q", "nonzero finite quaternions (w, x, y, z)",
             q if q.size <= 8 else "a zero or non-finite quaternion")
    out: NDArray[np.float64] = q / n[..., None]
    return out


def rotation_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of a quaternion.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions (w, x, y, z), scalar first; normalised first, so any nonzero
        scale is accepted. q and -q give the same rotation.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        R (body → earth) with R v = q ⊗ (0, v) ⊗ q*.

    Raises
    ------
    geoauv.errors.InputError
        If any quaternion is zero (or not finite).
    """
    q = quaternion_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 0, 1] = 2.0 * (x * y - w * z)
    R[..., 0, 2] = 2.0 * (x * z + w * y)
    R[..., 1, 0] = 2.0 * (x * y + w * z)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 1, 2] = 2.0 * (y * z - w * x)
    R[..., 2, 0] = 2.0 * (x * z - w * y)
    R[..., 2, 1] = 2.0 * (y * z + w * x)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def quaternion_multiply(p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product p ⊗ q.

    Parameters
    ----------
    p, q : array_like, shape (..., 4)
        Quaternions (w, x, y, z), scalar first; broadcast together.

    Returns
    -------
    ndarray, shape (..., 4)
        p ⊗ q = (p_w q_w - p_v·q_v, p_w q_v + q_w p_v + p_v × q_v), so that
        R(p ⊗ q) = R(p) R(q). Not renormalised and not sign-canonicalised.
    """
    p = _vec(p, 4, "p")
    q = _vec(q, 4, "q")
    p, q = np.broadcast_arrays(p, q)
    pw, pv = p[..., :1], p[..., 1:]
    qw, qv = q[..., :1], q[..., 1:]
    w = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    v = pw * qv + qw * pv + np.cross(pv, qv)
    return np.concatenate([w, v], axis=-1)
