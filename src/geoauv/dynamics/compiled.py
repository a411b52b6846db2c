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

from .._jit import inline_copy, jit, prange
from ..geometry.kernels import log_se3
from ..geometry.so3 import _LIM_A, _LIM_B, _LIM_C, _SER_A, _SER_B, _SER_C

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
DCOEF = 203     # factor of the per-axis drag table: drag_scale_i, or quadratic_i (6)
ROW = 209


#: (rows, table speeds, table values, table sizes, flags): see :func:`pack_rows`.
Packed = tuple[Array, Array, Array, NDArray[np.int64], NDArray[np.int64]]


def pack(params: Any) -> Packed:
    """The packed arrays of a :class:`~geoauv.dynamics.ModelParameters`, computed once per
    parameters object (:attr:`~geoauv.dynamics.ModelParameters.packed`).

    Parameters
    ----------
    params : ModelParameters
        One model or a batch.

    Returns
    -------
    tuple
        (rows, table speeds, table values, table sizes, flags), see :func:`pack_rows`.
    """
    return params.packed  # type: ignore[no-any-return]


def pack_rows(params: Any) -> Packed:
    """Pack a :class:`~geoauv.dynamics.ModelParameters` for the compiled kernels.

    Parameters
    ----------
    params : ModelParameters
        One model or a batch of N.

    Returns
    -------
    tuple
        rows (M, ROW), table speeds (6, L), table values (6, L), table sizes (6,), flags
        (has_current, has_cg); M = 1 for a single model, N for a batch (shared fields
        are repeated).
    """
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
    # every axis gets a table: an axis without one has the one-point table 1.0 and its
    # constant quadratic_i as factor (so that no branch is needed in the kernels)
    width = max([1] + [len(s) for s, _ in params.drag_tables.values()])
    tx = np.zeros((6, width))
    ty = np.ones((6, width))
    tn = np.ones(6, dtype=np.int64)
    coef = np.array(np.broadcast_to(params.quadratic, (n, 6)), dtype=float)
    for axis, (s, d) in params.drag_tables.items():
        tx[axis, :len(s)] = s
        ty[axis, :len(d)] = d
        tn[axis] = len(s)
        coef[:, axis] = np.broadcast_to(params.drag_scale, (n, 6))[:, axis]
    rows[:, DCOEF:DCOEF + 6] = coef
    flags = np.array([params.has_current, params.has_cg_offset], dtype=np.int64)
    return np.ascontiguousarray(rows), tx, ty, tn, flags


def flat(a: Array, shape: tuple[int, ...], tail: tuple[int, ...]) -> Array:
    """``a`` broadcast to shape + tail, as a contiguous (n, *tail) array.

    Parameters
    ----------
    a : array
        Values broadcastable to shape + tail.
    shape : tuple of int
        The batch shape.
    tail : tuple of int
        The shape of one item.

    Returns
    -------
    (n, *tail) ndarray of float64
        n = prod(shape).
    """
    # writable (a read-only view would be another type, compiled again)
    return np.require(np.broadcast_to(a, shape + tail), np.float64, ["C", "W"]).reshape(
        (-1,) + tail)


def members(params: Any, shape: tuple[int, ...]) -> NDArray[np.int64]:
    """For every state of a batch of ``shape``, the row of the packed model it uses.

    Parameters
    ----------
    params : ModelParameters
        One model or a batch broadcastable to ``shape``.
    shape : tuple of int
        The batch shape of the states.

    Returns
    -------
    (prod(shape),) int64 ndarray
        Row indices into :func:`pack_rows`' rows.
    """
    nrows = int(np.prod(params.batch_shape, dtype=int)) if params.batch_shape else 1
    idx = np.arange(nrows, dtype=np.int64).reshape(params.batch_shape)
    return np.require(np.broadcast_to(idx, shape), np.int64, ["C", "W"]).reshape(-1)


@jit(inline=True)
def interp(x: float, xs: Array, ys: Array, row: int, n: int) -> float:  # pragma: no cover
    """numpy.interp at one point on table ``row`` (its first n entries): linear between the
    table points, clamped at its ends (NaN gives NaN).

    Parameters
    ----------
    x : float
        Where.
    xs, ys : (6, L) arrays
        Table abscissae and values.
    row : int
        The table.
    n : int
        Its length.

    Returns
    -------
    float
        The interpolated value.
    """
    if x != x:
        return x
    if x <= xs[row, 0]:
        return ys[row, 0]  # type: ignore[no-any-return]
    if x >= xs[row, n - 1]:
        return ys[row, n - 1]  # type: ignore[no-any-return]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[row, mid] <= x:
            lo = mid
        else:
            hi = mid
    slope = (ys[row, lo + 1] - ys[row, lo]) / (xs[row, lo + 1] - xs[row, lo])
    return slope * (x - xs[row, lo]) + ys[row, lo]  # type: ignore[no-any-return]


@jit(inline=True)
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


@jit(inline=True)
def _coad(n0: float, n1: float, n2: float, w0: float, w1: float, w2: float, m0: float,
          m1: float, m2: float, m3: float, m4: float, m5: float
          ) -> tuple[float, float, float, float, float, float]:  # pragma: no cover
    """ad_ξᵀ μ for ξ = (ν, Ω), μ = (P, Π): (P × Ω, P × ν + Π × Ω) (seed Eqs. 2.41–2.42)."""
    return (m1 * w2 - m2 * w1, m2 * w0 - m0 * w2, m0 * w1 - m1 * w0,
            (m1 * n2 - m2 * n1) + (m4 * w2 - m5 * w1),
            (m2 * n0 - m0 * n2) + (m5 * w0 - m3 * w2),
            (m0 * n1 - m1 * n0) + (m3 * w1 - m4 * w0))


