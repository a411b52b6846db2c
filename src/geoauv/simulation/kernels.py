"""Compiled stepping core: the RKMK4 scheme on SE(3) × R⁶ and the adaptive path's RHS.

The scheme (Runge–Kutta–Munthe-Kaas of order 4, see :mod:`.integrators`) is written
once, as four stages of one vehicle:

* :func:`stage_state` — the state at which stage s evaluates the dynamics:
  g_s = g · exp(c_s h k_{s−1}^θ), ξ_s = ξ + c_s h k_{s−1}^ξ (c = 0, ½, ½, 1);
* :func:`stage_slope` — k_s^ξ = ξ̇(g_s, ξ_s), k_s^θ = dexp⁻¹_{−θ_s}(ξ_s);
* :func:`finish` — g · exp(h/6 Σ b_s k_s^θ), ξ + h/6 Σ b_s k_s^ξ (b = 1, 2, 2, 1).

:func:`run_block` strings them together for N vehicles over many steps (parallel over
vehicles, the wrench of every stage given in advance), which is what an open-loop run
is.  A run with state feedback (a Python callable between stages) calls the same
stage functions through the batch wrappers :func:`stages_state`, :func:`stages_slope`
and :func:`stages_finish`.  The dynamics are :func:`geoauv.dynamics.compiled.accel_into`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics._jit import jit, prange
from ..dynamics.compiled import accel_into
from ..geometry.so3 import _LIM_A, _LIM_B, _LIM_C, _SER_A, _SER_B, _SER_C

Array = NDArray[np.float64]

_SA = np.array(_SER_A)
_SB = np.array(_SER_B)
_SC = np.array(_SER_C)

#: divergence codes
OK, NONFINITE, TOO_FAST = 0, 1, 2


@jit()
def _horner(t: float, c: Array) -> float:  # pragma: no cover - compiled
    out = c[c.shape[0] - 1]
    for k in range(c.shape[0] - 2, -1, -1):
        out = out * t + c[k]
    return out  # type: ignore[no-any-return]


@jit()
def _coeffs(theta: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³ as in geoauv.geometry.so3 (series below
    the same limits)."""
    if theta < _LIM_A:
        a = _horner(theta * theta, _SA)
    else:
        a = np.sin(theta) / theta
    if theta < _LIM_B:
        b = _horner(theta * theta, _SB)
    else:
        h = np.sin(0.5 * theta) / theta
        b = 2.0 * h * h
    if theta < _LIM_C:
        c = _horner(theta * theta, _SC)
    else:
        c = (theta - np.sin(theta)) / theta**3
    return a, b, c


@jit()
def advance(rot: Array, pos: Array, th: Array, rot_out: Array,
            pos_out: Array) -> None:  # pragma: no cover - compiled
    """g · exp(θ) for g = (R, b): R exp_so3(Ω_θ), b + R J_l(Ω_θ) ν_θ (seed §2.2)."""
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


@jit()
def _bracket(x: Array, y: Array, out: Array) -> None:  # pragma: no cover - compiled
    """[x, y] = (Ω_x × ν_y − Ω_y × ν_x, Ω_x × Ω_y)."""
    out[0] = (x[4] * y[2] - x[5] * y[1]) - (y[4] * x[2] - y[5] * x[1])
    out[1] = (x[5] * y[0] - x[3] * y[2]) - (y[5] * x[0] - y[3] * x[2])
    out[2] = (x[3] * y[1] - x[4] * y[0]) - (y[3] * x[1] - y[4] * x[0])
    out[3] = x[4] * y[5] - x[5] * y[4]
    out[4] = x[5] * y[3] - x[3] * y[5]
    out[5] = x[3] * y[4] - x[4] * y[3]




@jit()
def stage_state(s: int, h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array,
                th: Array, rs: Array, bs: Array, xs: Array) -> None:  # pragma: no cover
    """State (rs, bs, xs) and Lie-algebra offset th of RKMK4 stage s (0..3)."""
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


@jit()
def stage_slope(s: int, th: Array, xs: Array, acc: Array, kt: Array, kx: Array,
                tmp: Array) -> None:  # pragma: no cover - compiled
    """k_s^ξ = acc and k_s^θ = ξ_s + ½[θ, ξ_s] + 1/12 [θ, [θ, ξ_s]] (dexp⁻¹ to the
    order RKMK4 needs; k_0^θ = ξ)."""
    for i in range(6):
        kx[s, i] = acc[i]
    if s == 0:
        for i in range(6):
            kt[0, i] = xs[i]
        return
    _bracket(th, xs, tmp[0:6])
    _bracket(th, tmp[0:6], tmp[6:12])
    for i in range(6):
        kt[s, i] = xs[i] + 0.5 * tmp[i] + tmp[6 + i] / 12.0


@jit()
def finish(h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array, th: Array,
           rot_out: Array, pos_out: Array, xi_out: Array) -> int:  # pragma: no cover
    """The step's new state; returns a divergence code (0 ok, 1 non-finite)."""
    w = h / 6.0
    for i in range(6):
        th[i] = w * (kt[0, i] + 2.0 * kt[1, i] + 2.0 * kt[2, i] + kt[3, i])
        xi_out[i] = xi[i] + w * (kx[0, i] + 2.0 * kx[1, i] + 2.0 * kx[2, i] + kx[3, i])
    advance(rot, pos, th, rot_out, pos_out)
    return OK


