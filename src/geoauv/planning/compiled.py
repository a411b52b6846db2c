"""The planner's chain residuals and its Levenberg–Marquardt, compiled (Numba).

Every decoupling family the planner uses maps its free coefficients p = (a, b, z) to a
displacement twist through one matrix M (6, d) in coefficient order:

    ξ(p) = M_a a + (‖a‖/‖b‖) M_b b + M_z z,

a linear family (a span of fields, a ray, the free field of the input distribution)
being the case without b, a quadric cone {yᵀQy = 0} (signature split of Q, columns
scaled by 1/√|λ|) the case with it (:func:`segment_twist`).  The free family of a
drag-aware input set adds its decoupling condition as residuals,
Nᵀ(G∇_V V + D∘V∘|V|)/scale with G∇_V V = −ad_Vᵀ G V (seed Eqs. 2.41–2.42, 4.10; the
steady-motion wrench of :func:`geoauv.geometry.connection.steady_motion_wrench`, which
the tests pin this copy to).  Residuals are the SE(3) log of the chain's miss, the
constraints, then the path limits' hinge residuals; the Jacobian is exact for the
product of exponentials and for linear families, central differences for the quadric
map and the constraints, forward differences for the hinges.  The planner's search
solves about a thousand chains for a hard goal; in Python the per-call overhead, not
the arithmetic, was the cost.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..dynamics.stability import _margins
from ..geometry.kernels import _mm3, _mv3, chain_residual, chain_samples, exp_se3

__all__ = ["evaluate_chain", "motion_samples", "segment_twist", "solve_chain_compiled"]

Array = NDArray[np.float64]


@jit(group="planner")
def segment_twist(m: Array, npos: int, nneg: int, p: Array, out: Array
                  ) -> None:  # pragma: no cover - compiled
    """ξ(p) = M_a a + (‖a‖/‖b‖) M_b b + M_z z into ``out`` (6,) (module doc).

    Parameters
    ----------
    m : (6, d) the family's matrix in coefficient order.
    npos, nneg : how many coefficients are a and b (nneg = 0: a linear family).
    p : (d,) the coefficients.
    out : (6,) receives ξ.
    """
    d = p.size
    na = 0.0
    nb = 0.0
    for j in range(npos):
        na += p[j] * p[j]
    for j in range(npos, npos + nneg):
        nb += p[j] * p[j]
    na = np.sqrt(na)
    nb = np.sqrt(nb)
    f = na / nb if nb > 1e-300 else 0.0
    for a in range(6):
        acc = 0.0
        for j in range(d):
            w = p[j]
            if npos <= j < npos + nneg:
                w = f * p[j]
            acc += m[a, j] * w
        out[a] = acc


@jit()
def _twists(mats: Array, dims: NDArray[np.int64], npos: NDArray[np.int64],
            nneg: NDArray[np.int64], splits: NDArray[np.int64], p: Array, out: Array
            ) -> None:  # pragma: no cover - compiled
    """ξ_i of every segment into ``out`` (k, 6)."""
    for i in range(mats.shape[0]):
        segment_twist(mats[i, :, :dims[i]], npos[i], nneg[i],
                      p[splits[i]:splits[i] + dims[i]], out[i])


@jit()
def _condition(v: Array, nt: Array, g: Array, drag: Array, scale: float, out: Array
               ) -> None:  # pragma: no cover - compiled
    """Nᵀ(−ad_vᵀ G v + D∘v∘|v|)/scale into ``out`` (nc,)."""
    mu = np.empty(6)
    for a in range(6):
        acc = g[a, 0] * v[0]
        for q in range(1, 6):
            acc += g[a, q] * v[q]
        mu[a] = acc
    nu0, nu1, nu2 = v[0], v[1], v[2]
    om0, om1, om2 = v[3], v[4], v[5]
    p0, p1, p2 = mu[0], mu[1], mu[2]
    q0, q1, q2 = mu[3], mu[4], mu[5]
    sig = np.empty(6)
    # ad_vᵀ μ = (P × Ω, P × ν + Π × Ω)
    sig[0] = -(p1 * om2 - p2 * om1)
    sig[1] = -(p2 * om0 - p0 * om2)
    sig[2] = -(p0 * om1 - p1 * om0)
    sig[3] = -((p1 * nu2 - p2 * nu1) + (q1 * om2 - q2 * om1))
    sig[4] = -((p2 * nu0 - p0 * nu2) + (q2 * om0 - q0 * om2))
    sig[5] = -((p0 * nu1 - p1 * nu0) + (q0 * om1 - q1 * om0))
    for a in range(6):
        sig[a] += drag[a] * v[a] * abs(v[a])
    for r in range(nt.shape[0]):
        acc = 0.0
        for a in range(6):
            acc += nt[r, a] * sig[a]
        out[r] = acc / scale


@jit()
def _hinge_rows(rots: Array, poss: Array, margin_on: bool, min_margin: float,
                ref_margin: float, c: Array, net: float, ginv: Array, depth_on: bool,
                min_depth: float, out: Array) -> None:  # pragma: no cover - compiled
    """Hinge residuals of sampled poses (s, 3, 3) / (s, 3) into ``out`` (r,):
    max(0, μ_min − μ)/μ_ref at every sample, then max(0, z_min − z) m (PathLimits)."""
    ns = rots.shape[0]
    col = 0
    if margin_on:
        down = np.empty((ns, 3))
        for q in range(ns):
            down[q, 0] = rots[q, 2, 0]
            down[q, 1] = rots[q, 2, 1]
            down[q, 2] = rots[q, 2, 2]
        mu = np.empty(ns)
        _margins(down, c, net, ginv, mu)
        for q in range(ns):
            out[col] = max(0.0, min_margin - mu[q]) / ref_margin
            col += 1
    if depth_on:
        for q in range(ns):
            out[col] = max(0.0, min_depth - poss[q, 2])
            col += 1


@jit()
def _perturbed_samples(rots: Array, poss: Array, pre_r: Array, pre_b: Array, i: int,
                       xi: Array, fractions: Array, out_r: Array, out_b: Array
                       ) -> None:  # pragma: no cover - compiled
    """The sampled poses of the chain with segment i's twist replaced by ``xi``: the
    samples before segment i are unchanged, segment i's are C_i exp(f ξ), and every
    later one moves by the same left factor T = C_i exp(ξ) (C_i exp(ξ_i))⁻¹, where
    C_i = ``pre`` [i] is the pose at the start of segment i and C_{i+1} = ``pre`` [i+1]
    the base chain's pose at its end."""
    m = fractions.size
    ns = rots.shape[0]
    out_r[:] = rots
    out_b[:] = poss
    dr = np.empty((3, 3))
    db = np.empty(3)
    x = np.empty(6)
    t3 = np.empty(3)
    for j in range(m):
        for a in range(6):
            x[a] = xi[a] * fractions[j]
        exp_se3(x, dr, db)
        _mm3(pre_r[i], dr, out_r[i * m + j])
        _mv3(pre_r[i], db[0], db[1], db[2], t3)
        for a in range(3):
            out_b[i * m + j, a] = t3[a] + pre_b[i, a]
    if (i + 1) * m >= ns:
        return
    exp_se3(xi, dr, db)
    end_r = np.empty((3, 3))                    # the new C_{i+1}
    _mm3(pre_r[i], dr, end_r)
    _mv3(pre_r[i], db[0], db[1], db[2], t3)
    e0, e1, e2 = t3[0] + pre_b[i, 0], t3[1] + pre_b[i, 1], t3[2] + pre_b[i, 2]
    tr = np.empty((3, 3))                       # T = C'_{i+1} C_{i+1}⁻¹
    prt = np.empty((3, 3))
    for a in range(3):
        for c in range(3):
            prt[a, c] = pre_r[i + 1, c, a]
    _mm3(end_r, prt, tr)
    nb = pre_b[i + 1]
    _mv3(tr, nb[0], nb[1], nb[2], t3)
    tb0, tb1, tb2 = e0 - t3[0], e1 - t3[1], e2 - t3[2]
    for q in range((i + 1) * m, ns):
        _mm3(tr, rots[q], out_r[q])
        _mv3(tr, poss[q, 0], poss[q, 1], poss[q, 2], t3)
        out_b[q, 0] = t3[0] + tb0
        out_b[q, 1] = t3[1] + tb1
        out_b[q, 2] = t3[2] + tb2


