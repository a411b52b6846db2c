"""THE dynamics model, compiled: forward and inverse dynamics of one vehicle state.

Body-frame Kirchhoff / Euler–Poincaré form on SE(3) (seed Eqs. 2.36–2.38, 2.41–2.42,
2.79, 2.90; docs/conventions.md):

    G ξ̇ = ad_ξᵀ M_RB ξ + ad_{ξr}ᵀ M_A ξr − M_A (Ω × ν_c, 0) − D_L ξr − D_Q(ξr) + w_rest(R) + w

with G = M_RB + M_A, ξ = (ν, Ω), ξr = (ν − Rᵀ v_c, Ω) (v_c a steady, uniform current in
the earth frame, ν_c = Rᵀ v_c), D_Q(ξ)_i = D_i ξ_i |ξ_i| (seed Eq. 2.76) and w_rest the
gravity/buoyancy wrench of seed Eqs. 2.34–2.35.  Without current the two Kirchhoff terms
combine into ad_ξᵀ G ξ.

:func:`rhs_into` is the only place where these terms are written.  The public numpy
functions of :mod:`geoauv.dynamics.equations` (``body_acceleration``,
``inverse_dynamics``) and the integrators of :mod:`geoauv.simulation` call it, one state
at a time, from compiled loops.

A model is handed to the kernels as a flat row of floats per member (:func:`pack`):
the layout is given by the offsets below.  Quadratic-drag tables are shared by a batch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._jit import jit, prange

Array = NDArray[np.float64]

# offsets into a packed parameter row (row-major 6×6 matrices)
G_ = 0          # metric G = M_RB + M_A
GINV = 36       # G⁻¹
MRB = 72        # rigid-body metric M_RB
MA = 108        # added mass M_A
DL = 144        # linear damping D_L
QUAD = 180      # quadratic drag coefficients where no table applies (6)
DSCALE = 186    # factor on the table values (6)
WEIGHT = 192
BUOY = 193
CG = 194        # (3)
CB = 197        # (3)
CUR = 200       # current, earth frame (3)
ROW = 203


def pack(params: Any) -> tuple[Array, Array, Array, NDArray[np.int64], NDArray[np.int64]]:
    """(rows (M, ROW), table speeds (6, L), table values (6, L), table sizes (6,),
    flags (has_current, has_cg)) of a :class:`~geoauv.dynamics.ModelParameters`.

    M = 1 for a single model, N for a batch (shared fields are repeated).  Cached on the
    parameters object (they are frozen)."""
    cached = params.__dict__.get("_packed")
    if cached is not None:
        return cached  # type: ignore[no-any-return]
    shape = params.batch_shape
    n = int(shape[0]) if shape else 1
    rows = np.empty((n, ROW))

    def put(offset: int, value: Any, width: int) -> None:
        a = np.asarray(value, dtype=float)
        rows[:, offset:offset + width] = np.broadcast_to(
            a.reshape(a.shape[:-2] + (-1,)) if width == 36 else a.reshape(
                a.shape[:-1] + (width,)) if width > 1 else a.reshape(a.shape + (1,)),
            (n, width))

    put(G_, params.metric, 36)
    put(GINV, params.metric_inv, 36)
    put(MRB, params.rigid_metric, 36)
    put(MA, params.added_mass, 36)
    put(DL, params.linear_damping, 36)
    put(QUAD, params.quadratic, 6)
    put(DSCALE, params.drag_scale, 6)
    put(WEIGHT, params.weight, 1)
    put(BUOY, params.buoyancy, 1)
    put(CG, params.cg, 3)
    put(CB, params.cb, 3)
    put(CUR, params.current, 3)
    width = max([1] + [len(s) for s, _ in params.drag_tables.values()])
    tx = np.zeros((6, width))
    ty = np.zeros((6, width))
    tn = np.zeros(6, dtype=np.int64)
    for axis, (s, d) in params.drag_tables.items():
        tx[axis, :len(s)] = s
        ty[axis, :len(d)] = d
        tn[axis] = len(s)
    flags = np.array([params.has_current, params.has_cg_offset], dtype=np.int64)
    out = (np.ascontiguousarray(rows), tx, ty, tn, flags)
    params.__dict__["_packed"] = out
    return out


def flat(a: Array, shape: tuple[int, ...], tail: tuple[int, ...]) -> Array:
    """``a`` broadcast to shape + tail, as a contiguous (n, *tail) array."""
    return np.ascontiguousarray(np.broadcast_to(a, shape + tail), dtype=np.float64).reshape(
        (-1,) + tail)


def members(params: Any, shape: tuple[int, ...]) -> NDArray[np.int64]:
    """For every state of a batch of ``shape``, the row of the packed model it uses."""
    nrows = int(np.prod(params.batch_shape, dtype=int)) if params.batch_shape else 1
    idx = np.arange(nrows, dtype=np.int64).reshape(params.batch_shape)
    return np.ascontiguousarray(np.broadcast_to(idx, shape)).reshape(-1)


@jit()
def interp(x: float, xs: Array, ys: Array, n: int) -> float:  # pragma: no cover - compiled
    """numpy.interp at one point: linear between the table points, clamped at its ends."""
    if x <= xs[0]:
        return ys[0]  # type: ignore[no-any-return]
    if x >= xs[n - 1]:
        return ys[n - 1]  # type: ignore[no-any-return]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    slope = (ys[lo + 1] - ys[lo]) / (xs[lo + 1] - xs[lo])
    return slope * (x - xs[lo]) + ys[lo]  # type: ignore[no-any-return]


@jit()
def _mv6(p: Array, off: int, x0: float, x1: float, x2: float, x3: float, x4: float,
         x5: float) -> tuple[float, float, float, float, float, float]:  # pragma: no cover
    """The 6×6 matrix stored row-major at p[off:off + 36] times x."""
    o = off
    y0 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    o += 6
    y1 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    o += 6
    y2 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    o += 6
    y3 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    o += 6
    y4 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    o += 6
    y5 = p[o] * x0 + p[o + 1] * x1 + p[o + 2] * x2 + p[o + 3] * x3 + p[o + 4] * x4 + p[o + 5] * x5
    return y0, y1, y2, y3, y4, y5


@jit()
def _coad(n0: float, n1: float, n2: float, w0: float, w1: float, w2: float, m0: float,
          m1: float, m2: float, m3: float, m4: float, m5: float
          ) -> tuple[float, float, float, float, float, float]:  # pragma: no cover
    """ad_ξᵀ μ for ξ = (ν, Ω), μ = (P, Π): (P × Ω, P × ν + Π × Ω) (seed Eqs. 2.41–2.42)."""
    return (m1 * w2 - m2 * w1, m2 * w0 - m0 * w2, m0 * w1 - m1 * w0,
            (m1 * n2 - m2 * n1) + (m4 * w2 - m5 * w1),
            (m2 * n0 - m0 * n2) + (m5 * w0 - m3 * w2),
            (m0 * n1 - m1 * n0) + (m3 * w1 - m4 * w0))


@jit()
def rhs_into(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, rot: Array,
             xi: Array, dc: Array, use_dc: bool, out: Array) -> None:  # pragma: no cover
    """All body-frame terms of G ξ̇ except the control wrench, into ``out`` (6).

    p : packed row; rot (3, 3) body → earth; xi (6,) twist; dc (6,) quadratic drag
    coefficients used instead of the tables when ``use_dc``.
    """
    nu0, nu1, nu2, om0, om1, om2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    has_cur = flags[0] != 0
    # relative twist ξr (seed §2.6: the fluid terms act on the velocity through the water)
    if has_cur:
        c0, c1, c2 = p[CUR], p[CUR + 1], p[CUR + 2]
        nc0 = rot[0, 0] * c0 + rot[1, 0] * c1 + rot[2, 0] * c2
        nc1 = rot[0, 1] * c0 + rot[1, 1] * c1 + rot[2, 1] * c2
        nc2 = rot[0, 2] * c0 + rot[1, 2] * c1 + rot[2, 2] * c2
        r0, r1, r2 = nu0 - nc0, nu1 - nc1, nu2 - nc2
    else:
        r0, r1, r2 = nu0, nu1, nu2
    # Kirchhoff terms ad_ξᵀ μ = (P × Ω, P × ν + Π × Ω) (seed Eqs. 2.41–2.42)
    if has_cur:
        a0, a1, a2, a3, a4, a5 = _mv6(p, MRB, nu0, nu1, nu2, om0, om1, om2)
        k0, k1, k2, k3, k4, k5 = _coad(nu0, nu1, nu2, om0, om1, om2, a0, a1, a2, a3, a4, a5)
        a0, a1, a2, a3, a4, a5 = _mv6(p, MA, r0, r1, r2, om0, om1, om2)
        e0, e1, e2, e3, e4, e5 = _coad(r0, r1, r2, om0, om1, om2, a0, a1, a2, a3, a4, a5)
        k0, k1, k2, k3, k4, k5 = k0 + e0, k1 + e1, k2 + e2, k3 + e3, k4 + e4, k5 + e5
        # transport of the added mass by the rotating frame: − M_A (Ω × ν_c, 0)
        v0, v1, v2 = nu0 - r0, nu1 - r1, nu2 - r2
        t0 = om1 * v2 - om2 * v1
        t1 = om2 * v0 - om0 * v2
        t2 = om0 * v1 - om1 * v0
        a0, a1, a2, a3, a4, a5 = _mv6(p, MA, t0, t1, t2, 0.0, 0.0, 0.0)
        k0, k1, k2, k3, k4, k5 = k0 - a0, k1 - a1, k2 - a2, k3 - a3, k4 - a4, k5 - a5
    else:
        a0, a1, a2, a3, a4, a5 = _mv6(p, G_, nu0, nu1, nu2, om0, om1, om2)
        k0, k1, k2, k3, k4, k5 = _coad(nu0, nu1, nu2, om0, om1, om2, a0, a1, a2, a3, a4, a5)
    out[0], out[1], out[2], out[3], out[4], out[5] = k0, k1, k2, k3, k4, k5
    # damping − (D_L ξr + D_Q(ξr)) (seed Eq. 2.76); D_i from the speed tables at |ξr_i|
    for i in range(6):
        out[i] -= _damping_row(p, tx, ty, tn, i, r0, r1, r2, om0, om1, om2, dc, use_dc)
    # gravity and buoyancy −g(η) (seed Eqs. 2.34–2.35)
    f0, f1, f2, m0, m1, m2 = _restoring(p, flags, rot)
    out[0] += f0
    out[1] += f1
    out[2] += f2
    out[3] += m0
    out[4] += m1
    out[5] += m2


@jit()
def drag_coefficient(p: Array, tx: Array, ty: Array, tn: Array, i: int,
                     speed: float) -> float:  # pragma: no cover - compiled
    """Quadratic drag coefficient D_i at |speed|: drag_scale_i · table_i(|v|) where axis i
    has a speed table, else the constant quadratic_i."""
    if tn[i] > 0:
        return p[DSCALE + i] * interp(abs(speed), tx[i], ty[i], tn[i])  # type: ignore
    return p[QUAD + i]  # type: ignore[no-any-return]


@jit()
def _damping_row(p: Array, tx: Array, ty: Array, tn: Array, i: int, r0: float, r1: float,
                 r2: float, r3: float, r4: float, r5: float, dc: Array,
                 use_dc: bool) -> float:  # pragma: no cover - compiled
    """Component i of D_L ξr + D_Q(ξr), D_Q(ξ)_i = D_i ξ_i |ξ_i| (seed Eq. 2.76)."""
    rel = (r0, r1, r2, r3, r4, r5)
    ri = rel[i]
    coeff = dc[i] if use_dc else drag_coefficient(p, tx, ty, tn, i, ri)
    o = DL + 6 * i
    s = (p[o] * r0 + p[o + 1] * r1 + p[o + 2] * r2 + p[o + 3] * r3 + p[o + 4] * r4
         + p[o + 5] * r5)
    return s + coeff * ri * abs(ri)  # type: ignore[no-any-return]


@jit()
def _restoring(p: Array, flags: Array, rot: Array
               ) -> tuple[float, float, float, float, float, float]:  # pragma: no cover
    """−g(η) about O_B in the body frame (seed Eqs. 2.34–2.35): force (W − B) Rᵀe3, moment
    r_G × (W Rᵀe3) − r_B × (B Rᵀe3); rot (3, 3) body → earth (NED, z down)."""
    d0, d1, d2 = rot[2, 0], rot[2, 1], rot[2, 2]  # Rᵀ e3: "down" in body coordinates
    w = p[WEIGHT]
    b = p[BUOY]
    bd0, bd1, bd2 = b * d0, b * d1, b * d2
    cb0, cb1, cb2 = p[CB], p[CB + 1], p[CB + 2]
    m0 = -(cb1 * bd2 - cb2 * bd1)
    m1 = -(cb2 * bd0 - cb0 * bd2)
    m2 = -(cb0 * bd1 - cb1 * bd0)
    if flags[1] != 0:
        wd0, wd1, wd2 = w * d0, w * d1, w * d2
        cg0, cg1, cg2 = p[CG], p[CG + 1], p[CG + 2]
        m0 += cg1 * wd2 - cg2 * wd1
        m1 += cg2 * wd0 - cg0 * wd2
        m2 += cg0 * wd1 - cg1 * wd0
    return (w - b) * d0, (w - b) * d1, (w - b) * d2, m0, m1, m2

@jit()
def accel_into(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, rot: Array,
               xi: Array, wrench: Array, tmp: Array, out: Array) -> None:  # pragma: no cover
    """Body acceleration ξ̇ = G⁻¹ (rhs + w) into ``out`` (6); ``tmp`` is (6,) scratch."""
    rhs_into(p, tx, ty, tn, flags, rot, xi, tmp, False, tmp)
    for i in range(6):
        tmp[i] += wrench[i]
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += p[GINV + 6 * i + j] * tmp[j]
        out[i] = s


@jit(parallel=True)
def accel_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
               rot: Array, xi: Array, wrench: Array, dc: Array, use_dc: bool,
               out: Array) -> None:  # pragma: no cover - compiled
    """ξ̇ for n states (rot (n, 3, 3), xi (n, 6), wrench (n, 6) → out (n, 6)); member
    ``pidx[k]`` of ``rows`` applies to state k; ``dc`` (n, 6) replaces the drag tables
    when ``use_dc``."""
    for k in prange(xi.shape[0]):
        tmp = np.empty(6)
        rhs_into(rows[pidx[k]], tx, ty, tn, flags, rot[k], xi[k], dc[k],
                 use_dc, tmp)
        p = rows[pidx[k]]
        for i in range(6):
            tmp[i] += wrench[k, i]
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += p[GINV + 6 * i + j] * tmp[j]
            out[k, i] = s


@jit(parallel=True)
def inverse_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
                 rot: Array, xi: Array, acc: Array, dc: Array, use_dc: bool,
                 out: Array) -> None:  # pragma: no cover - compiled
    """w = G ξ̇ − rhs for n states: the exact inverse of :func:`accel_many`."""
    for k in prange(xi.shape[0]):
        tmp = np.empty(6)
        rhs_into(rows[pidx[k]], tx, ty, tn, flags, rot[k], xi[k], dc[k],
                 use_dc, tmp)
        p = rows[pidx[k]]
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += p[G_ + 6 * i + j] * acc[k, j]
            out[k, i] = s - tmp[i]


@jit(parallel=True)
def restoring_many(rows: Array, pidx: Array, flags: Array, rot: Array,
                   out: Array) -> None:  # pragma: no cover - compiled
    """:func:`_restoring` for n rotations (n, 3, 3) → out (n, 6)."""
    for k in prange(rot.shape[0]):
        f0, f1, f2, m0, m1, m2 = _restoring(rows[pidx[k]], flags, rot[k])
        out[k, 0], out[k, 1], out[k, 2] = f0, f1, f2
        out[k, 3], out[k, 4], out[k, 5] = m0, m1, m2


@jit(parallel=True)
def damping_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, rel: Array,
                 dc: Array, use_dc: bool, out: Array) -> None:  # pragma: no cover
    """D_L ξr + D_Q(ξr) for n relative twists (n, 6) → out (n, 6)."""
    for k in prange(rel.shape[0]):
        r = rel[k]
        for i in range(6):
            out[k, i] = _damping_row(rows[pidx[k]], tx, ty, tn, i, r[0], r[1], r[2], r[3],
                                     r[4], r[5], dc[k], use_dc)


@jit(parallel=True)
def drag_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, speed: Array,
              out: Array) -> None:  # pragma: no cover - compiled
    """Quadratic drag coefficients (n, 6) at per-axis speeds (n, 6)."""
    for k in prange(speed.shape[0]):
        for i in range(6):
            out[k, i] = drag_coefficient(rows[pidx[k]], tx, ty, tn, i, speed[k, i])
