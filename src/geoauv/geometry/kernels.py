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
def _jac3(x: float, y: float, z: float, c1: float, c2: float,
          out: Array) -> None:  # pragma: no cover - compiled
    """I + c1 ŵ + c2 ŵ² (ŵ² = w wᵀ − |w|² I) for w = (x, y, z)."""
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


@jit(nrt=False)
def _mm3(a: Array, b: Array, out: Array) -> None:  # pragma: no cover - compiled
    """out = a b (3 × 3; out distinct from a and b)."""
    for i in range(3):
        a0, a1, a2 = a[i, 0], a[i, 1], a[i, 2]
        for j in range(3):
            out[i, j] = a0 * b[0, j] + a1 * b[1, j] + a2 * b[2, j]


@jit(nrt=False)
def _mtm3(a: Array, b: Array, out: Array) -> None:  # pragma: no cover - compiled
    """out = aᵀ b (3 × 3; out distinct from a and b)."""
    for i in range(3):
        a0, a1, a2 = a[0, i], a[1, i], a[2, i]
        for j in range(3):
            out[i, j] = a0 * b[0, j] + a1 * b[1, j] + a2 * b[2, j]


@jit(inline=True)
def _mv3(a: Array, x0: float, x1: float, x2: float, out: Array) -> None:  # pragma: no cover
    """out = a x (3 × 3 times 3)."""
    for i in range(3):
        out[i] = a[i, 0] * x0 + a[i, 1] * x1 + a[i, 2] * x2


@jit(nrt=False)
def _mm6(a: Array, b: Array, out: Array) -> None:  # pragma: no cover - compiled
    """out = a b (6 × 6; out distinct from a and b)."""
    for i in range(6):
        for j in range(6):
            acc = a[i, 0] * b[0, j]
            for q in range(1, 6):
                acc += a[i, q] * b[q, j]
            out[i, j] = acc


@jit(group="planner")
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
    o0, o1, o2 = xi[3], xi[4], xi[5]
    th = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
    _jac3(o0, o1, o2, _ca(th), _cb(th), rot)
    c1, c2 = _cb(th), _cc(th)
    n0, n1, n2 = xi[0], xi[1], xi[2]
    on0 = o1 * n2 - o2 * n1
    on1 = o2 * n0 - o0 * n2
    on2 = o0 * n1 - o1 * n0
    oo0 = o1 * on2 - o2 * on1
    oo1 = o2 * on0 - o0 * on2
    oo2 = o0 * on1 - o1 * on0
    pos[0] = n0 + c1 * on0 + c2 * oo0
    pos[1] = n1 + c1 * on1 + c2 * oo1
    pos[2] = n2 + c1 * on2 + c2 * oo2


@jit(nrt=False, group="flight")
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
        n0 = 0.5 * (rot[0, k] + rot[k, 0]) - (c if k == 0 else 0.0)
        n1 = 0.5 * (rot[1, k] + rot[k, 1]) - (c if k == 1 else 0.0)
        n2 = 0.5 * (rot[2, k] + rot[k, 2]) - (c if k == 2 else 0.0)
        nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if nn > 0.0:
            n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
        sign = -1.0 if n0 * v0 + n1 * v1 + n2 * v2 < 0.0 else 1.0
        w0, w1, w2 = sign * th * n0, sign * th * n1, sign * th * n2
    g = _cg(np.sqrt(w0 * w0 + w1 * w1 + w2 * w2))
    b0, b1, b2 = pos[0], pos[1], pos[2]
    ob0 = w1 * b2 - w2 * b1
    ob1 = w2 * b0 - w0 * b2
    ob2 = w0 * b1 - w1 * b0
    out[0] = b0 - 0.5 * ob0 + g * (w1 * ob2 - w2 * ob1)
    out[1] = b1 - 0.5 * ob1 + g * (w2 * ob0 - w0 * ob2)
    out[2] = b2 - 0.5 * ob2 + g * (w0 * ob1 - w1 * ob0)
    out[3], out[4], out[5] = w0, w1, w2


@jit()
def _q_block(n0: float, n1: float, n2: float, o0: float, o1: float, o2: float,
             out: Array) -> None:  # pragma: no cover - compiled
    """Upper-right block Q(ν, Ω) of the SE(3) left Jacobian (se3._q_block), the same
    products and sums in the same order."""
    th = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
    c, d, e = _cc(th), _cd(th), _ce(th)
    s = np.empty((9, 3, 3))
    v, w, wv, vw, wvw, a, b, f, g = s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8]
    _hat(np.array((n0, n1, n2)), v)
    _hat(np.array((o0, o1, o2)), w)
    _mm3(w, v, wv)
    _mm3(v, w, vw)
    _mm3(wv, w, wvw)
    _mm3(w, wv, a)
    _mm3(vw, w, b)
    _mm3(wvw, w, f)
    _mm3(w, wvw, g)
    for i in range(3):
        for j in range(3):
            out[i, j] = (0.5 * v[i, j] + c * ((wv[i, j] + vw[i, j]) + wvw[i, j])
                         + d * ((a[i, j] + b[i, j]) - 3.0 * wvw[i, j])
                         + e * (f[i, j] + g[i, j]))