@jit()
def evaluate_chain(mats: Array, dims: NDArray[np.int64], npos: NDArray[np.int64],
                   nneg: NDArray[np.int64], con: NDArray[np.bool_], nt: Array, g: Array,
                   drag: Array, scale: float, p: Array, r0: Array, b0: Array, rg: Array,
                   bg: Array, fractions: Array, margin_on: bool, min_margin: float,
                   ref_margin: float, c: Array, net: float, ginv: Array, depth_on: bool,
                   min_depth: float, want: bool, res: Array, jac: Array
                   ) -> None:  # pragma: no cover - compiled
    """All residuals of a chain at ``p`` and, with ``want``, their Jacobian (module doc).

    Parameters
    ----------
    mats, dims, npos, nneg : the families (k, 6, d_max), (k,), (k,), (k,): segment i's
        matrix is ``mats[i, :, :dims[i]]`` (:func:`segment_twist`).
    con : (k,) whether segment i carries the decoupling condition.
    nt, g, drag, scale : the condition's annihilator (nc, 6), metric, quadratic drag
        and scale.
    p : (n,) coefficients.
    r0, b0 : the start pose.
    rg, bg : the goal pose.
    fractions : (m,) motion parameters per segment at which the path limits are sampled.
    margin_on, min_margin, ref_margin : the stability limit (1/s²) and its scale.
    c, net, ginv : B r_B − W r_G (N·m), W − B (N) and G⁻¹ of the model.
    depth_on, min_depth : the depth limit (m).
    want : also the Jacobian.
    res : (6 + nc·Σcon + hinges,) receives the residuals.
    jac : (len(res), n) receives the Jacobian when ``want``.
    """
    k = mats.shape[0]
    n = p.size
    splits = np.zeros(k + 1, dtype=np.int64)
    for i in range(k):
        splits[i + 1] = splits[i] + dims[i]
    xis = np.empty((k, 6))
    _twists(mats, dims, npos, nneg, splits, p, xis)
    blocks = np.empty((k, 6, 6))
    r6 = np.empty(6)
    chain_residual(xis, r0, b0, rg, bg, want, r6, blocks)
    res[:6] = r6
    nc = nt.shape[0]
    row = 6
    for i in range(k):
        if con[i]:
            _condition(xis[i], nt, g, drag, scale, res[row:row + nc])
            row += nc
    nh = res.size - row
    m = fractions.size
    rots = np.empty((1, k * m, 3, 3))
    poss = np.empty((1, k * m, 3))
    if nh > 0:
        chain_samples(r0, b0, xis.reshape((1, k, 6)), fractions, rots, poss)
        _hinge_rows(rots[0], poss[0], margin_on, min_margin, ref_margin, c, net, ginv,
                    depth_on, min_depth, res[row:])
    if not want:
        return
    jac[:, :] = 0.0
    xp = np.empty(6)
    xm = np.empty(6)
    cp = np.empty(nc)
    cm = np.empty(nc)
    crow = 6
    for i in range(k):
        a0, d = splits[i], dims[i]
        seg = p[a0:a0 + d]
        mat = mats[i, :, :d]
        norm = 0.0
        for j in range(d):
            norm += seg[j] * seg[j]
        hs = 1e-7 * max(1.0, np.sqrt(norm))
        tmp = seg.copy()
        jseg = np.empty((6, d))
        if nneg[i] == 0:
            jseg[:, :] = mat
        else:                           # the quadric map: central differences
            for j in range(d):
                tmp[j] = seg[j] + hs
                segment_twist(mat, npos[i], nneg[i], tmp, xp)
                tmp[j] = seg[j] - hs
                segment_twist(mat, npos[i], nneg[i], tmp, xm)
                tmp[j] = seg[j]
                for a in range(6):
                    jseg[a, j] = (xp[a] - xm[a]) / (2.0 * hs)
        for a in range(6):
            for j in range(d):
                acc = 0.0
                for q in range(6):
                    acc += blocks[i, a, q] * jseg[q, j]
                jac[a, a0 + j] = acc
        if con[i]:                      # the decoupling condition: central differences
            for j in range(d):
                tmp[j] = seg[j] + hs
                segment_twist(mat, npos[i], nneg[i], tmp, xp)
                _condition(xp, nt, g, drag, scale, cp)
                tmp[j] = seg[j] - hs
                segment_twist(mat, npos[i], nneg[i], tmp, xm)
                _condition(xm, nt, g, drag, scale, cm)
                tmp[j] = seg[j]
                for q in range(nc):
                    jac[crow + q, a0 + j] = (cp[q] - cm[q]) / (2.0 * hs)
            crow += nc
    if nh == 0:
        return
    active = False
    for s in range(row, res.size):
        if res[s] > 0.0:
            active = True
    if not active:
        return
    # forward differences of the hinge residuals, one coefficient at a time; a
    # coefficient moves only its own segment's samples and, rigidly, the later ones
    norm = 0.0
    for j in range(n):
        norm += p[j] * p[j]
    h = 1e-7 * max(1.0, np.sqrt(norm))
    pre_r = np.empty((k + 1, 3, 3))
    pre_b = np.empty((k + 1, 3))
    pre_r[0] = r0
    pre_b[0] = b0
    dr = np.empty((3, 3))
    db = np.empty(3)
    t3 = np.empty(3)
    for i in range(k):
        exp_se3(xis[i], dr, db)
        _mv3(pre_r[i], db[0], db[1], db[2], t3)
        for a in range(3):
            pre_b[i + 1, a] = t3[a] + pre_b[i, a]
        _mm3(pre_r[i], dr, pre_r[i + 1])
    out_r = np.empty((k * m, 3, 3))
    out_b = np.empty((k * m, 3))
    hinge = np.empty(nh)
    for i in range(k):
        a0, d = splits[i], dims[i]
        tmp = p[a0:a0 + d].copy()
        for j in range(d):
            tmp[j] += h
            segment_twist(mats[i, :, :d], npos[i], nneg[i], tmp, xp)
            tmp[j] = p[a0 + j]
            _perturbed_samples(rots[0], poss[0], pre_r, pre_b, i, xp, fractions, out_r,
                               out_b)
            _hinge_rows(out_r, out_b, margin_on, min_margin, ref_margin, c, net, ginv,
                        depth_on, min_depth, hinge)
            for s in range(nh):
                jac[row + s, a0 + j] = (hinge[s] - res[row + s]) / h