@jit(nrt=False)
def rhs_into(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, rot: Array,
             xi: Array, dc: Array, out: Array) -> None:  # pragma: no cover
    """All body-frame terms of G ξ̇ except the control wrench, into ``out``.

    Parameters
    ----------
    p : (ROW,) array
        One packed model (a row of :func:`pack_rows`).
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    rot : (3, 3) array
        Body → earth rotation.
    xi : (6,) array
        Body twist.
    dc : (6,) or (0,) array
        Quadratic drag coefficients used instead of the tables, or empty for the tables.
    out : (6,) array
        Written: ad_ξᵀ M_RB ξ + ad_ξrᵀ M_A ξ_r − M_A (Ω × ν_c, 0) − D(ξ_r) + w_rest(R).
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
    # damping − (D_L ξr + D_Q(ξr)) (seed Eq. 2.76); D_i from the speed tables at |ξr_i|
    _damping_into(p, tx, ty, tn, r0, r1, r2, om0, om1, om2, dc, dc.shape[0] == 6, out)
    # gravity and buoyancy −g(η) (seed Eqs. 2.34–2.35)
    f0, f1, f2, m0, m1, m2 = _restoring(p, flags, rot)
    out[0] = (k0 - out[0]) + f0
    out[1] = (k1 - out[1]) + f1
    out[2] = (k2 - out[2]) + f2
    out[3] = (k3 - out[3]) + m0
    out[4] = (k4 - out[4]) + m1
    out[5] = (k5 - out[5]) + m2


@jit(inline=True)
def drag_coefficient(p: Array, tx: Array, ty: Array, tn: Array, i: int,
                     speed: float) -> float:  # pragma: no cover - compiled
    """Quadratic drag coefficient D_i at |speed|: drag_scale_i · table_i(|v|) on an axis with
    a speed table, else the constant quadratic_i (see :func:`pack_rows`).

    Parameters
    ----------
    p : (ROW,) array
        One packed model (a row of :func:`pack_rows`).
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    i : int
        Axis 0..5.
    speed : float
        Speed along the axis (its sign is ignored).

    Returns
    -------
    float
        D_i.
    """
    return p[DCOEF + i] * interp(abs(speed), tx, ty, i, tn[i])  # type: ignore


@jit(inline=True)
def _quadratic(p: Array, tx: Array, ty: Array, tn: Array, i: int, ri: float, dc: Array,
               use_dc: bool) -> float:  # pragma: no cover - compiled
    """D_i ξ_i |ξ_i| of axis i at ξr_i = ri (D_i = dc[i] when use_dc)."""
    if use_dc:
        coeff = dc[i]
    else:
        coeff = drag_coefficient(p, tx, ty, tn, i, ri)
    return coeff * ri * abs(ri)  # type: ignore[no-any-return]


@jit(inline=True)
def _damping_into(p: Array, tx: Array, ty: Array, tn: Array, r0: float, r1: float, r2: float,
                  r3: float, r4: float, r5: float, dc: Array, use_dc: bool,
                  out: Array) -> None:  # pragma: no cover - compiled
    """D_L ξr + D_Q(ξr) into out (6), D_Q(ξ)_i = D_i ξ_i |ξ_i| (seed Eq. 2.76)."""
    out[0], out[1], out[2], out[3], out[4], out[5] = r0, r1, r2, r3, r4, r5
    for i in range(6):
        out[i] = _quadratic(p, tx, ty, tn, i, out[i], dc, use_dc)
    l0, l1, l2, l3, l4, l5 = _mv6(p, DL, r0, r1, r2, r3, r4, r5)
    out[0] = l0 + out[0]
    out[1] = l1 + out[1]
    out[2] = l2 + out[2]
    out[3] = l3 + out[3]
    out[4] = l4 + out[4]
    out[5] = l5 + out[5]


@jit(inline=True)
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

@jit(inline=True)
def _solve_into(p: Array, wrench: Array, out: Array) -> None:  # pragma: no cover - compiled
    """ξ̇ = G⁻¹ (rhs + w) into out (6), which holds rhs on entry (the model above)."""
    a0, a1, a2, a3, a4, a5 = _mv6(p, GINV, out[0] + wrench[0], out[1] + wrench[1],
                                  out[2] + wrench[2], out[3] + wrench[3],
                                  out[4] + wrench[4], out[5] + wrench[5])
    out[0], out[1], out[2], out[3], out[4], out[5] = a0, a1, a2, a3, a4, a5


@jit(nrt=False)
def accel_into(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, rot: Array,
               xi: Array, wrench: Array, dc: Array, out: Array) -> None:  # pragma: no cover
    """Body acceleration ξ̇ = G⁻¹ (rhs + w) into ``out``.

    Parameters
    ----------
    p : (ROW,) array
        One packed model (a row of :func:`pack_rows`).
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    rot : (3, 3) array
        Body → earth rotation.
    xi : (6,) array
        Body twist.
    wrench : (6,) array
        Control wrench.
    dc : (12,) array
        Scratch.
    out : (6,) array
        Written: ξ̇.
    """
    rhs_into(p, tx, ty, tn, flags, rot, xi, dc[:0], out)
    _solve_into(p, wrench, out)


@jit(group="model")
def accel_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
               rot: Array, xi: Array, wrench: Array, dc: Array, use_dc: bool,
               out: Array) -> None:  # pragma: no cover - compiled
    """ξ̇ for n states, state k using model ``pidx[k]`` of ``rows``.

    Parameters
    ----------
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    rot : (n, 3, 3) array
        Rotations.
    xi : (n, 6) array
        Twists.
    wrench : (n, 6) array
        Control wrenches.
    dc : (n, 6) array
        Drag coefficients replacing the tables when ``use_dc``.
    use_dc : bool
        Whether ``dc`` applies.
    out : (n, 6) array
        Written: ξ̇.
    """
    for k in range(xi.shape[0]):
        p = rows[pidx[k]]
        o = out[k]
        rhs_into(p, tx, ty, tn, flags, rot[k], xi[k], dc[k] if use_dc else dc[k, :0], o)
        _solve_into(p, wrench[k], o)



@jit(group="planner")
def inverse_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
                 rot: Array, xi: Array, acc: Array, dc: Array, use_dc: bool,
                 out: Array) -> None:  # pragma: no cover - compiled
    """w = G ξ̇ − rhs for n states: the exact inverse of :func:`accel_many`.

    Parameters
    ----------
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    rot : (n, 3, 3) array
        Rotations.
    xi : (n, 6) array
        Twists.
    acc : (n, 6) array
        Body accelerations.
    dc : (n, 6) array
        Drag coefficients replacing the tables when ``use_dc``.
    use_dc : bool
        Whether ``dc`` applies.
    out : (n, 6) array
        Written: the control wrenches.
    """
    for k in range(xi.shape[0]):
        tmp = np.empty(6)
        rhs_into(rows[pidx[k]], tx, ty, tn, flags, rot[k], xi[k],
                 dc[k] if use_dc else dc[k, :0], tmp)
        p = rows[pidx[k]]
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += p[G_ + 6 * i + j] * acc[k, j]
            out[k, i] = s - tmp[i]



@jit(group="planner")
def restoring_many(rows: Array, pidx: Array, flags: Array, rot: Array,
                   out: Array) -> None:  # pragma: no cover - compiled
    """Gravity and buoyancy wrench (seed Eqs. 2.34–2.35) for n rotations.

    Parameters
    ----------
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    flags : (2,) int array
        (has_current, has_cg).
    rot : (n, 3, 3) array
        Rotations.
    out : (n, 6) array
        Written: the restoring wrenches.
    """
    for k in range(rot.shape[0]):
        f0, f1, f2, m0, m1, m2 = _restoring(rows[pidx[k]], flags, rot[k])
        out[k, 0], out[k, 1], out[k, 2] = f0, f1, f2
        out[k, 3], out[k, 4], out[k, 5] = m0, m1, m2



@jit(group="model")
def damping_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, rel: Array,
                 dc: Array, use_dc: bool, out: Array) -> None:  # pragma: no cover
    """D_L ξr + D_Q(ξr) for n relative twists.

    Parameters
    ----------
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    rel : (n, 6) array
        Twists relative to the water.
    dc : (n, 6) array
        Drag coefficients replacing the tables when ``use_dc``.
    use_dc : bool
        Whether ``dc`` applies.
    out : (n, 6) array
        Written: the dissipative wrenches.
    """
    for k in range(rel.shape[0]):
        r = rel[k]
        _damping_into(rows[pidx[k]], tx, ty, tn, r[0], r[1], r[2], r[3], r[4], r[5], dc[k],
                      use_dc, out[k])



@jit(group="planner")
def drag_many(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, speed: Array,
              out: Array) -> None:  # pragma: no cover - compiled
    """Quadratic drag coefficients at per-axis speeds.

    Parameters
    ----------
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    speed : (n, 6) array
        Speeds (signs ignored).
    out : (n, 6) array
        Written: the coefficients (:func:`drag_coefficient`).
    """
    for k in range(speed.shape[0]):
        for i in range(6):
            out[k, i] = drag_coefficient(rows[pidx[k]], tx, ty, tn, i, speed[k, i])



# ======================================================================================
# The stepping core: RKMK4 on SE(3) × R⁶ and the adaptive path's right-hand side.
# (In this module with the model on purpose: Numba's cache is invalidated per source
# file, so a kernel cached in another file would keep using an outdated model.)
# ======================================================================================

_SA = np.array(_SER_A)
_SB = np.array(_SER_B)
_SC = np.array(_SER_C)

#: the model inlined into the stage kernel
_rhs_inline = inline_copy(rhs_into)

#: divergence codes
OK, NONFINITE, TOO_FAST = 0, 1, 2

#: the SE(3) log of the feedback law, inlined into the stepping loop
_log_se3 = inline_copy(log_se3)


@jit(inline=True)
def _horner(t: float, c: Array) -> float:  # pragma: no cover - compiled
    out = c[c.shape[0] - 1]
    for k in range(c.shape[0] - 2, -1, -1):
        out = out * t + c[k]
    return out  # type: ignore[no-any-return]


@jit(inline=True)
def _horner6(t: float, c: Array) -> float:  # pragma: no cover - compiled
    """The first six terms of the series c: enough below θ² = _SHORT (the next term is
    below 1e-16 of the first)."""
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))


#: θ² below which six terms of each series are exact to rounding (θ < 0.1 rad: an RKMK4
#: step; the dropped terms are below θ¹²/13! < 2e-22)
_SHORT = 0.01


@jit(inline=True)
def _coeffs(theta: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³ as in geoauv.geometry.so3 (series below
    the same limits; six terms of them for the small angles of a step)."""
    t = theta * theta
    if t < _SHORT:
        return _horner6(t, _SA), _horner6(t, _SB), _horner6(t, _SC)
    if theta < _LIM_A:
        a = _horner(t, _SA)
    else:
        a = np.sin(theta) / theta
    if theta < _LIM_B:
        b = _horner(t, _SB)
    else:
        h = np.sin(0.5 * theta) / theta
        b = 2.0 * h * h
    if theta < _LIM_C:
        c = _horner(t, _SC)
    else:
        c = (theta - np.sin(theta)) / theta**3
    return a, b, c