@jit()
def check(rot: Array, pos: Array, xi: Array, max_speed: float) -> int:  # pragma: no cover
    """0 if the state is finite with every |ξ_i| ≤ max_speed, else 1 (NaN/inf) or 2."""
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


@jit(parallel=True)
def run_block(rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array, flags: Array,
              rot: Array,
              pos: Array, xi: Array, code: Array, bad_step: Array, grid: Array, s0: int,
              wrench: Array, widx: Array, max_speed: float, rec_slot: Array, out_r: Array,
              out_b: Array, out_x: Array) -> None:  # pragma: no cover - compiled
    """Advance N vehicles over the steps s0 … s0 + S − 1 of ``grid`` (in place).

    rows packed models, vehicle v uses row pidx[v]; rot (N, 3, 3), pos (N, 3), xi (N, 6)
    the state; wrench (S, 3, M, 6) the control at the step's start, middle and end (left
    limit), vehicle v uses column widx[v]; code (N,) 0 while alive, else why it diverged, at global step bad_step (N,):
    a diverged vehicle stays frozen at its last good state.  After step s the state is
    written to record rec_slot[s] of out_r (N, n, 3, 3), out_b, out_x unless it is −1.
    """
    n = xi.shape[0]
    nsteps = wrench.shape[0]
    for v in prange(n):
        p = rows[pidx[v]]
        wv = widx[v]
        kt = np.empty((4, 6))
        kx = np.empty((4, 6))
        th = np.empty(6)
        rs = np.empty((3, 3))
        bs = np.empty(3)
        xs = np.empty(6)
        acc = np.empty(6)
        tmp = np.empty(12)
        r_new = np.empty((3, 3))
        b_new = np.empty(3)
        x_new = np.empty(6)
        r_v = rot[v]
        b_v = pos[v]
        x_v = xi[v]
        for s in range(nsteps):
            if code[v] == OK:
                g = s0 + s
                h = grid[g + 1] - grid[g]
                for st in range(4):
                    stage_state(st, h, r_v, b_v, x_v, kt, kx, th, rs, bs, xs)
                    w_idx = 0 if st == 0 else (1 if st < 3 else 2)
                    accel_into(p, tx, ty, tn, flags, rs, xs, wrench[s, w_idx, wv], tmp, acc)
                    stage_slope(st, th, xs, acc, kt, kx, tmp)
                finish(h, r_v, b_v, x_v, kt, kx, th, r_new, b_new, x_new)
                c = check(r_new, b_new, x_new, max_speed)
                if c != OK:
                    code[v] = c
                    bad_step[v] = g
                else:
                    r_v[:, :] = r_new
                    b_v[:] = b_new
                    x_v[:] = x_new
            k = rec_slot[s]
            if k >= 0:
                out_r[v, k] = r_v
                out_b[v, k] = b_v
                out_x[v, k] = x_v


# ------------------------------------------------- stage-wise batch (state feedback)
@jit(parallel=True)
def stages_state(s: int, h: float, rot: Array, pos: Array, xi: Array, kt: Array,
                 kx: Array, th: Array, rs: Array, bs: Array,
                 xs: Array) -> None:  # pragma: no cover - compiled
    """:func:`stage_state` for N vehicles (kt, kx (N, 4, 6); th, xs (N, 6); …)."""
    for v in prange(xi.shape[0]):
        stage_state(s, h, rot[v], pos[v], xi[v], kt[v], kx[v], th[v], rs[v], bs[v], xs[v])


@jit(parallel=True)
def stages_slope(s: int, rows: Array, pidx: Array, tx: Array, ty: Array, tn: Array,
                 flags: Array,
                 th: Array, rs: Array, xs: Array, wrench: Array, kt: Array,
                 kx: Array) -> None:  # pragma: no cover - compiled
    """Dynamics and :func:`stage_slope` of stage s for N vehicles (wrench (N, 6))."""
    for v in prange(xs.shape[0]):
        tmp = np.empty(12)
        acc = np.empty(6)
        accel_into(rows[pidx[v]], tx, ty, tn, flags, rs[v], xs[v], wrench[v], tmp, acc)
        stage_slope(s, th[v], xs[v], acc, kt[v], kx[v], tmp)


@jit(parallel=True)
def stages_finish(h: float, rot: Array, pos: Array, xi: Array, kt: Array, kx: Array,
                  th: Array, code: Array, bad_step: Array, step: int,
                  max_speed: float) -> None:  # pragma: no cover - compiled
    """:func:`finish` and :func:`check` for N vehicles, in place; diverged ones freeze."""
    for v in prange(xi.shape[0]):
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
@jit()
def quat_rotation(y: Array, rot: Array) -> None:  # pragma: no cover - compiled
    """R(q) of the state y = (b, q, ξ), q normalised first (as rotation_from_quaternion)."""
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


@jit()
def quat_rhs(p: Array, tx: Array, ty: Array, tn: Array, flags: Array, y: Array,
             wrench: Array, out: Array) -> bool:  # pragma: no cover - compiled
    """ẏ for y = (b (3), q (4), ξ (6)): ḃ = R(q) ν, q̇ = ½ q ⊗ (0, Ω), ξ̇ = the model.

    q is normalised whenever it is read.  Returns False when y or ẏ is not finite."""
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