@jit()
def _jr_blocks(xi: Array, inverse: bool, out: Array) -> None:  # pragma: no cover
    """J_r(ξ) or, with ``inverse``, J_r(ξ)⁻¹ into out (6, 6)."""
    o0, o1, o2 = xi[3], xi[4], xi[5]
    th = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
    s = np.empty((4, 3, 3))
    j, q, t, u = s[0], s[1], s[2], s[3]
    if inverse:
        _jac3(o0, o1, o2, 0.5, _cg(th), j)
    else:
        _jac3(o0, o1, o2, -_cb(th), _cc(th), j)
    _q_block(-xi[0], -xi[1], -xi[2], -o0, -o1, -o2, q)
    if inverse:
        _mm3(j, q, t)
        _mm3(t, j, u)
    for a in range(6):
        for b in range(6):
            out[a, b] = 0.0
    for a in range(3):
        for b in range(3):
            out[a, b] = j[a, b]
            out[a + 3, b + 3] = j[a, b]
            out[a, b + 3] = -u[a, b] if inverse else q[a, b]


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
    _jr_blocks(xi, xi.shape[0] < 0, out)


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
    _jr_blocks(xi, xi.shape[0] > 0, out)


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
    new_r = np.empty((3, 3))
    new_b = np.empty(3)
    for i in range(k - 1, -1, -1):
        sr[i] = acc_r
        sb[i] = acc_b
        _mv3(er[i], acc_b[0], acc_b[1], acc_b[2], new_b)
        for a in range(3):
            acc_b[a] = new_b[a] + eb[i, a]
        _mm3(er[i], acc_r, new_r)
        acc_r[:, :] = new_r
    tr = np.empty((3, 3))
    tb = np.empty(3)
    _mm3(r0, acc_r, tr)
    _mv3(r0, acc_b[0], acc_b[1], acc_b[2], tb)
    gr = np.empty((3, 3))
    gb = np.empty(3)
    _mtm3(rg, tr, gr)
    d0, d1, d2 = (tb[0] + b0[0]) - bg[0], (tb[1] + b0[1]) - bg[1], (tb[2] + b0[2]) - bg[2]
    for a in range(3):
        gb[a] = rg[0, a] * d0 + rg[1, a] * d1 + rg[2, a] * d2
    log_se3(gr, gb, res)
    if not want:
        return
    jri = np.empty((6, 6))
    jr_inv_se3(res, jri)
    jr = np.empty((6, 6))
    ad = np.empty((6, 6))
    tmp = np.empty((6, 6))
    bh = np.empty((3, 3))
    ri = np.empty((3, 3))
    bri = np.empty((3, 3))
    for i in range(k):
        # S⁻¹ = (Sᵀ_r, −Sᵀ_r S_b); Ad = [[R, b̂ R], [0, R]]
        for a in range(3):
            for c in range(3):
                ri[a, c] = sr[i, c, a]
        s0, s1, s2 = sb[i, 0], sb[i, 1], sb[i, 2]
        _hat(np.array((-(ri[0, 0] * s0 + ri[0, 1] * s1 + ri[0, 2] * s2),
                       -(ri[1, 0] * s0 + ri[1, 1] * s1 + ri[1, 2] * s2),
                       -(ri[2, 0] * s0 + ri[2, 1] * s1 + ri[2, 2] * s2))), bh)
        _mm3(bh, ri, bri)
        for a in range(3):
            for c in range(3):
                ad[a, c] = ri[a, c]
                ad[a + 3, c + 3] = ri[a, c]
                ad[a, c + 3] = bri[a, c]
                ad[a + 3, c] = 0.0
        jr_se3(xis[i], jr)
        _mm6(ad, jr, tmp)
        _mm6(jri, tmp, blocks[i])


@jit(group="planner")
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
    cr = np.empty((3, 3))
    cb = np.empty(3)
    nr = np.empty((3, 3))
    nb = np.empty(3)
    for v in range(nv):
        cr[:, :] = r0
        cb[:] = b0
        for i in range(k):
            for j in range(m):
                for a in range(6):
                    x[a] = xis[v, i, a] * fractions[j]
                exp_se3(x, dr, db)
                _mm3(cr, dr, rots[v, i * m + j])
                _mv3(cr, db[0], db[1], db[2], nb)
                for a in range(3):
                    poss[v, i * m + j, a] = nb[a] + cb[a]
            exp_se3(xis[v, i], dr, db)
            _mv3(cr, db[0], db[1], db[2], nb)
            for a in range(3):
                cb[a] = nb[a] + cb[a]
            _mm3(cr, dr, nr)
            cr[:, :] = nr