@jit(inline=True)
def advance(rot: Array, pos: Array, th: Array, rot_out: Array,
            pos_out: Array) -> None:  # pragma: no cover - compiled
    """g · exp(θ) for g = (R, b): R exp_so3(Ω_θ), b + R J_l(Ω_θ) ν_θ (seed §2.2).

    Parameters
    ----------
    rot : (3, 3) array
        R.
    pos : (3,) array
        b.
    th : (6,) array
        θ = (ν_θ, Ω_θ).
    rot_out : (3, 3) array
        Written: the new rotation.
    pos_out : (3,) array
        Written: the new position.
    """
    n0, n1, n2, x, y, z = th[0], th[1], th[2], th[3], th[4], th[5]
    sq = x * x + y * y + z * z
    a, c1, c2 = _coeffs(np.sqrt(sq))
    # exp_so3 = I + a ŵ + c1 ŵ² with ŵ² = w wᵀ − |w|² I
    e00 = 1.0 + c1 * (x * x - sq)
    e11 = 1.0 + c1 * (y * y - sq)
    e22 = 1.0 + c1 * (z * z - sq)
    bxy, bxz, byz = c1 * x * y, c1 * x * z, c1 * y * z
    ax, ay, az = a * x, a * y, a * z
    e01, e10 = bxy - az, bxy + az
    e02, e20 = bxz + ay, bxz - ay
    e12, e21 = byz - ax, byz + ax
    # b = ν + c1 Ω × ν + c2 Ω × (Ω × ν)
    o0 = y * n2 - z * n1
    o1 = z * n0 - x * n2
    o2 = x * n1 - y * n0
    d0 = n0 + c1 * o0 + c2 * (y * o2 - z * o1)
    d1 = n1 + c1 * o1 + c2 * (z * o0 - x * o2)
    d2 = n2 + c1 * o2 + c2 * (x * o1 - y * o0)
    for i in range(3):
        r0, r1, r2 = rot[i, 0], rot[i, 1], rot[i, 2]
        rot_out[i, 0] = r0 * e00 + r1 * e10 + r2 * e20
        rot_out[i, 1] = r0 * e01 + r1 * e11 + r2 * e21
        rot_out[i, 2] = r0 * e02 + r1 * e12 + r2 * e22
        pos_out[i] = pos[i] + (r0 * d0 + r1 * d1 + r2 * d2)