@jit(group="planner")
def solve_chain_compiled(mats: Array, dims: NDArray[np.int64], npos: NDArray[np.int64],
                         nneg: NDArray[np.int64], con: NDArray[np.bool_], nt: Array,
                         g: Array, drag: Array, scale: float, lower: Array, p0: Array,
                         r0: Array, b0: Array, rg: Array, bg: Array, fractions: Array,
                         margin_on: bool, min_margin: float, ref_margin: float, c: Array,
                         net: float, ginv: Array, depth_on: bool, min_depth: float,
                         n_res: int, tol: float, max_iter: int, p_out: Array,
                         r_out: Array, jac_out: Array) -> float:  # pragma: no cover - compiled
    """Levenberg–Marquardt on the chain's residuals from ``p0`` (planner.solve_chain).

    Parameters
    ----------
    mats, dims, npos, nneg, con, nt, g, drag, scale : the families (:func:`evaluate_chain`).
    lower : (n,) lower bounds of the coefficients (−inf for none), kept by projection.
    p0 : (n,) the start.
    r0, b0 : the chain's start pose.
    rg, bg : the goal pose.
    fractions, margin_on, min_margin, ref_margin, c, net, ginv, depth_on, min_depth :
        the path limits (:func:`evaluate_chain`).
    n_res : the number of residuals.
    tol : residual norm at which the chain is solved.
    max_iter : at most this many steps (0: only evaluate at ``p0`` projected).
    p_out : (n,) receives the solution.
    r_out, jac_out : (n_res,) and (n_res, n) receive the residuals and their Jacobian
        there (one kernel serves solving and evaluating, so it is compiled once).

    Returns
    -------
    float
        ‖r‖ over all residuals at the solution.
    """
    n = p0.size
    nr = n_res
    # with and without the Jacobian, as values known only at run time: a literal True
    # or False would compile evaluate_chain once for each
    with_jac = nr >= 0
    without = nr < 0
    p = np.empty(n)
    for j in range(n):
        p[j] = max(p0[j], lower[j])
    r = np.empty(nr)
    jac = np.empty((nr, n))
    evaluate_chain(mats, dims, npos, nneg, con, nt, g, drag, scale, p, r0, b0, rg, bg,
                   fractions, margin_on, min_margin, ref_margin, c, net, ginv, depth_on,
                   min_depth, with_jac, r, jac)
    cost = 0.0
    for s in range(nr):
        cost += r[s] * r[s]
    colmax = 0.0
    for j in range(n):
        acc = 0.0
        for s in range(nr):
            acc += jac[s, j] * jac[s, j]
        colmax = max(colmax, acc)
    mu = 1e-3 * max(1.0, colmax)
    history = np.empty(max_iter + 1)
    history[0] = cost
    nh = 1
    r_t = np.empty(nr)
    dummy = np.empty((nr, n))
    trial = np.empty(n)
    eye = np.eye(n)
    for it in range(max_iter):
        if np.sqrt(cost) < tol:
            break
        # give up on a stalled start: a solvable chain converges quadratically
        if it >= 8 and cost > 1e-6 and cost > 0.5 * history[nh - 6]:
            break
        if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(r))):
            break
        jtj = jac.T @ jac
        grad = jac.T @ r
        improved = False
        for _ in range(8):
            try:
                step = -np.linalg.solve(jtj + mu * eye, grad)
            except Exception:  # singular to machine precision: damp harder
                mu *= 8.0
                continue
            if not np.all(np.isfinite(step)):
                mu *= 8.0
                continue
            for j in range(n):
                trial[j] = max(p[j] + step[j], lower[j])
            evaluate_chain(mats, dims, npos, nneg, con, nt, g, drag, scale, trial, r0, b0,
                           rg, bg, fractions, margin_on, min_margin, ref_margin, c, net,
                           ginv, depth_on, min_depth, without, r_t, dummy)
            c_t = 0.0
            for s in range(nr):
                c_t += r_t[s] * r_t[s]
            if np.isfinite(c_t) and c_t < cost:
                p[:] = trial
                cost = c_t
                evaluate_chain(mats, dims, npos, nneg, con, nt, g, drag, scale, p, r0, b0,
                               rg, bg, fractions, margin_on, min_margin, ref_margin, c,
                               net, ginv, depth_on, min_depth, with_jac, r, jac)
                mu = max(mu / 5.0, 1e-15)
                improved = True
                break
            mu *= 8.0
        history[nh] = cost
        nh += 1
        if not improved:
            break
    p_out[:] = p
    r_out[:] = r
    jac_out[:, :] = jac
    return np.sqrt(cost)


@jit(group="planner")
def motion_samples(r0: Array, b0: Array, field: Array, s: Array, out_r: Array,
                   out_b: Array) -> None:  # pragma: no cover - compiled
    """g0 · exp(s_j V): the kinematic motion of a field V (planning.motion.motion_pose).

    Parameters
    ----------
    r0, b0 : the start pose g0.
    field : (6,) body twist V.
    s : (n,) motion parameters.
    out_r, out_b : (n, 3, 3) and (n, 3), receive the poses.
    """
    dr = np.empty((3, 3))
    db = np.empty(3)
    x = np.empty(6)
    for j in range(s.size):
        for a in range(6):
            x[a] = field[a] * s[j]
        exp_se3(x, dr, db)
        _mm3(r0, dr, out_r[j])
        _mv3(r0, db[0], db[1], db[2], out_b[j])
        for a in range(3):
            out_b[j, a] += b0[a]
