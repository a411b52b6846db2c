"""The planner's Levenberg–Marquardt for chains of linear families, compiled (Numba).

Most decoupling components are linear: a segment's displacement twist is
ξ_i = B_i p_i with a constant basis B_i (6, d_i) (a span of input fields, a ray, the
free field of a drag-aware input set without its constraint).  For such chains
:func:`geoauv.planning.planner.solve_chain` runs this kernel instead of its Python loop:
the same residuals (the SE(3) log of the chain's miss, then the path limits' hinge
residuals), the same exact Jacobian of the product of exponentials, the same forward
differences for the hinge residuals, the same damping rule, projection onto the lower
bounds and stall test — one algorithm written twice, the Python copy being the
reference for the non-linear families and the tests pinning the two together
(``tests/test_planning.py``).  The planner's search solves about a thousand chains for
a hard goal; the Python loop's cost was its per-call overhead, not arithmetic.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..dynamics.stability import _margins
from ..geometry.kernels import chain_residual, chain_samples, exp_se3

__all__ = ["solve_linear_chain"]

Array = NDArray[np.float64]


@jit()
def _twists(bases: Array, dims: NDArray[np.int64], splits: NDArray[np.int64], p: Array,
            out: Array) -> None:  # pragma: no cover - compiled
    """ξ_i = B_i p_i for every segment into ``out`` (k, 6)."""
    for i in range(bases.shape[0]):
        for a in range(6):
            acc = 0.0
            for j in range(dims[i]):
                acc += bases[i, a, j] * p[splits[i] + j]
            out[i, a] = acc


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
    for j in range(m):
        for a in range(6):
            x[a] = xi[a] * fractions[j]
        exp_se3(x, dr, db)
        out_r[i * m + j] = pre_r[i] @ dr
        out_b[i * m + j] = pre_r[i] @ db + pre_b[i]
    if (i + 1) * m >= ns:
        return
    exp_se3(xi, dr, db)
    end_r = pre_r[i] @ dr                       # the new C_{i+1}
    end_b = pre_r[i] @ db + pre_b[i]
    tr = end_r @ pre_r[i + 1].T                 # T = C'_{i+1} C_{i+1}⁻¹
    tb = end_b - tr @ pre_b[i + 1]
    for q in range((i + 1) * m, ns):
        out_r[q] = tr @ rots[q]
        out_b[q] = tr @ poss[q] + tb


@jit()
def _evaluate(bases: Array, dims: NDArray[np.int64], splits: NDArray[np.int64], p: Array,
              r0: Array, b0: Array, rg: Array, bg: Array, fractions: Array,
              margin_on: bool, min_margin: float, ref_margin: float, c: Array, net: float,
              ginv: Array, depth_on: bool, min_depth: float, want: bool, res: Array,
              jac: Array) -> None:  # pragma: no cover - compiled
    """Residuals (6 + r,) into ``res`` and, with ``want``, their Jacobian into ``jac``
    (planner.residual_and_jacobian for linear families)."""
    k = bases.shape[0]
    n = p.size
    xis = np.empty((k, 6))
    _twists(bases, dims, splits, p, xis)
    blocks = np.empty((k, 6, 6))
    r6 = np.empty(6)
    chain_residual(xis, r0, b0, rg, bg, want, r6, blocks)
    res[:6] = r6
    nr = res.size - 6
    m = fractions.size
    rots = np.empty((1, k * m, 3, 3))
    poss = np.empty((1, k * m, 3))
    if nr > 0:
        chain_samples(r0, b0, xis.reshape((1, k, 6)), fractions, rots, poss)
        _hinge_rows(rots[0], poss[0], margin_on, min_margin, ref_margin, c, net, ginv,
                    depth_on, min_depth, res[6:])
    if not want:
        return
    jac[:, :] = 0.0
    for i in range(k):
        for j in range(dims[i]):
            col = splits[i] + j
            for a in range(6):
                acc = 0.0
                for q in range(6):
                    acc += blocks[i, a, q] * bases[i, q, j]
                jac[a, col] = acc
    if nr == 0:
        return
    active = False
    for s in range(nr):
        if res[6 + s] > 0.0:
            active = True
    if not active:
        return
    # forward differences of the hinge residuals, one coefficient at a time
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
    for i in range(k):
        exp_se3(xis[i], dr, db)
        pre_b[i + 1] = pre_r[i] @ db + pre_b[i]
        pre_r[i + 1] = pre_r[i] @ dr
    out_r = np.empty((k * m, 3, 3))
    out_b = np.empty((k * m, 3))
    row = np.empty(nr)
    x = np.empty(6)
    for i in range(k):
        for j in range(dims[i]):
            for a in range(6):
                x[a] = xis[i, a] + h * bases[i, a, j]
            _perturbed_samples(rots[0], poss[0], pre_r, pre_b, i, x, fractions, out_r,
                               out_b)
            _hinge_rows(out_r, out_b, margin_on, min_margin, ref_margin, c, net, ginv,
                        depth_on, min_depth, row)
            col = splits[i] + j
            for s in range(nr):
                jac[6 + s, col] = (row[s] - res[6 + s]) / h


@jit()
def solve_linear_chain(bases: Array, dims: NDArray[np.int64], lower: Array, p0: Array,
                       r0: Array, b0: Array, rg: Array, bg: Array, fractions: Array,
                       margin_on: bool, min_margin: float, ref_margin: float, c: Array,
                       net: float, ginv: Array, depth_on: bool, min_depth: float,
                       tol: float, max_iter: int, p_out: Array) -> float:  # pragma: no cover
    """Levenberg–Marquardt from ``p0``: planner.solve_chain's algorithm, compiled.

    Parameters
    ----------
    bases : (k, 6, d_max) segment bases; segment i uses its first ``dims[i]`` columns.
    dims : (k,) free coefficients per segment.
    lower : (n,) lower bounds of the coefficients (−inf for none).
    p0 : (n,) the start.
    r0, b0 : the chain's start pose.
    rg, bg : the goal pose.
    fractions : (m,) motion parameters per segment at which the path limits are sampled.
    margin_on, min_margin, ref_margin : the stability limit (1/s²) and its scale.
    c, net, ginv : B r_B − W r_G (N·m), W − B (N) and G⁻¹ of the model.
    depth_on, min_depth : the depth limit (m).
    tol : residual norm at which the chain is solved.
    max_iter : at most this many steps.
    p_out : (n,) receives the solution.

    Returns
    -------
    float
        ‖r‖ over all residuals at the solution.
    """
    k = bases.shape[0]
    n = p0.size
    splits = np.zeros(k + 1, dtype=np.int64)
    for i in range(k):
        splits[i + 1] = splits[i] + dims[i]
    m = fractions.size
    nr = 6 + (k * m if margin_on else 0) + (k * m if depth_on else 0)
    p = np.empty(n)
    for j in range(n):
        p[j] = max(p0[j], lower[j])
    r = np.empty(nr)
    jac = np.empty((nr, n))
    _evaluate(bases, dims, splits, p, r0, b0, rg, bg, fractions, margin_on, min_margin,
              ref_margin, c, net, ginv, depth_on, min_depth, True, r, jac)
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
        g = jac.T @ r
        improved = False
        for _ in range(8):
            try:
                step = -np.linalg.solve(jtj + mu * eye, g)
            except Exception:  # singular to machine precision: damp harder
                mu *= 8.0
                continue
            if not np.all(np.isfinite(step)):
                mu *= 8.0
                continue
            for j in range(n):
                trial[j] = max(p[j] + step[j], lower[j])
            _evaluate(bases, dims, splits, trial, r0, b0, rg, bg, fractions, margin_on,
                      min_margin, ref_margin, c, net, ginv, depth_on, min_depth, False, r_t,
                      dummy)
            c_t = 0.0
            for s in range(nr):
                c_t += r_t[s] * r_t[s]
            if np.isfinite(c_t) and c_t < cost:
                p[:] = trial
                cost = c_t
                _evaluate(bases, dims, splits, p, r0, b0, rg, bg, fractions, margin_on,
                          min_margin, ref_margin, c, net, ginv, depth_on, min_depth, True,
                          r, jac)
                mu = max(mu / 5.0, 1e-15)
                improved = True
                break
            mu *= 8.0
        history[nh] = cost
        nh += 1
        if not improved:
            break
    p_out[:] = p
    return np.sqrt(cost)


@jit()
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
        out_r[j] = r0 @ dr
        out_b[j] = r0 @ db + b0