@jit(inline=True)
def _bracket(x0: float, x1: float, x2: float, x3: float, x4: float, x5: float, y0: float,
             y1: float, y2: float, y3: float, y4: float, y5: float
             ) -> tuple[float, float, float, float, float, float]:  # pragma: no cover
    """[x, y] = (Ω_x × ν_y − Ω_y × ν_x, Ω_x × Ω_y)."""
    return ((x4 * y2 - x5 * y1) - (y4 * x2 - y5 * x1),
            (x5 * y0 - x3 * y2) - (y5 * x0 - y3 * x2),
            (x3 * y1 - x4 * y0) - (y3 * x1 - y4 * x0),
            x4 * y5 - x5 * y4,
            x5 * y3 - x3 * y5,
            x3 * y4 - x4 * y3)


@jit(inline=True)
def stage_state(s: int, h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array,
                th: Array, rs: Array, bs: Array, xs: Array) -> None:  # pragma: no cover
    """State (rs, bs, xs) and Lie-algebra offset th of RKMK4 stage s (0..3).

    g_s = g · exp(c_s h k_{s−1}^θ), ξ_s = ξ + c_s h k_{s−1}^ξ with c = (0, ½, ½, 1).

    Parameters
    ----------
    s : int
        The stage.
    h : float
        Step, s.
    rot, pos, xi : arrays
        The state at the start of the step ((3, 3), (3,), (6,)).
    kt, kx : (4, 6) arrays
        The slopes of the earlier stages.
    th : (6,) array
        Written: the stage's θ.
    rs, bs, xs : arrays
        Written: the stage state.
    """
    if s == 0:
        for i in range(6):
            th[i] = 0.0
            xs[i] = xi[i]
        for i in range(3):
            bs[i] = pos[i]
            for j in range(3):
                rs[i, j] = rot[i, j]
        return
    c = 0.5 * h if s < 3 else h
    for i in range(6):
        th[i] = c * kt[s - 1, i]
        xs[i] = xi[i] + c * kx[s - 1, i]
    advance(rot, pos, th, rs, bs)


