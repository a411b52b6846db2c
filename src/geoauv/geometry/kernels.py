"""SE(3) exponential, logarithm and right Jacobians, compiled (Numba), one twist at a
time, and the chain-of-exponentials kernels the planner solves with.

The same closed forms, series thresholds and series coefficients as the numpy
functions of :mod:`geoauv.geometry.so3` / :mod:`geoauv.geometry.se3` (which are
checked against ``scipy.linalg.expm``/``logm``); the tests pin these kernels to those
functions to rounding.  They exist because the planner's least squares evaluates
products of a handful of exponentials many thousands of times, where numpy's per-call
overhead, not arithmetic, is the cost.

Conventions (docs/conventions.md): a twist is ξ = (ν, Ω), ν in m, Ω in rad; a pose is
(R body → earth, b m); g(s) = g0 · exp(s ξ) keeps ξ constant in the body frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from .so3 import (
    _LIM_A,
    _LIM_B,
    _LIM_C,
    _LIM_D,
    _LIM_E,
    _LIM_G,
    _SER_A,
    _SER_B,
    _SER_C,
    _SER_D,
    _SER_E,
    _SER_G,
)

__all__ = ["exp_se3", "log_se3", "jr_se3", "jr_inv_se3", "chain_residual", "chain_samples"]

Array = NDArray[np.float64]

SA, SB, SC = np.array(_SER_A), np.array(_SER_B), np.array(_SER_C)
SD, SE, SG = np.array(_SER_D), np.array(_SER_E), np.array(_SER_G)


@jit(inline=True)
def _horner(t: float, c: Array) -> float:  # pragma: no cover - compiled
    out = c[c.size - 1]
    for k in range(c.size - 2, -1, -1):
        out = out * t + c[k]
    return out


@jit(inline=True)
def _ca(th: float) -> float:  # pragma: no cover - compiled
    return _horner(th * th, SA) if th < _LIM_A else np.sin(th) / th


@jit(inline=True)
def _cb(th: float) -> float:  # pragma: no cover - compiled
    if th < _LIM_B:
        return _horner(th * th, SB)
    h = np.sin(0.5 * th) / th
    return 2.0 * h * h


@jit(inline=True)
def _cc(th: float) -> float:  # pragma: no cover - compiled
    return _horner(th * th, SC) if th < _LIM_C else (th - np.sin(th)) / th ** 3


@jit(inline=True)
def _cd(th: float) -> float:  # pragma: no cover - compiled
    if th < _LIM_D:
        return _horner(th * th, SD)
    h = np.sin(0.5 * th)
    return (0.5 * th * th - 2.0 * h * h) / th ** 4


@jit(inline=True)
def _ce(th: float) -> float:  # pragma: no cover - compiled
    if th < _LIM_E:
        return _horner(th * th, SE)
    return (2.0 * th - 3.0 * np.sin(th) + th * np.cos(th)) / (2.0 * th ** 5)


@jit(inline=True)
def _cg(th: float) -> float:  # pragma: no cover - compiled
    if th < _LIM_G:
        return _horner(th * th, SG)
    half = 0.5 * th
    return (1.0 - half * np.cos(half) / np.sin(half)) / (th * th)


@jit(inline=True)
def _hat(w: Array, out: Array) -> None:  # pragma: no cover - compiled
    out[0, 0] = 0.0
    out[0, 1] = -w[2]
    out[0, 2] = w[1]
    out[1, 0] = w[2]
    out[1, 1] = 0.0
    out[1, 2] = -w[0]
    out[2, 0] = -w[1]
    out[2, 1] = w[0]
    out[2, 2] = 0.0


@jit(inline=True)
def _jac(w: Array, c1: float, c2: float, out: Array) -> None:  # pragma: no cover
    """I + c1 ŵ + c2 ŵ² (ŵ² = w wᵀ − |w|² I)."""
    x, y, z = w[0], w[1], w[2]
    sq = x * x + y * y + z * z
    out[0, 0] = 1.0 + c2 * (x * x - sq)
    out[1, 1] = 1.0 + c2 * (y * y - sq)
    out[2, 2] = 1.0 + c2 * (z * z - sq)
    out[0, 1] = c2 * x * y - c1 * z
    out[1, 0] = c2 * x * y + c1 * z
    out[0, 2] = c2 * x * z + c1 * y
    out[2, 0] = c2 * x * z - c1 * y
    out[1, 2] = c2 * y * z - c1 * x
    out[2, 1] = c2 * y * z + c1 * x


@jit()
def exp_se3(xi: Array, rot: Array, pos: Array) -> None:  # pragma: no cover - compiled
    """exp(ξ) → (rot, pos) in place (compiled :func:`geoauv.geometry.se3.exp`).

    Parameters
    ----------
    xi : ndarray (6,)
        Twist (ν, Ω) (m, rad).
    rot : ndarray (3, 3)
        Output rotation.
    pos : ndarray (3,)
        Output position (m).
    """
    om = xi[3:]
    th = np.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    _jac(om, _ca(th), _cb(th), rot)
    c1, c2 = _cb(th), _cc(th)
    nu = xi[:3]
    on0 = om[1] * nu[2] - om[2] * nu[1]
    on1 = om[2] * nu[0] - om[0] * nu[2]
    on2 = om[0] * nu[1] - om[1] * nu[0]
    oo0 = om[1] * on2 - om[2] * on1
    oo1 = om[2] * on0 - om[0] * on2
    oo2 = om[0] * on1 - om[1] * on0
    pos[0] = nu[0] + c1 * on0 + c2 * oo0
    pos[1] = nu[1] + c1 * on1 + c2 * oo1
    pos[2] = nu[2] + c1 * on2 + c2 * oo2


@jit()
def log_se3(rot: Array, pos: Array, out: Array) -> None:  # pragma: no cover - compiled
    """log(rot, pos) → out in place (compiled :func:`geoauv.geometry.se3.log`,
    principal branch, |Ω| ≤ π).

    Parameters
    ----------
    rot : ndarray (3, 3)
        Rotation.
    pos : ndarray (3,)
        Position (m).
    out : ndarray (6,)
        Output twist (ν, Ω) (m, rad).
    """
    v0 = 0.5 * (rot[2, 1] - rot[1, 2])
    v1 = 0.5 * (rot[0, 2] - rot[2, 0])
    v2 = 0.5 * (rot[1, 0] - rot[0, 1])
    s = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = 0.5 * (rot[0, 0] + rot[1, 1] + rot[2, 2] - 1.0)
    th = np.arctan2(s, c)
    if c >= 0.0:
        if s < 1e-8:
            t = th * th
            ratio = 1.0 + t / 6.0 + 7.0 * t * t / 360.0
        else:
            ratio = th / s
        w0, w1, w2 = ratio * v0, ratio * v1, ratio * v2
    else:
        # symmetric part (R + Rᵀ)/2 − cos θ I = (1 − cos θ) n nᵀ: its largest column
        k = 0
        best = rot[0, 0] - c
        for j in range(1, 3):
            if rot[j, j] - c > best:
                best = rot[j, j] - c
                k = j
        n = np.empty(3)
        for i in range(3):
            n[i] = 0.5 * (rot[i, k] + rot[k, i]) - (c if i == k else 0.0)
        nn = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        if nn > 0.0:
            n /= nn
        sign = -1.0 if n[0] * v0 + n[1] * v1 + n[2] * v2 < 0.0 else 1.0
        w0, w1, w2 = sign * th * n[0], sign * th * n[1], sign * th * n[2]
    g = _cg(np.sqrt(w0 * w0 + w1 * w1 + w2 * w2))
    b0, b1, b2 = pos[0], pos[1], pos[2]
    ob0 = w1 * b2 - w2 * b1
    ob1 = w2 * b0 - w0 * b2
    ob2 = w0 * b1 - w1 * b0
    out[0] = b0 - 0.5 * ob0 + g * (w1 * ob2 - w2 * ob1)
    out[1] = b1 - 0.5 * ob1 + g * (w2 * ob0 - w0 * ob2)
    out[2] = b2 - 0.5 * ob2 + g * (w0 * ob1 - w1 * ob0)
    out[3], out[4], out[5] = w0, w1, w2


@jit(inline=True)
def _q_block(nu: Array, om: Array, out: Array) -> None:  # pragma: no cover - compiled
    """Upper-right block Q(ν, Ω) of the SE(3) left Jacobian (se3._q_block)."""
    th = np.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    c, d, e = _cc(th), _cd(th), _ce(th)
    v = np.empty((3, 3))
    w = np.empty((3, 3))
    _hat(nu, v)
    _hat(om, w)
    wv = w @ v
    vw = v @ w
    wvw = wv @ w
    q = 0.5 * v + c * (wv + vw + wvw) + d * (w @ wv + vw @ w - 3.0 * wvw) \
        + e * (wvw @ w + w @ wvw)
    out[:, :] = q


@jit()
def jr_se3(xi: Array, out: Array) -> None:  # pragma: no cover - compiled
    """Right Jacobian J_r(ξ) in place (compiled
    :func:`geoauv.geometry.se3.right_jacobian_se3`).

    Parameters
    ----------
    xi : ndarray (6,)
        Twist (ν, Ω) (m, rad).
    out : ndarray (6, 6)
        Output J_r(ξ).
    """
    om = xi[3:]
    th = np.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    j = np.empty((3, 3))
    _jac(om, -_cb(th), _cc(th), j)
    q = np.empty((3, 3))
    _q_block(-xi[:3], -om, q)
    out[:, :] = 0.0
    out[:3, :3] = j
    out[3:, 3:] = j
    out[:3, 3:] = q


@jit()
def jr_inv_se3(xi: Array, out: Array) -> None:  # pragma: no cover - compiled
    """J_r(ξ)⁻¹ in place (compiled :func:`geoauv.geometry.se3.right_jacobian_inv_se3`).

    Parameters
    ----------
    xi : ndarray (6,)
        Twist (ν, Ω) (m, rad), |Ω| < 2π.
    out : ndarray (6, 6)
        Output J_r(ξ)⁻¹.
    """
    om = xi[3:]
    th = np.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    ji = np.empty((3, 3))
    _jac(om, 0.5, _cg(th), ji)
    q = np.empty((3, 3))
    _q_block(-xi[:3], -om, q)
    out[:, :] = 0.0
    out[:3, :3] = ji
    out[3:, 3:] = ji
    out[:3, 3:] = -(ji @ q @ ji)


@jit()
def chain_residual(xis: Array, r0: Array, b0: Array, rg: Array, bg: Array, want: bool,
                   res: Array, blocks: Array) -> None:  # pragma: no cover - compiled
    """r = log(g_goal⁻¹ · g0 Π exp(ξ_i)) into ``res`` (6,); with ``want`` also the blocks
    J_r(r)⁻¹ Ad(S_i⁻¹) J_r(ξ_i) (k, 6, 6), S_i = exp(ξ_{i+1}) ⋯ exp(ξ_k) — the exact
    Jacobian of r with respect to each ξ_i (planning.planner).

    Parameters
    ----------
    xis : ndarray (k, 6)
        The chain's twists ξ_i.
    r0, b0 : ndarray (3, 3), (3,)
        Start pose.
    rg, bg : ndarray (3, 3), (3,)
        Goal pose.
    want : bool
        Also fill ``blocks``.
    res : ndarray (6,)
        Output residual r.
    blocks : ndarray (k, 6, 6)
        Output Jacobian blocks (written only when ``want``).
    """
    k = xis.shape[0]
    er = np.empty((k, 3, 3))
    eb = np.empty((k, 3))
    for i in range(k):
        exp_se3(xis[i], er[i], eb[i])
    # suffix products S_i (poses) from the end
    sr = np.empty((k, 3, 3))
    sb = np.empty((k, 3))
    acc_r = np.eye(3)
    acc_b = np.zeros(3)
    for i in range(k - 1, -1, -1):
        sr[i] = acc_r
        sb[i] = acc_b
        acc_b = er[i] @ acc_b + eb[i]
        acc_r = er[i] @ acc_r
    tr = r0 @ acc_r
    tb = r0 @ acc_b + b0
    gr = rg.T @ tr
    gb = rg.T @ (tb - bg)
    log_se3(gr, gb, res)
    if not want:
        return
    jri = np.empty((6, 6))
    jr_inv_se3(res, jri)
    jr = np.empty((6, 6))
    ad = np.empty((6, 6))
    bh = np.empty((3, 3))
    for i in range(k):
        # S⁻¹ = (Sᵀ_r, −Sᵀ_r S_b); Ad = [[R, b̂ R], [0, R]]
        ri = sr[i].T
        bi = -(ri @ sb[i])
        _hat(bi, bh)
        ad[:, :] = 0.0
        ad[:3, :3] = ri
        ad[3:, 3:] = ri
        ad[:3, 3:] = bh @ ri
        jr_se3(xis[i], jr)
        blocks[i] = jri @ (ad @ jr)


@jit()
def chain_samples(r0: Array, b0: Array, xis: Array, fractions: Array, rots: Array,
                  poss: Array) -> None:  # pragma: no cover - compiled
    """Poses g0 Π_{j<i} exp(ξ_j) · exp(f ξ_i) for every chain v in ``xis`` (V, k, 6),
    segment i and fraction f of ``fractions`` (m,): rots (V, k·m, 3, 3), poss (V, k·m, 3).
    The segment ends are exp(ξ_i) itself, not the last fraction.

    Parameters
    ----------
    r0, b0 : ndarray (3, 3), (3,)
        Start pose.
    xis : ndarray (V, k, 6)
        The chains' twists.
    fractions : ndarray (m,)
        Fractions of each segment to sample.
    rots : ndarray (V, k·m, 3, 3)
        Output rotations.
    poss : ndarray (V, k·m, 3)
        Output positions (m).
    """
    nv, k = xis.shape[0], xis.shape[1]
    m = fractions.size
    dr = np.empty((3, 3))
    db = np.empty(3)
    x = np.empty(6)
    for v in range(nv):
        cr = r0.copy()
        cb = b0.copy()
        for i in range(k):
            for j in range(m):
                for a in range(6):
                    x[a] = xis[v, i, a] * fractions[j]
                exp_se3(x, dr, db)
                rots[v, i * m + j] = cr @ dr
                poss[v, i * m + j] = cr @ db + cb
            exp_se3(xis[v, i], dr, db)
            cb = cr @ db + cb
            cr = cr @ dr
