"""Points, dimensions and reduced bases of the pieces of a real quadratic cone (numeric
helpers of :mod:`geoauv.analysis.quadrics`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import linalg as sla

from ...errors import InfeasibleError
from ._numeric_algebra import FloatArray, random_orthonormal

__all__ = [
    "free_rows",
    "jacobian_dimension",
    "reduce_basis",
    "sample_quadric",
    "sample_variety",
    "solve_on_sphere",
    "variety_points",
]


def free_rows(basis: FloatArray) -> tuple[int, ...] | None:
    """Rows of ``basis`` that form the identity (a reduced basis), or None.

    Parameters
    ----------
    basis : matrix (m, d)
        Columns spanning the current subspace.

    Returns
    -------
    tuple of int or None
        The rows, or None when the basis is not reduced.
    """
    m, d = basis.shape
    free = []
    for j in range(d):
        e = np.zeros(d)
        e[j] = 1.0
        hits = [i for i in range(m) if np.array_equal(basis[i], e)]
        if not hits:
            return None
        free.append(hits[0])
    return tuple(free) if len(set(free)) == d and list(free) == sorted(free) else None


def reduce_basis(basis: FloatArray) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    """Reduced basis ``basis @ G`` (identity on the returned rows), G and those rows.

    Parameters
    ----------
    basis : matrix (m, d)
        Columns spanning the current subspace.

    Returns
    -------
    tuple (ndarray, ndarray, tuple of int)
        The reduced basis, G and the identity rows.
    """
    m, d = basis.shape
    Q, _ = np.linalg.qr(basis)
    chosen: list[int] = []
    span: list[FloatArray] = []
    for i in range(m):
        v = Q[i].copy()
        for u in span:
            v = v - (u @ v) * u
        n = float(np.linalg.norm(v))
        if n > 1e-4:
            span.append(v / n)
            chosen.append(i)
        if len(chosen) == d:
            break
    if len(chosen) < d:
        chosen = sorted(int(p) for p in sla.qr(basis.T, pivoting=True)[2][:d])
    G = np.linalg.inv(basis[chosen])
    Bc = basis @ G
    Bc[np.abs(Bc) < 1e-13] = 0.0
    Bc[chosen] = np.eye(d)
    return np.asarray(Bc, dtype=float), np.asarray(G, dtype=float), tuple(chosen)


def sample_quadric(form: FloatArray, rng: np.random.Generator) -> FloatArray:
    """A random unit real point of the cone yᵀ F y = 0 (F indefinite).

    Parameters
    ----------
    form : matrix (d, d)
        A symmetric quadratic form.
    rng : numpy.random.Generator
        Source of randomness.

    Returns
    -------
    ndarray (d,)
        A unit real point of the cone.
    """
    d = form.shape[0]
    for _ in range(10000):
        p = np.asarray(rng.standard_normal(d), dtype=float)
        v = np.asarray(rng.standard_normal(d), dtype=float)
        a = float(v @ form @ v)
        b = 2.0 * float(p @ form @ v)
        c = float(p @ form @ p)
        disc = b * b - 4 * a * c
        if disc < 0 or abs(a) < 1e-12:
            continue
        sq = math.sqrt(disc)
        s = (-b + sq) / (2 * a) if rng.random() < 0.5 else (-b - sq) / (2 * a)
        z: FloatArray = p + s * v
        n = float(np.linalg.norm(z))
        if n < 1e-8:
            continue
        z = z / n
        # one Newton step along the gradient polishes rounding
        g = 2.0 * form @ z
        gg = float(g @ g)
        if gg > 0:
            z = z - (float(z @ form @ z) / gg) * g
        return np.asarray(z / np.linalg.norm(z), dtype=float)
    raise InfeasibleError("could not sample a real point of the quadric cone")


def solve_on_sphere(forms: Sequence[FloatArray], z0: FloatArray) -> tuple[FloatArray, float]:
    """Least squares for yᵀ F y = 0 (all F in ``forms``), |y| = 1 from z0; returns (y,
    max residual).

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    z0 : ndarray (d,)
        Starting point.

    Returns
    -------
    tuple (ndarray, float)
        The point y and its largest residual.
    """
    n = z0.shape[0]
    nres = len(forms) + 1
    pad = max(0, n - nres)

    def fun(z: FloatArray) -> FloatArray:
        r = [float(z @ form @ z) for form in forms] + [float(z @ z) - 1.0]
        return np.array(r + [0.0] * pad)

    def jac(z: FloatArray) -> FloatArray:
        rows = [2.0 * form @ z for form in forms] + [2.0 * z] + [np.zeros(n)] * pad
        return np.array(rows)

    from scipy.optimize import least_squares  # here: slow to import

    sol = least_squares(fun, z0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15,
                        gtol=1e-15, max_nfev=30 * (n + 1))
    z = sol.x
    nz = float(np.linalg.norm(z))
    if nz < 1e-6:
        return z, math.inf
    z = z / nz
    res = max((abs(float(z @ form @ z)) for form in forms), default=0.0)
    return z, res


def sample_variety(forms: Sequence[FloatArray], dim: int, rng: np.random.Generator,
                    tries: int = 400) -> FloatArray:
    """A random unit real point of {y : yᵀ F y = 0 for all F}, on random slices.

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    dim : int
        Expected dimension (sets the size of the random slices).
    rng : numpy.random.Generator
        Source of randomness.
    tries : int
        Number of attempts.

    Returns
    -------
    ndarray (d,)
        A unit real point of the variety.
    """
    d = forms[0].shape[0]
    k = max(1, min(dim, d))
    for attempt in range(tries):
        if attempt < tries // 2 and d - k + 1 >= 2 and k > 1:
            W = random_orthonormal(rng, d, d - k + 1)
        else:
            W = np.eye(d)
        sub = [W.T @ form @ W for form in forms]
        z0 = rng.standard_normal(W.shape[1])
        z, res = solve_on_sphere(sub, np.asarray(z0 / np.linalg.norm(z0), dtype=float))
        if res <= 1e-11:
            y = W @ z
            return np.asarray(y / np.linalg.norm(y), dtype=float)
    raise InfeasibleError("could not find a real point of the variety component")


def variety_points(forms: Sequence[FloatArray], rng: np.random.Generator,
                    want: int = 8, starts: int = 60) -> list[FloatArray]:
    """Unit real points of {y : yᵀ F y = 0 for all F} from random starts.

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    rng : numpy.random.Generator
        Source of randomness.
    want : int
        Number of points wanted.
    starts : int
        Number of random starts.

    Returns
    -------
    list of ndarray
        The unit real points found.
    """
    d = forms[0].shape[0]
    pts: list[FloatArray] = []
    for _ in range(starts):
        z0 = rng.standard_normal(d)
        z, res = solve_on_sphere(forms, np.asarray(z0 / np.linalg.norm(z0), dtype=float))
        if res <= 1e-11:
            pts.append(z)
            if len(pts) >= want:
                break
    return pts


def jacobian_dimension(forms: Sequence[FloatArray], pts: Sequence[FloatArray]) -> int:
    """Local dimension of a variety at sample points.

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    pts : sequence of ndarray (d,)
        Points of the variety.

    Returns
    -------
    int
        d minus the largest rank of the Jacobian at the points.
    """
    d = forms[0].shape[0]
    best = 0
    for z in pts:
        J = np.array([form @ z for form in forms])
        s = np.linalg.svd(J, compute_uv=False)
        best = max(best, int(np.sum(s > 1e-7 * max(1.0, float(s[0])))))
    return d - best