@jit(inline=True)
def stage_slope(s: int, th: Array, xs: Array, acc: Array, kt: Array, kx: Array,
                tmp: Array) -> None:  # pragma: no cover - compiled
    """k_s^ξ = acc and k_s^θ = ξ_s + ½[θ, ξ_s] + 1/12 [θ, [θ, ξ_s]] (dexp⁻¹ to the order
    RKMK4 needs; k_0^θ = ξ).

    Parameters
    ----------
    s : int
        The stage.
    th : (6,) array
        The stage's θ (:func:`stage_state`).
    xs : (6,) array
        The stage twist.
    acc : (6,) array
        ξ̇ at the stage state.
    kt, kx : (4, 6) arrays
        Written: row s.
    tmp : (12,) array
        Scratch.
    """
    for i in range(6):
        kx[s, i] = acc[i]
    if s == 0:
        for i in range(6):
            kt[0, i] = xs[i]
        return
    t0, t1, t2, t3, t4, t5 = th[0], th[1], th[2], th[3], th[4], th[5]
    b0, b1, b2, b3, b4, b5 = _bracket(t0, t1, t2, t3, t4, t5,
                                      xs[0], xs[1], xs[2], xs[3], xs[4], xs[5])
    c0, c1, c2, c3, c4, c5 = _bracket(t0, t1, t2, t3, t4, t5, b0, b1, b2, b3, b4, b5)
    kt[s, 0] = xs[0] + 0.5 * b0 + c0 / 12.0
    kt[s, 1] = xs[1] + 0.5 * b1 + c1 / 12.0
    kt[s, 2] = xs[2] + 0.5 * b2 + c2 / 12.0
    kt[s, 3] = xs[3] + 0.5 * b3 + c3 / 12.0
    kt[s, 4] = xs[4] + 0.5 * b4 + c4 / 12.0
    kt[s, 5] = xs[5] + 0.5 * b5 + c5 / 12.0


@jit(inline=True)
def finish(h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array, th: Array,
           rot_out: Array, pos_out: Array, xi_out: Array) -> int:  # pragma: no cover
    """The step's new state: g · exp(h/6 Σ b_s k_s^θ), ξ + h/6 Σ b_s k_s^ξ (b = 1, 2, 2, 1).

    Parameters
    ----------
    h : float
        Step, s.
    rot, pos, xi : arrays
        The state at the start of the step.
    kt, kx : (4, 6) arrays
        The four stages' slopes.
    th : (6,) array
        Scratch (left holding the step's θ).
    rot_out, pos_out, xi_out : arrays
        Written: the new state.

    Returns
    -------
    int
        :data:`OK`; divergence is judged by :func:`check`.
    """
    w = h / 6.0
    for i in range(6):
        th[i] = w * (kt[0, i] + 2.0 * kt[1, i] + 2.0 * kt[2, i] + kt[3, i])
        xi_out[i] = xi[i] + w * (kx[0, i] + 2.0 * kx[1, i] + 2.0 * kx[2, i] + kx[3, i])
    advance(rot, pos, th, rot_out, pos_out)
    return OK


@jit(inline=True)
def check(rot: Array, pos: Array, xi: Array, max_speed: float) -> int:  # pragma: no cover
    """Whether a state may be kept.

    Parameters
    ----------
    rot, pos, xi : arrays
        The state ((3, 3), (3,), (6,)).
    max_speed : float
        Bound on every |ξ_i|.

    Returns
    -------
    int
        :data:`OK` (0) if finite with every |ξ_i| ≤ max_speed, else :data:`NONFINITE` (1)
        or :data:`TOO_FAST` (2).
    """
    # the common case at the cost of one test: a sum of finite numbers within the bound
    # is finite (a NaN or inf anywhere makes it NaN or inf); else the full check below
    total = 0.0
    big = 0.0
    for i in range(3):
        total += pos[i] + (rot[i, 0] + rot[i, 1] + rot[i, 2])
    for i in range(6):
        total += xi[i]
        big = max(big, abs(xi[i]))
    if big <= max_speed and abs(total) < np.inf:
        return OK
    for i in range(3):
        if not np.isfinite(pos[i]):
            return NONFINITE
        for j in range(3):
            if not np.isfinite(rot[i, j]):
                return NONFINITE
    fast = False
    for i in range(6):
        if not np.isfinite(xi[i]):
            return NONFINITE
        if abs(xi[i]) > max_speed:
            fast = True
    return TOO_FAST if fast else OK


@jit(inline=True)
def stage_scratch() -> tuple[Array, Array, Array, Array, Array, Array,
                             Array]:  # pragma: no cover - compiled
    """Work arrays of one vehicle's RKMK4 step, as :func:`stage_state` and
    :func:`stage_slope` take them.

    Returns
    -------
    tuple of ndarray
        kt, kx (4, 6) the stage slopes; th (6,) the stage's θ; rs (3, 3), bs (3,),
        xs (6,) the stage state; tmp (12,) scratch of :func:`stage_slope`.
    """
    return (np.empty((4, 6)), np.empty((4, 6)), np.empty(6), np.empty((3, 3)), np.empty(3),
            np.empty(6), np.empty(12))


#: options of :func:`fly_block` (bits)
DIRECT, LAW, DEVIATION = 1, 2, 4


@jit(nrt=False)
def _thrust_wrench(q: int, u: Array, bmat: Array, lo: Array, hi: Array, gain: Array,
                   dead: Array, wb: Array) -> bool:  # pragma: no cover - compiled
    """The wrench of a thruster command ``u`` (n,) (u_ff plus feedback) into ``wb`` (6,):
    u clipped to the limits, the thrusters (gain and deadband row q) give
    f = clip(deadband(gain · u)) and w = B f (``u`` is left holding f).  Returns whether
    gain · u asks a thruster beyond a limit."""
    n = u.shape[0]
    beyond = False
    for j in range(n):
        x = min(max(u[j], lo[j]), hi[j])
        f = gain[q, j] * x
        if f > hi[j] + 1e-9 or f < lo[j] - 1e-9:
            beyond = True
        if abs(f) < dead[q, j]:
            f = 0.0
        u[j] = min(max(f, lo[j]), hi[j])
    for i in range(6):
        acc = 0.0
        for j in range(n):
            acc += bmat[i, j] * u[j]
        wb[i] = acc
    return beyond


