"""The backward Riccati recursion of the tracking LQR, compiled (:mod:`geoauv.mission.lqr`).

From the terminal weight S_N = Q_f, for k = N − 1 … 0:

    K_k = (R h_k + Γ_kᵀ S_{k+1} Γ_k)⁻¹ Γ_kᵀ S_{k+1} Φ_k,
    S_k = Q h_k + Φ_kᵀ S_{k+1} (Φ_k − Γ_k K_k),   then symmetrised,

with the per-second weights Q, R scaled by the step h_k.  One step is a few hundred
multiply-adds on 12 × 12 and 12 × m matrices; written as numpy calls it is dominated by
the calls themselves (about half the CPU time of a demo mission's flights), so the whole
recursion is one compiled loop.  The m × m solve is Gaussian elimination with partial
pivoting (m ≤ 6), not LAPACK: the same answer to rounding, and a kernel that compiles in
a fraction of the time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import jit

__all__ = ["riccati_gains"]

Array = NDArray[np.float64]


@jit(group="feedback")
def riccati_gains(phi: Array, gam: Array, h: Array, qf: Array, q_rate: Array,
                  r_rate: Array, gains: Array) -> None:  # pragma: no cover - compiled
    """The gains K_k of the recursion (module doc) into ``gains``.

    Parameters
    ----------
    phi : (K, n, n) array
        Φ_k, the state transition of step k.
    gam : (K, n, m) array
        Γ_k, its input matrix.
    h : (K,) array
        The step lengths, s.
    qf, q_rate, r_rate : (n, n), (n, n), (m, m) arrays
        The terminal weight, the state and the input weight per second.
    gains : (K, m, n) array
        Receives K_k.
    """
    k_n, n, m = gam.shape[0], gam.shape[1], gam.shape[2]
    s = qf.copy()
    bs = np.empty((m, n))
    lhs = np.empty((m, m))
    rhs = np.empty((m, n))
    abk = np.empty((n, n))
    sa = np.empty((n, n))
    for k in range(k_n - 1, -1, -1):
        a = phi[k]
        b = gam[k]
        hk = h[k]
        for i in range(m):                      # Γᵀ S
            for j in range(n):
                acc = 0.0
                for q in range(n):
                    acc += b[q, i] * s[q, j]
                bs[i, j] = acc
        for i in range(m):                      # R h + Γᵀ S Γ  and  Γᵀ S Φ
            for j in range(m):
                acc = 0.0
                for q in range(n):
                    acc += bs[i, q] * b[q, j]
                lhs[i, j] = r_rate[i, j] * hk + acc
            for j in range(n):
                acc = 0.0
                for q in range(n):
                    acc += bs[i, q] * a[q, j]
                rhs[i, j] = acc
        # lhs · K = rhs: elimination with partial pivoting, then back substitution
        for c in range(m):
            p = c
            for r in range(c + 1, m):
                if abs(lhs[r, c]) > abs(lhs[p, c]):
                    p = r
            if p != c:
                for j in range(m):
                    lhs[c, j], lhs[p, j] = lhs[p, j], lhs[c, j]
                for j in range(n):
                    rhs[c, j], rhs[p, j] = rhs[p, j], rhs[c, j]
            for r in range(c + 1, m):
                f = lhs[r, c] / lhs[c, c]
                for j in range(c, m):
                    lhs[r, j] -= f * lhs[c, j]
                for j in range(n):
                    rhs[r, j] -= f * rhs[c, j]
        for c in range(m - 1, -1, -1):
            for j in range(n):
                acc = rhs[c, j]
                for q in range(c + 1, m):
                    acc -= lhs[c, q] * gains[k, q, j]
                gains[k, c, j] = acc / lhs[c, c]
        for i in range(n):                      # Φ − Γ K
            for j in range(n):
                acc = a[i, j]
                for q in range(m):
                    acc -= b[i, q] * gains[k, q, j]
                abk[i, j] = acc
        for i in range(n):                      # S (Φ − Γ K)
            for j in range(n):
                acc = 0.0
                for q in range(n):
                    acc += s[i, q] * abk[q, j]
                sa[i, j] = acc
        for i in range(n):                      # Q h + Φᵀ S (Φ − Γ K)
            for j in range(n):
                acc = q_rate[i, j] * hk
                for q in range(n):
                    acc += a[q, i] * sa[q, j]
                s[i, j] = acc
        for i in range(n):                      # symmetrised
            for j in range(i + 1, n):
                v = 0.5 * (s[i, j] + s[j, i])
                s[i, j] = v
                s[j, i] = v
