"""Floating-point helpers of the quadric decomposition (used by both back ends: the
exact one locates pencil members numerically before confirming them exactly)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import linalg as sla

from ._exact_algebra import pencil_cubic, upper_pairs

__all__ = [
    "FloatArray",
    "definite_member_probe",
    "distinct_rows",
    "low_rank_parameters",
    "macaulay_saturation",
    "monomials",
    "orthonormal_null_space",
    "orthonormal_rows",
    "random_orthonormal",
    "rank_two_zero_subspaces",
]

FloatArray = NDArray[np.float64]


def orthonormal_null_space(rows: FloatArray, tol: float) -> FloatArray | None:
    """Orthonormal basis (columns) of {x : rows @ x = 0}; None if only 0.

    Parameters
    ----------
    rows : matrix (r, n)
        Linear forms, one per row.
    tol : float
        Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

    Returns
    -------
    ndarray (n, k) or None
        Orthonormal columns; None when only 0.
    """
    n = rows.shape[1]
    if rows.shape[0] == 0:
        return np.eye(n)
    _, s, vh = np.linalg.svd(rows)
    rank = int(np.sum(s > tol))
    if rank >= n:
        return None
    return np.ascontiguousarray(vh[rank:].conj().T.real)


def random_orthonormal(rng: np.random.Generator, size: int, count: int) -> FloatArray:
    """``count`` random orthonormal columns in R^size.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness.
    size : int
        The number of variables (rows and columns).
    count : int
        Number of columns.

    Returns
    -------
    ndarray (size, count)
        Orthonormal columns.
    """
    q, _ = np.linalg.qr(rng.standard_normal((size, count)))
    return q


def definite_member_probe(first: FloatArray, second: FloatArray, tol: float
                          ) -> tuple[str, float] | None:
    """Search the pencil A + tB for a definite member or a singular semidefinite one.

    Returns ("definite", t), ("psd", t) or None.  The inertia of A + tB is constant
    between consecutive real roots of det(A + tB), so one test point per interval
    decides whether a definite member exists (regular pencils).

    Parameters
    ----------
    first : matrix (d, d)
        First form of the pencil first + t·second.
    second : matrix (d, d)
        Second form of the pencil.
    tol : float
        Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

    Returns
    -------
    tuple (str, float) or None
        ("definite", t), ("psd", t) for a singular semidefinite member, or None.
    """
    A, B = first, second
    d = A.shape[0]
    for t in (0.5772156649, -1.3247179572):
        s = np.linalg.svd(A + t * B, compute_uv=False)
        if s[-1] > tol * (1.0 + abs(t)):
            break
    else:
        return None  # singular pencil: no definite member, no isolated roots
    ev = sla.eigvals(A, -B)
    roots: list[float] = []
    for z in ev:
        if np.isfinite(z) and abs(z.imag) <= 1e-7 * (1.0 + abs(z)) and abs(z) < 1e8:
            t = float(z.real)
            for _ in range(4):  # Newton on the eigenvalue closest to zero
                w, v = np.linalg.eigh(A + t * B)
                j = int(np.argmin(np.abs(w)))
                slope = float(v[:, j] @ B @ v[:, j])
                if abs(slope) < 1e-12:
                    break
                t -= float(w[j]) / slope
            roots.append(t)
    roots.sort()
    if roots:
        tests = [roots[0] - 1.0 - abs(roots[0])]
        tests += [(a + b) / 2 for a, b in itertools.pairwise(roots) if b - a > 1e-12]
        tests.append(roots[-1] + 1.0 + abs(roots[-1]))
    else:
        tests = [0.0]
    for t in tests:
        w = np.linalg.eigvalsh(A + t * B) / math.hypot(1.0, t)
        if w[0] > tol or w[-1] < -tol:
            return ("definite", t)
    for t in roots:
        w = np.linalg.eigvalsh(A + t * B) / math.hypot(1.0, t)
        if (w[0] >= -tol or w[-1] <= tol) and np.min(np.abs(w)) <= tol and d > 0:
            return ("psd", t)
    return None


def low_rank_parameters(first: Any, second: Any, projections: tuple[FloatArray, FloatArray],
                        tol: float) -> list[complex]:
    """Values t (real first, then complex) with rank(A + tB) ≤ 2, A = ``first``,
    B = ``second``: roots of det(Uᵀ(A + tB)V) for the random (d, 3) ``projections``
    (U, V), then checked on the full member.

    Parameters
    ----------
    first : matrix (d, d)
        First form of the pencil first + t·second.
    second : matrix (d, d)
        Second form of the pencil.
    projections : tuple of two ndarray (d, 3)
        Fixed random frames U, V.
    tol : float
        Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

    Returns
    -------
    list of complex
        The parameters t, real ones first.
    """
    A, B = first, second
    U, V = projections
    P = U.T @ A @ V
    Q = U.T @ B @ V
    c = np.array(pencil_cubic(P, Q, 0.0)[::-1], dtype=complex)  # high → low
    cmax = float(np.max(np.abs(c)))
    if cmax <= 1e-300:
        return []
    k = 0
    while k < 3 and abs(c[k]) <= 1e-13 * cmax:
        k += 1
    roots = list(np.roots(c[k:])) if k < 3 else []
    clusters: list[list[complex]] = []
    for z in sorted(roots, key=lambda z: (z.real, z.imag)):
        for cl in clusters:
            if abs(cl[0] - z) <= 1e-5 * (1.0 + abs(z)):
                cl.append(z)
                break
        else:
            clusters.append([z])
    out: list[complex] = []
    for cl in clusters:
        t = complex(np.mean(cl))
        if abs(t.imag) <= 1e-9 * (1.0 + abs(t)):
            t = complex(t.real, 0.0)
        M = A + t * B
        M = M / np.linalg.norm(M)
        s = np.linalg.svd(M, compute_uv=False)
        if s.shape[0] < 3 or s[2] <= tol:
            out.append(t)
    out.sort(key=lambda z: (z.imag != 0.0, abs(z)))
    return out


def rank_two_zero_subspaces(form: Any, tol: float) -> list[FloatArray]:
    """Real zero set of a (possibly complex) symmetric form of rank ≤ 2, as subspaces.

    Parameters
    ----------
    form : matrix (d, d)
        A symmetric quadratic form.
    tol : float
        Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

    Returns
    -------
    list of ndarray
        Orthonormal bases of the real subspaces whose union is the zero set.
    """
    M = np.asarray(form)
    M = M / np.linalg.norm(M)
    W, s, _ = np.linalg.svd(M)
    r = max(1, int(np.sum(s > tol)))
    C = W[:, :r]
    X = C.conj().T @ M @ C.conj()
    lins: list[Any] = []
    if r == 1:
        lins.append(C[:, 0])
    else:
        p, q, ss = X[0, 0], (X[0, 1] + X[1, 0]) / 2, X[1, 1]
        if max(abs(p), abs(ss)) <= 1e-14 * abs(q):  # 2q·u·v
            lins += [C[:, 0], C[:, 1]]
        elif abs(p) >= abs(ss):
            rho = np.roots([p, 2 * q, ss])
            lins += [C[:, 0] - z * C[:, 1] for z in rho]
        else:
            sig = np.roots([ss, 2 * q, p])
            lins += [C[:, 1] - z * C[:, 0] for z in sig]
    subs: list[FloatArray] = []
    for lin in lins:
        lin = np.asarray(lin, dtype=complex)
        lin = lin / np.linalg.norm(lin)
        rows = np.vstack([lin.real, lin.imag])
        S = orthonormal_null_space(rows, 1e-7)
        if S is None:
            continue
        if not any(S.shape == T.shape and np.linalg.norm(S @ S.T - T @ T.T) < 1e-7
                   for T in subs):
            subs.append(S)
    return subs


def distinct_rows(basis: FloatArray) -> list[FloatArray]:
    """Unit rows of ``basis``, without zero rows and repeats up to sign.

    Parameters
    ----------
    basis : matrix (m, d)
        Columns spanning the current subspace.

    Returns
    -------
    list of ndarray
        The unit rows.
    """
    out: list[FloatArray] = []
    for row in basis:
        nrm = float(np.linalg.norm(row))
        if nrm < 1e-9:
            continue
        n = row / nrm
        if not any(abs(float(n @ u)) > 1 - 1e-9 for u in out):
            out.append(n)
    return out


def monomials(size: int, degree: int) -> list[tuple[int, ...]]:
    """Exponent vectors of the monomials of ``degree`` in ``size`` variables.

    Parameters
    ----------
    size : int
        The number of variables (rows and columns).
    degree : int
        Degree of the monomials.

    Returns
    -------
    list of tuple of int
        Exponent vectors.
    """
    out = []
    for combo in itertools.combinations_with_replacement(range(size), degree):
        e = [0] * size
        for v in combo:
            e[v] += 1
        out.append(tuple(e))
    return out


def macaulay_saturation(
    forms: Sequence[FloatArray], tol: float
) -> tuple[list[FloatArray], list[FloatArray]]:
    """Linear forms and quadrics q with z_last^k q ∈ I = (forms) for some small k.

    Numerical: I_D is the row space of the Macaulay matrix (forms × monomials of
    degree D − 2), its rank decided relative to the largest singular value; the q
    are the null space of (1 − P_{I_D}) · (multiplication by z_last^k).  Only clear
    rank gaps are accepted (see lo, hi below), so noise never creates equations.

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    tol : float
        Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

    Returns
    -------
    tuple (list of ndarray, list of ndarray)
        Linear forms and unit-norm quadrics that belong to the saturation.
    """
    d = forms[0].shape[0]
    v = d - 1
    dmax = 6 if d <= 4 else (5 if d <= 6 else 4)
    # singular values ≤ lo are zero, > hi nonzero; anything between aborts the step
    lo, hi = 1e-2 * tol, 1e4 * tol
    polys = []
    for F in forms:
        terms = {}
        for i, j in upper_pairs(d):
            c = F[i, j] if i == j else 2.0 * F[i, j]
            if abs(c) > 0:
                e = [0] * d
                e[i] += 1
                e[j] += 1
                terms[tuple(e)] = float(c)
        polys.append(terms)
    found: dict[int, list[FloatArray]] = {1: [], 2: []}
    for D in range(3, dmax + 1):
        cols = monomials(d, D)
        col = {e: i for i, e in enumerate(cols)}
        rows = []
        for u in monomials(d, D - 2):
            for terms in polys:
                r = np.zeros(len(cols))
                for ex, c in terms.items():
                    r[col[tuple(a + b for a, b in zip(u, ex, strict=True))]] = c
                rows.append(r)
        M = np.array(rows)
        _, s, vh = np.linalg.svd(M, full_matrices=False)
        if np.any((s > lo * s[0]) & (s <= hi * s[0])):
            break  # no clear numerical rank: stop (coarser, never wrong)
        VI = vh[s > hi * s[0]]
        for e_deg in (1, 2):
            k = D - e_deg
            if k < 1:
                continue
            small = monomials(d, e_deg)
            Phi = np.zeros((len(cols), len(small)))
            for i, w in enumerate(small):
                ww = list(w)
                ww[v] += k
                Phi[col[tuple(ww)], i] = 1.0
            N = Phi - VI.T @ (VI @ Phi)
            _, sn, vhn = np.linalg.svd(N)
            if np.any((sn > lo) & (sn <= hi)):
                continue  # ambiguous: do not guess
            null = vhn[int(np.sum(sn > hi)):]
            found[e_deg] += list(null)
    lin = [np.asarray(a, dtype=float) for a in orthonormal_rows(found[1])]
    quad = []
    small2 = monomials(d, 2)
    for c in orthonormal_rows(found[2]):
        Q = np.zeros((d, d))
        for coef, ex in zip(c, small2, strict=True):
            i, j = [t for t in range(d) for _ in range(ex[t])]
            if i == j:
                Q[i, i] = coef
            else:
                Q[i, j] = Q[j, i] = coef / 2
        quad.append(Q / np.linalg.norm(Q))
    return lin, quad


def orthonormal_rows(vecs: Sequence[FloatArray]) -> list[FloatArray]:
    """Orthonormal rows spanning the given vectors (singular values > 1e-6).

    Parameters
    ----------
    vecs : sequence of ndarray
        The vectors.

    Returns
    -------
    list of ndarray
        Orthonormal rows.
    """
    if not vecs:
        return []
    _, s, vh = np.linalg.svd(np.array(vecs), full_matrices=False)
    return list(vh[s > 1e-6])