@jit(nrt=False)
def _feedback(rs: Array, bs: Array, xs: Array, j: int, k: int, ref_r: Array, ref_b: Array,
              ref_x: Array, kp: Array, kd: Array, alloc: Array, e: Array, dr: Array,
              db: Array, u: Array) -> None:  # pragma: no cover - compiled
    """u += A (−K_p e − K_d (ξ − ξ_ref)), e = log(g_ref⁻¹ g), with reference row j and
    gains k (:class:`geoauv.mission.tracking.TrackingController`; e, dr, db scratch)."""
    for a in range(3):
        acc = 0.0
        for c in range(3):
            acc += ref_r[j, c, a] * (bs[c] - ref_b[j, c])
            t = 0.0
            for q in range(3):
                t += ref_r[j, q, a] * rs[q, c]
            dr[a, c] = t
        db[a] = acc
    _log_se3(dr, db, e)
    for a in range(6):
        acc = 0.0
        for c in range(6):
            acc -= kp[k, a, c] * e[c]
        for c in range(6):
            acc -= kd[k, a, c] * (xs[c] - ref_x[j, c])
        for m in range(u.shape[0]):
            u[m] += alloc[m, a] * acc


@jit(nrt=False)
def _step(h: float, p: Array, tx: Array, ty: Array, tn: Array, flags: Array, rot: Array,
          pos: Array, xi: Array, w6: Array, w33: Array, w3: Array, forces: Array, f0: int,
          f1: int, f2: int, fm: int, options: int, bmat: Array, lo: Array, hi: Array,
          gain: Array, dead: Array, q: int, ref_r: Array, ref_b: Array, ref_x: Array,
          j0: int, j1: int, j2: int, kp: Array, kd: Array, k0: int, k1: int, k2: int,
          alloc: Array, u: Array, max_speed: float) -> int:  # pragma: no cover - compiled
    """One RKMK4 step of one vehicle (in place), its control wrench evaluated at every
    stage as :func:`fly_block` describes (stage rows f, reference rows j and gain rows k
    of the step's start, middle and end).  Returns :func:`check`'s code, plus 256 when a
    command asked a thruster beyond a limit.  w6 (15, 6), w33 (3, 3, 3), w3 (3, 3), u (n,)
    are scratch."""
    kt = w6[0:4]
    kx = w6[4:8]
    th = w6[8]
    xs = w6[9]
    acc = w6[10]
    wb = w6[11]
    e = w6[12]
    x_new = w6[13]
    tmp = w6[14]
    rs = w33[0]
    dr = w33[1]
    r_new = w33[2]
    bs = w3[0]
    db = w3[1]
    b_new = w3[2]
    direct = (options & DIRECT) != 0
    law = (options & LAW) != 0
    beyond = False
    stage_state(0, h, rot, pos, xi, kt, kx, th, rs, bs, xs)
    for st in range(4):
        fr, jr, kr = (f0, j0, k0) if st == 0 else ((f1, j1, k1) if st < 3 else (f2, j2, k2))
        if direct:
            for i in range(6):
                wb[i] = forces[fr, fm, i]
        else:
            for i in range(u.shape[0]):
                u[i] = forces[fr, fm, i]
            if law:
                _feedback(rs, bs, xs, jr, kr, ref_r, ref_b, ref_x, kp, kd, alloc, e, dr, db,
                          u)
            if _thrust_wrench(q, u, bmat, lo, hi, gain, dead, wb):
                beyond = True
        _rhs_inline(p, tx, ty, tn, flags, rs, xs, tmp[:0], acc)
        _solve_into(p, wb, acc)
        stage_slope(st, th, xs, acc, kt, kx, tmp)
        if st < 3:
            stage_state(st + 1, h, rot, pos, xi, kt, kx, th, rs, bs, xs)
    finish(h, rot, pos, xi, kt, kx, th, r_new, b_new, x_new)
    ok = check(r_new, b_new, x_new, max_speed)
    if ok == OK:
        for i in range(3):
            pos[i] = b_new[i]
            for c in range(3):
                rot[i, c] = r_new[i, c]
        for i in range(6):
            xi[i] = x_new[i]
    return ok + (256 if beyond else 0)


