"""A hand-written Numba kernel of geoauv's RKMK4 scheme: the baseline of the batch kernel.

What a careful user who writes their own simulator for one model would write: one
function, every vehicle's state in local scalars, the model (no current, constant
quadratic drag, gravity and buoyancy with CG ≠ CB) written out inline, parallel over
vehicles with ``prange``, the same wrench on every step.  The scheme is geoauv's
(docs/simulation.md): Runge–Kutta–Munthe-Kaas of order 4 on SE(3) × R⁶, the pose
advanced by g · exp(θ), θ from RK4 on θ̇ = dexp⁻¹(ξ) truncated after the double bracket.

It is a benchmark peer, not part of geoauv (the library's model is written once, in
``geoauv.dynamics.compiled``); ``bench_dynamics`` checks that it ends where geoauv's
kernel ends (to rounding) before timing it.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(inline="always", cache=True)
def _exp_coeffs(t0: float, t1: float, t2: float):  # pragma: no cover - compiled
    """sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³ for θ = |(t0, t1, t2)| (series near 0)."""
    sq = t0 * t0 + t1 * t1 + t2 * t2
    th = math.sqrt(sq)
    if th < 1e-3:
        a = 1.0 - sq / 6.0 + sq * sq / 120.0
        b = 0.5 - sq / 24.0 + sq * sq / 720.0
        c = 1.0 / 6.0 - sq / 120.0 + sq * sq / 5040.0
    else:
        s = math.sin(th)
        a = s / th
        hs = math.sin(0.5 * th) / th
        b = 2.0 * hs * hs
        c = (th - s) / (sq * th)
    return a, b, c


@numba.njit(inline="always", cache=True)
def _advance(r, pos, th, ro, po):  # pragma: no cover - compiled
    """(ro, po) = (R, b) · exp(θ)."""
    n0, n1, n2, x, y, z = th[0], th[1], th[2], th[3], th[4], th[5]
    a, c1, c2 = _exp_coeffs(x, y, z)
    sq = x * x + y * y + z * z
    e00 = 1.0 + c1 * (x * x - sq)
    e11 = 1.0 + c1 * (y * y - sq)
    e22 = 1.0 + c1 * (z * z - sq)
    bxy, bxz, byz = c1 * x * y, c1 * x * z, c1 * y * z
    e01, e10 = bxy - a * z, bxy + a * z
    e02, e20 = bxz + a * y, bxz - a * y
    e12, e21 = byz - a * x, byz + a * x
    o0 = y * n2 - z * n1
    o1 = z * n0 - x * n2
    o2 = x * n1 - y * n0
    d0 = n0 + c1 * o0 + c2 * (y * o2 - z * o1)
    d1 = n1 + c1 * o1 + c2 * (z * o0 - x * o2)
    d2 = n2 + c1 * o2 + c2 * (x * o1 - y * o0)
    for i in range(3):
        r0, r1, r2 = r[i, 0], r[i, 1], r[i, 2]
        ro[i, 0] = r0 * e00 + r1 * e10 + r2 * e20
        ro[i, 1] = r0 * e01 + r1 * e11 + r2 * e21
        ro[i, 2] = r0 * e02 + r1 * e12 + r2 * e22
        po[i] = pos[i] + (r0 * d0 + r1 * d1 + r2 * d2)


@numba.njit(inline="always", cache=True)
def _accel(g, ginv, dl, dq, net, wb, cg, cb, r, x, w, mu, f, out):  # pragma: no cover
    """ξ̇ = G⁻¹(ad_ξᵀ G ξ − D_L ξ − D_Q ξ|ξ| + w_rest(R) + w) into out (mu, f scratch)."""
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += g[i, j] * x[j]
        mu[i] = acc
    n0, n1, n2, o0, o1, o2 = x[0], x[1], x[2], x[3], x[4], x[5]
    p0, p1, p2, q0, q1, q2 = mu[0], mu[1], mu[2], mu[3], mu[4], mu[5]
    f[0] = p1 * o2 - p2 * o1
    f[1] = p2 * o0 - p0 * o2
    f[2] = p0 * o1 - p1 * o0
    f[3] = (p1 * n2 - p2 * n1) + (q1 * o2 - q2 * o1)
    f[4] = (p2 * n0 - p0 * n2) + (q2 * o0 - q0 * o2)
    f[5] = (p0 * n1 - p1 * n0) + (q0 * o1 - q1 * o0)
    for i in range(6):
        d = dq[i] * x[i] * abs(x[i])
        for j in range(6):
            d += dl[i, j] * x[j]
        f[i] -= d
    d0, d1, d2 = r[2, 0], r[2, 1], r[2, 2]
    wg, bb = wb[0], wb[1]
    f[0] += net * d0
    f[1] += net * d1
    f[2] += net * d2
    f[3] += (cg[1] * wg * d2 - cg[2] * wg * d1) - (cb[1] * bb * d2 - cb[2] * bb * d1)
    f[4] += (cg[2] * wg * d0 - cg[0] * wg * d2) - (cb[2] * bb * d0 - cb[0] * bb * d2)
    f[5] += (cg[0] * wg * d1 - cg[1] * wg * d0) - (cb[0] * bb * d1 - cb[1] * bb * d0)
    for i in range(6):
        f[i] += w[i]
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += ginv[i, j] * f[j]
        out[i] = acc


@numba.njit(inline="always", cache=True)
def _bracket(a0, a1, a2, a3, a4, a5, y0, y1, y2, y3, y4, y5):  # pragma: no cover
    """[a, y] = (Ω_a × ν_y − Ω_y × ν_a, Ω_a × Ω_y)."""
    return ((a4 * y2 - a5 * y1) - (y4 * a2 - y5 * a1),
            (a5 * y0 - a3 * y2) - (y5 * a0 - y3 * a2),
            (a3 * y1 - a4 * y0) - (y3 * a1 - y4 * a0),
            a4 * y5 - a5 * y4,
            a5 * y3 - a3 * y5,
            a3 * y4 - a4 * y3)


@numba.njit(inline="always", cache=True)
def _dexpinv(th, x, out):  # pragma: no cover - compiled
    """out = x + ½[θ, x] + 1/12 [θ, [θ, x]]."""
    t0, t1, t2, t3, t4, t5 = th[0], th[1], th[2], th[3], th[4], th[5]
    b0, b1, b2, b3, b4, b5 = _bracket(t0, t1, t2, t3, t4, t5, x[0], x[1], x[2], x[3], x[4],
                                      x[5])
    c0, c1, c2, c3, c4, c5 = _bracket(t0, t1, t2, t3, t4, t5, b0, b1, b2, b3, b4, b5)
    out[0] = x[0] + 0.5 * b0 + c0 / 12.0
    out[1] = x[1] + 0.5 * b1 + c1 / 12.0
    out[2] = x[2] + 0.5 * b2 + c2 / 12.0
    out[3] = x[3] + 0.5 * b3 + c3 / 12.0
    out[4] = x[4] + 0.5 * b4 + c4 / 12.0
    out[5] = x[5] + 0.5 * b5 + c5 / 12.0


@numba.njit(parallel=True, cache=True)
def hand_rkmk4(g, ginv, dl, dq, weight, buoyancy, cg, cb, rot, pos, xi, wrench, h,
               nsteps):  # pragma: no cover - compiled
    """Advance N vehicles (rot (N, 3, 3), pos (N, 3), xi (N, 6), in place) by ``nsteps``
    RKMK4 steps of h under the constant body wrench (6,)."""
    n = xi.shape[0]
    net = weight - buoyancy
    wb = np.array([weight, buoyancy])
    for v in numba.prange(n):
        r = rot[v].copy()
        b = pos[v].copy()
        x = xi[v].copy()
        kt = np.empty((4, 6))
        kx = np.empty((4, 6))
        th = np.empty(6)
        xs = np.empty(6)
        rs = np.empty((3, 3))
        bs = np.empty(3)
        acc = np.empty(6)
        mu = np.empty(6)
        f = np.empty(6)
        for _ in range(nsteps):
            for s in range(4):
                if s == 0:
                    for i in range(6):
                        th[i] = 0.0
                        xs[i] = x[i]
                    rs[:, :] = r
                else:
                    c = 0.5 * h if s < 3 else h
                    for i in range(6):
                        th[i] = c * kt[s - 1, i]
                        xs[i] = x[i] + c * kx[s - 1, i]
                    _advance(r, b, th, rs, bs)
                _accel(g, ginv, dl, dq, net, wb, cg, cb, rs, xs, wrench, mu, f, acc)
                for i in range(6):
                    kx[s, i] = acc[i]
                if s == 0:
                    for i in range(6):
                        kt[0, i] = xs[i]
                else:
                    _dexpinv(th, xs, acc)
                    for i in range(6):
                        kt[s, i] = acc[i]
            w6 = h / 6.0
            for i in range(6):
                th[i] = w6 * (kt[0, i] + 2.0 * kt[1, i] + 2.0 * kt[2, i] + kt[3, i])
                x[i] = x[i] + w6 * (kx[0, i] + 2.0 * kx[1, i] + 2.0 * kx[2, i] + kx[3, i])
            _advance(r, b, th, rs, bs)
            r[:, :] = rs
            b[:] = bs
        rot[v] = r
        pos[v] = b
        xi[v] = x


def run_hand(vehicle, n: int, nsteps: int, h: float, wrench, xi0):
    """A callable that runs the hand kernel on n vehicles (the same start as geoauv's
    benchmark kernel) and returns the final (rot, pos, xi)."""
    from geoauv.dynamics import ModelParameters

    p = ModelParameters.from_vehicle(vehicle)
    g = np.ascontiguousarray(p.metric)
    ginv = np.ascontiguousarray(p.metric_inv)
    dl = np.ascontiguousarray(p.linear_damping)
    dq = np.ascontiguousarray(p.quadratic)
    w = np.ascontiguousarray(wrench, dtype=float)
    cg = np.ascontiguousarray(p.cg, dtype=float)
    cb = np.ascontiguousarray(p.cb, dtype=float)

    def go():
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        pos = np.zeros((n, 3))
        xi = np.array(np.broadcast_to(xi0, (n, 6)))
        hand_rkmk4(g, ginv, dl, dq, float(p.weight), float(p.buoyancy), cg, cb, rot, pos,
                   xi, w, h, nsteps)
        return rot, pos, xi

    return go