@jit(parallel=True, group="flight")
def fly_block(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
              rot: Array, pos: Array, xi: Array, code: Array, bad_step: Array,
              grid: Array, s0: int, goff: Array, nsteps: int,
              forces: Array, frow: Array, fmem: Array, bmat: Array, lo: Array, hi: Array,
              gain: Array, dead: Array, gmem: Array,
              ref_r: Array, ref_b: Array, ref_x: Array, refi: Array, kp: Array, kd: Array,
              kidx: Array, alloc: Array, options: int, max_speed: float, rec_slot: Array,
              out_r: Array, out_b: Array, out_x: Array, dev: Array,
              sat: Array) -> None:  # pragma: no cover - compiled
    """Advance N vehicles (in place, in parallel) through ``nsteps`` RKMK4 steps: the one
    stepping loop of every fixed-step flight, open loop or with state feedback.

    Vehicle v takes the steps g = goff[v] + s0 + s (s < nsteps) of ``grid``.  Stage st of
    block step s reads row frow[s, c] (c = 0, 1, 2 for the step's start, middle and end)
    of ``forces`` in column fmem[v], and its control wrench is (bits of ``options``):

    * DIRECT: that row (6,), a wrench given in advance;
    * otherwise the thrusters' wrench (:func:`_thrust_wrench`) for u = that row (the
      feed-forward command, n,) plus, with LAW, A (−K_p e − K_d (ξ − ξ_ref))
      (e = log(g_ref⁻¹ g); reference row refi[g, c], gains kidx[g, c]); ``sat[v]`` is set
      when gain · u asks a thruster beyond a limit.

    With DEVIATION, ``dev[v]`` is raised to |b − b_ref| at every step's start (refi[g, 0]).
    A diverged vehicle stays frozen at its last good state (``code``, ``bad_step``).
    After step s the state is recorded into slot rec_slot[s] unless it is −1.

    Parameters
    ----------
    rows, pidx, tx, ty, tn, flags : arrays
        The packed models (:func:`pack_rows`) and each vehicle's row.
    rot, pos, xi : arrays
        The states (N, 3, 3), (N, 3), (N, 6); advanced in place.
    code, bad_step : (N,) int arrays
        0 while alive, else why (:func:`check`); the global step it happened.
    grid : array
        Step times, s.
    s0 : int
        The block's first step.
    goff : (N,) int array
        Per-vehicle offset of its steps (0 for a common grid).
    nsteps : int
        Steps in this block.
    forces, frow, fmem : arrays
        (R, M, n or 6) rows, (nsteps, 3) the row of each stage, (N,) each vehicle's column.
    bmat, lo, hi : arrays
        Thruster matrix (6, n) and limits (n,).
    gain, dead, gmem : arrays
        (Q, n) thruster gains and deadbands, (N,) each vehicle's row.
    ref_r, ref_b, ref_x, refi : arrays
        The reference table (m, 3, 3), (m, 3), (m, 6); its row at each global step's
        start, middle and end (steps, 3).
    kp, kd, kidx : arrays
        Gains (K, 6, 6) and the gain at each global step's start, middle, end (steps, 3).
    alloc : (n, 6) array
        The allocation A Π_W of the feedback wrench.
    options : int
        DIRECT | LAW | DEVIATION.
    max_speed : float
        Divergence bound of :func:`check`.
    rec_slot, out_r, out_b, out_x : arrays
        (nsteps,) record slots and the records (N, n_rec, …).
    dev, sat : (N,) arrays
        Outputs, see above.
    """
    n = xi.shape[0]
    track = (options & DEVIATION) != 0
    nu = forces.shape[2]
    empty = refi.shape[0] == 0
    for v in prange(n):
        p = rows[pidx[v]]
        w6 = np.empty((15, 6))
        w33 = np.empty((3, 3, 3))
        w3 = np.empty((3, 3))
        u = np.empty(nu)
        r_v = rot[v]
        b_v = pos[v]
        x_v = xi[v]
        fm = fmem[v]
        gq = gmem[v]
        beyond = False
        worst = dev[v]
        for s in range(nsteps):
            if code[v] == OK:
                g = goff[v] + s0 + s
                h = grid[g + 1] - grid[g]
                if empty:
                    j0 = j1 = j2 = k0 = k1 = k2 = 0
                else:
                    j0, j1, j2 = refi[g, 0], refi[g, 1], refi[g, 2]
                    k0, k1, k2 = kidx[g, 0], kidx[g, 1], kidx[g, 2]
                if track:
                    d0 = b_v[0] - ref_b[j0, 0]
                    d1 = b_v[1] - ref_b[j0, 1]
                    d2 = b_v[2] - ref_b[j0, 2]
                    worst = max(worst, np.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
                ok = _step(h, p, tx, ty, tn, flags, r_v, b_v, x_v, w6, w33, w3, forces,
                           frow[s, 0], frow[s, 1], frow[s, 2], fm, options, bmat, lo, hi,
                           gain, dead, gq, ref_r, ref_b, ref_x, j0, j1, j2, kp, kd, k0, k1,
                           k2, alloc, u, max_speed)
                if ok >= 256:
                    beyond = True
                    ok -= 256
                if ok != OK:
                    code[v] = ok
                    bad_step[v] = g
            k = rec_slot[s]
            if k >= 0:
                for i in range(3):
                    out_b[v, k, i] = b_v[i]
                    for c in range(3):
                        out_r[v, k, i, c] = r_v[i, c]
                for i in range(6):
                    out_x[v, k, i] = x_v[i]
        dev[v] = worst
        if beyond:
            sat[v] = True


# ------------------------------------------------- stage-wise batch (state feedback)
@jit()
def stages_state(s: int, h: float, rot: Array, pos: Array, xi: Array, kt: Array,
                 kx: Array, th: Array, rs: Array, bs: Array,
                 xs: Array) -> None:  # pragma: no cover - compiled
    """:func:`stage_state` for N vehicles.

    Parameters
    ----------
    s : int
        The stage.
    h : float
        Step, s.
    rot, pos, xi : arrays
        The states (N, 3, 3), (N, 3), (N, 6).
    kt, kx : (N, 4, 6) arrays
        The earlier stages' slopes.
    th : (N, 6) array
        Written: each stage θ.
    rs, bs, xs : arrays
        Written: the stage states.
    """
    for v in range(xi.shape[0]):
        stage_state(s, h, rot[v], pos[v], xi[v], kt[v], kx[v], th[v], rs[v], bs[v], xs[v])



@jit()
def stages_slope(s: int, rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array,
                 flags: Array,
                 th: Array, rs: Array, xs: Array, wrench: Array, kt: Array,
                 kx: Array) -> None:  # pragma: no cover - compiled
    """Dynamics and :func:`stage_slope` of stage s for N vehicles.

    Parameters
    ----------
    s : int
        The stage.
    rows : (M, ROW) array
        Packed models (:func:`pack_rows`).
    pidx : (n,) int array
        The row of each state.
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    th : (N, 6) array
        The stage θ.
    rs, xs : arrays
        The stage rotations (N, 3, 3) and twists (N, 6).
    wrench : (N, 6) array
        The control wrench at the stage.
    kt, kx : (N, 4, 6) arrays
        Written: row s.
    """
    for v in range(xs.shape[0]):
        tmp = np.empty(12)
        acc = np.empty(6)
        accel_into(rows[pidx[v]], tx, ty, tn, flags, rs[v], xs[v], wrench[v], tmp, acc)
        stage_slope(s, th[v], xs[v], acc, kt[v], kx[v], tmp)



@jit()
def stages_finish(h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array,
                  th: Array, code: Array, bad_step: Array, step: int,
                  max_speed: float) -> None:  # pragma: no cover - compiled
    """:func:`finish` and :func:`check` for N vehicles, in place; diverged ones freeze.

    Parameters
    ----------
    h : float
        Step, s.
    rot, pos, xi : arrays
        The states; advanced in place.
    kt, kx : (N, 4, 6) arrays
        The stages' slopes.
    th : (N, 6) array
        Scratch.
    code, bad_step : (N,) int arrays
        As in :func:`fly_block`; updated.
    step : int
        The global step.
    max_speed : float
        Divergence bound of :func:`check`.
    """
    for v in range(xi.shape[0]):
        if code[v] != OK:
            continue
        r_new = np.empty((3, 3))
        b_new = np.empty(3)
        x_new = np.empty(6)
        finish(h, rot[v], pos[v], xi[v], kt[v], kx[v], th[v], r_new, b_new, x_new)
        c = check(r_new, b_new, x_new, max_speed)
        if c != OK:
            code[v] = c
            bad_step[v] = step
        else:
            rot[v] = r_new
            pos[v] = b_new
            xi[v] = x_new



# ----------------------------------------------------------------- adaptive (solve_ivp)
@jit(group="adaptive")
def quat_rotation(y: Array, rot: Array) -> None:  # pragma: no cover - compiled
    """R(q) of the state y = (b, q, ξ), q normalised first (as rotation_from_quaternion).

    Parameters
    ----------
    y : (13,) array
        The state.
    rot : (3, 3) array
        Written: R(q).
    """
    n = np.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6])
    w, x, yy, z = y[3] / n, y[4] / n, y[5] / n, y[6] / n
    rot[0, 0] = 1.0 - 2.0 * (yy * yy + z * z)
    rot[0, 1] = 2.0 * (x * yy - w * z)
    rot[0, 2] = 2.0 * (x * z + w * yy)
    rot[1, 0] = 2.0 * (x * yy + w * z)
    rot[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[1, 2] = 2.0 * (yy * z - w * x)
    rot[2, 0] = 2.0 * (x * z - w * yy)
    rot[2, 1] = 2.0 * (yy * z + w * x)
    rot[2, 2] = 1.0 - 2.0 * (x * x + yy * yy)


@jit(group="adaptive")
def quat_rhs(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, y: Array,
             wrench: Array, out: Array) -> bool:  # pragma: no cover - compiled
    """ẏ for y = (b (3), q (4), ξ (6)): ḃ = R(q) ν, q̇ = ½ q ⊗ (0, Ω), ξ̇ = the model.

    q is normalised whenever it is read.

    Parameters
    ----------
    p : (ROW,) array
        One packed model (a row of :func:`pack_rows`).
    tx, ty : (6, L) arrays
        Speeds and values of the per-axis drag tables.
    tn : (6,) int array
        Length of each table.
    flags : (2,) int array
        (has_current, has_cg).
    y : (13,) array
        The state.
    wrench : (6,) array
        The control wrench.
    out : (13,) array
        Written: ẏ.

    Returns
    -------
    bool
        False when y or ẏ is not finite.
    """
    rot = np.empty((3, 3))
    quat_rotation(y, rot)
    n = np.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6])
    w, v0, v1, v2 = y[3] / n, y[4] / n, y[5] / n, y[6] / n
    om0, om1, om2 = y[10], y[11], y[12]
    for i in range(3):
        out[i] = rot[i, 0] * y[7] + rot[i, 1] * y[8] + rot[i, 2] * y[9]
    out[3] = 0.5 * -(v0 * om0 + v1 * om1 + v2 * om2)
    out[4] = 0.5 * (w * om0 + (v1 * om2 - v2 * om1))
    out[5] = 0.5 * (w * om1 + (v2 * om0 - v0 * om2))
    out[6] = 0.5 * (w * om2 + (v0 * om1 - v1 * om0))
    tmp = np.empty(6)
    acc = np.empty(6)
    accel_into(p, tx, ty, tn, flags, rot, y[7:13], wrench, tmp, acc)
    ok = True
    for i in range(6):
        out[7 + i] = acc[i]
    for i in range(13):
        if not (np.isfinite(out[i]) and np.isfinite(y[i])):
            ok = False
    return ok
