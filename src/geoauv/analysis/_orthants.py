"""Quadratic forms on the open orthant of a drag sign pattern (a polyhedral cone).

With drag outside the input span, a piece of the decoupling set counts for a sign
pattern s only where the drag-relevant twist coordinates have those signs: on an open
polyhedral cone C = {x : rows · x > 0} of the piece's coordinates.  A quadric cone
{q = 0} meets C exactly when q takes both signs on C or vanishes inside it (C is
convex, so a segment between points of opposite sign crosses q = 0 inside C).

:func:`quadric_meets_cone` decides it numerically and deterministically (no rejection
sampling of the quadric: seeded points of C itself, the lineality space of C handled in
closed form); :func:`sign_on_cone` proves the opposite exactly (a form of one sign on
C), for the certificate (:mod:`geoauv.analysis.certify`).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from .quadrics._exact_algebra import (
    congruence_diagonal,
    inverse,
    multiply,
    null_space,
    row_reduce,
    transposed,
)

__all__ = ["cone_samples", "quadric_meets_cone", "sign_on_cone"]


def quadric_meets_cone(form: Any, rows: Any, seed: int = 5, scale: float | None = None
                       ) -> list[float] | None:
    """A point of the open cone {rows · x > 0} on the quadric xᵀ F x = 0, or None when
    none was found.

    C = C_W ⊕ U, U the lineality space {rows · x = 0} and C_W the pointed part.  Along
    U the form is exact to reason about: if F is indefinite on U, or has a direction k
    of U with kᵀ F k = 0 = (F k)_U but F k ≠ 0 on C_W, the form takes every value on
    every coset w + U and meets C; otherwise (definite on U, up to directions that do
    not couple) its extreme value over w + U is the Schur complement S(w), and the
    quadric meets C iff S changes sign against F's sign on U at a point of C_W.  Points
    of C_W are seeded positive combinations of its extreme rays (no rejection sampling
    of the quadric).  The returned point is a bisection between two points of C with
    opposite signs of the form (the segment stays in the convex cone).

    Parameters
    ----------
    form : array_like (n, n)
        The symmetric form F.
    rows : array_like (k, n)
        The cone's strict inequalities.
    seed : int
        Seed of the points of the cone (another seed, another zero).
    scale : float, optional
        Size of the coordinates the rows come from (default: the largest row): a row
        of norm ≤ 1e-10 × scale is a coordinate that vanishes on the piece, and a point
        must keep every row ≥ 1e-9 × its norm away from 0 (numerical signs, as
        :func:`~geoauv.analysis.decoupling` decides them).

    Returns
    -------
    list of float or None
        A point of the cone where the form vanishes, or None.
    """
    q = np.asarray(form, dtype=float)
    q = (q + q.T) / 2
    a = np.asarray(rows, dtype=float)
    if a.size:
        norms = np.linalg.norm(a, axis=1)
        if float(norms.min()) <= 1e-10 * (float(norms.max()) if scale is None else scale):
            return None  # a coordinate that must be nonzero vanishes on the piece
        a = a / norms[:, None]
    pair = _opposite_points(q, a, seed)
    if pair is None:
        return None
    return _bisect(q, *pair)


def _opposite_points(q: Any, a: Any, seed: int = 5) -> tuple[Any, Any] | None:
    """Two points of the open cone {a x > 0} where the form has opposite signs."""
    from scipy.linalg import null_space as float_null

    scale = max(1e-300, float(np.abs(q).max()))
    tol = 1e-9 * scale
    samples = cone_samples(a, seed=seed)
    if not samples:
        return None
    lin = float_null(a) if a.shape[0] else np.eye(q.shape[0])
    if lin.size == 0:
        pos = next((x for x in samples if x @ q @ x > tol * (x @ x)), None)
        neg = next((x for x in samples if x @ q @ x < -tol * (x @ x)), None)
        return None if pos is None or neg is None else (neg, pos)
    quu = lin.T @ q @ lin
    w_eig, v_eig = np.linalg.eigh((quu + quu.T) / 2)
    big = 1e6 * (1.0 + max(float(abs(x @ q @ x)) for x in samples))
    x0 = samples[0]
    if w_eig[0] < -tol and w_eig[-1] > tol:  # indefinite along U
        return (x0 + np.sqrt(big / -w_eig[0]) * (lin @ v_eig[:, 0]),
                x0 + np.sqrt(big / w_eig[-1]) * (lin @ v_eig[:, -1]))
    flat = [lin @ v_eig[:, i] for i in range(len(w_eig)) if abs(w_eig[i]) <= tol]
    for k in flat:  # the form is linear along k: every value on the line, if it slopes
        for x in samples:
            slope = float(x @ q @ k)
            if abs(slope) > tol * float(np.linalg.norm(x)):
                step = (abs(float(x @ q @ x)) + 1.0) / abs(slope) * 4.0
                return x - step * np.sign(slope) * k, x + step * np.sign(slope) * k
    # definite along U (up to flat directions that do not couple): the extreme value
    # over x + U is the Schur complement S(x), reached at x + U u*
    keep = [i for i in range(len(w_eig)) if abs(w_eig[i]) > tol]
    sign = 1.0 if w_eig[keep[0]] > 0 else -1.0
    basis = lin @ v_eig[:, keep]
    inv = np.diag(1.0 / w_eig[keep])
    for x in samples:
        u = -inv @ (basis.T @ q @ x)
        y = x + basis @ u
        if sign * float(y @ q @ y) < -tol * float(y @ y):
            far = y + np.sqrt(big / abs(w_eig[keep[0]])) * basis[:, 0]
            return (y, far) if sign > 0 else (far, y)
    return None


def _bisect(q: Any, neg: Any, pos: Any) -> list[float]:
    """A zero of the form on the segment from a negative to a positive point."""
    lo, hi = np.asarray(neg, dtype=float), np.asarray(pos, dtype=float)
    if float(lo @ q @ lo) > 0:
        lo, hi = hi, lo
    for _ in range(200):
        mid = (lo + hi) / 2
        if float(mid @ q @ mid) < 0:
            lo = mid
        else:
            hi = mid
    x = (lo + hi) / 2
    return [float(v) for v in x / np.linalg.norm(x)]


def sign_on_cone(dom: Any, form: list[list[Any]], rows: list[list[Any]],
                 exact: Any, max_pieces: int = 64) -> tuple[str, Any]:
    """The sign of a quadratic form on the open polyhedral cone C = {x : rows · x > 0}.

    C = U ⊕ C_W with U the lineality space {rows · x = 0}.  When the form is definite
    on U, its minimum over each coset w + U is the Schur complement S(w) on a
    complement W; S is positive on the pointed cone C_W when, for the extreme rays R of
    a piece of C_W, every entry of Rᵀ S R is ≥ 0 and its diagonal is > 0 (then
    S(Rλ) > 0 for λ ≥ 0, λ ≠ 0).  A piece where this fails is split by a hyperplane
    through the origin between its two worst rays (the two halves cover it exactly), up
    to ``max_pieces`` pieces.

    Parameters
    ----------
    dom : sympy domain
        The number field of the entries.
    form : list of rows (n, n)
        The symmetric form, domain elements.
    rows : list of rows (k, n)
        The cone's strict inequalities, domain elements.
    exact : the exact back end (``element_float`` and ``sign`` of domain elements).
    max_pieces : int
        Largest number of pieces of the subdivision (work, not time).

    Returns
    -------
    tuple (str, object)
        ("positive", pieces) or ("negative", pieces) when proven exactly (pieces: the
        rays of every piece, as strings); ("meets", x) when the form takes both signs
        on C (x a float point of C where it vanishes); ("unknown", None).
    """
    n = len(form)
    q = np.array([[exact.element_float(dom, x) for x in row] for row in form])
    a = np.array([[exact.element_float(dom, x) for x in row] for row in rows])
    pair = _opposite_points((q + q.T) / 2, a)
    if pair is not None:
        return "meets", _bisect((q + q.T) / 2, *pair)
    lineality = null_space(dom, rows, n)
    candidates = []
    if lineality is None:
        identity = [[dom.one if i == j else dom.zero for j in range(n)] for i in range(n)]
        candidates = [(dom.one, "positive", form), (-dom.one, "negative", form)]
        w_basis = identity
    else:
        quu = multiply(dom, transposed(lineality), multiply(dom, form, lineality))
        diag, _ = congruence_diagonal(dom, quu)
        signs = [exact.sign(dom, x) for x in diag]
        if len(diag) < len(quu) or not (all(x > 0 for x in signs) or all(x < 0 for x in signs)):
            return "unknown", None  # q is unbounded of both signs along U, or flat there
        w_basis = _complement(dom, lineality, n)
        qwu = multiply(dom, transposed(w_basis), multiply(dom, form, lineality))
        qww = multiply(dom, transposed(w_basis), multiply(dom, form, w_basis))
        corr = multiply(dom, qwu, multiply(dom, inverse(dom, quu), transposed(qwu)))
        schur = [[x - y for x, y in zip(ra, rb, strict=True)]
                 for ra, rb in zip(qww, corr, strict=True)]
        # along U the form goes to +inf (Q_UU > 0) or -inf: only that sign is possible
        candidates = ([(dom.one, "positive", schur)] if signs[0] > 0
                      else [(-dom.one, "negative", schur)])
    l_w = multiply(dom, rows, w_basis)
    for sgn, name, target in candidates:
        scaled = [[sgn * x for x in row] for row in target]
        pieces = _copositive_pieces(dom, scaled, l_w, exact, max_pieces)
        if pieces is not None:
            return name, pieces
    return "unknown", None


def _complement(dom: Any, sub: list[list[Any]], n: int) -> list[list[Any]]:
    """Coordinate vectors completing the columns of ``sub`` to a basis."""
    _, piv = row_reduce(dom, transposed(sub), n)
    cols = [j for j in range(n) if j not in piv]
    return [[dom.one if j == c else dom.zero for c in cols] for j in range(n)]


def _rays(dom: Any, rows: list[list[Any]], n: int, exact: Any) -> list[list[Any]]:
    """Extreme rays of the pointed cone {rows · x ≥ 0} ([] when it is {0})."""
    def value(r: list[Any], x: list[Any]) -> Any:
        return sum((r[i] * x[i] for i in range(n)), dom.zero)

    candidates: list[list[Any]] = []
    if n == 1:
        candidates = [[dom.one], [-dom.one]]
    else:
        for subset in itertools.combinations(range(len(rows)), n - 1):
            ns = null_space(dom, [rows[i] for i in subset], n)
            if ns is None or len(ns[0]) != 1:
                continue
            x = [ns[i][0] for i in range(n)]
            candidates += [x, [-a for a in x]]
    rays: list[list[Any]] = []
    keys = set()
    for x in candidates:
        if any(exact.sign(dom, value(r, x)) < 0 for r in rows):
            continue
        lead = next(a for a in x if a)
        scale = lead * exact.sign(dom, lead)
        key = tuple(exact.element_key(dom, a / scale) for a in x)
        if key not in keys:
            keys.add(key)
            rays.append(x)
    return rays


def _copositive_pieces(dom: Any, form: list[list[Any]], rows: list[list[Any]],
                       exact: Any, max_pieces: int) -> list[list[str]] | None:
    """Pieces of {rows · x ≥ 0} covering it, on each of which the form is positive by
    the entrywise test (each piece given by its rays, as strings); None on failure."""
    n = len(form)
    queue = [list(rows)]
    done: list[list[str]] = []
    while queue:
        if len(done) + len(queue) > max_pieces:
            return None
        piece = queue.pop()
        rays = _rays(dom, piece, n, exact)
        if not rays:
            continue
        m = [[sum((a[i] * form[i][j] * b[j] for i in range(n) for j in range(n)), dom.zero)
              for b in rays] for a in rays]
        if any(exact.sign(dom, m[i][i]) <= 0 for i in range(len(rays))):
            return None
        bad = [(exact.element_float(dom, m[i][j]), i, j) for i in range(len(rays))
               for j in range(i + 1, len(rays)) if exact.sign(dom, m[i][j]) < 0]
        if not bad:
            done.append([str([str(dom.to_sympy(x)) for x in ray]) for ray in rays])
            continue
        _, i, j = min(bad)
        ri, rj = rays[i], rays[j]
        ni = sum((x * x for x in ri), dom.zero)
        nj = sum((x * x for x in rj), dom.zero)
        # h·x = 0 through the origin between r_i and r_j: h = r_i/|r_i|² - r_j/|r_j|²
        h = [a / ni - b / nj for a, b in zip(ri, rj, strict=True)]
        queue.append(piece + [h])
        queue.append(piece + [[-x for x in h]])
    return done


def cone_samples(a: Any, count: int = 600, seed: int = 5) -> list[Any]:
    """Deterministic sample points of the open cone {a x > 0}, in the orthogonal
    complement of its lineality space {a x = 0}.

    Parameters
    ----------
    a : ndarray (k, n)
        The strict inequalities.
    count : int
        Number of candidate points: seeded random positive combinations of the extreme
        rays of the cone's pointed part.
    seed : int
        Their seed.

    Returns
    -------
    list of ndarray (n,)
        The candidates that are in the open cone.
    """
    from scipy.linalg import orth

    n = a.shape[1]
    w = orth(a.T) if a.shape[0] else np.zeros((n, 0))
    aw = a @ w
    k = w.shape[1]
    rays = []
    if k == 1:
        rays = [np.ones(1)] if np.all(aw[:, 0] >= 0) else [-np.ones(1)] if np.all(
            aw[:, 0] <= 0) else []
    for subset in itertools.combinations(range(a.shape[0]), max(k - 1, 0)) if k > 1 else []:
        _, sv, vt = np.linalg.svd(aw[list(subset)])
        if sv.size < k - 1 or sv[-1] < 1e-12 * max(1.0, sv[0]):
            continue
        x = vt[-1]
        for sg in (1.0, -1.0):
            if np.all(aw @ (sg * x) >= -1e-12 * np.abs(aw).max()):
                rays.append(sg * x)
    if not rays:
        return []
    r = np.array(rays)
    rng = np.random.default_rng(seed)
    out = []
    for j in range(count):
        lam = rng.exponential(size=len(r)) ** (1 + j % 3)
        x = w @ (lam @ r)
        x = x / max(1e-300, float(np.linalg.norm(x)))
        if np.all(a @ x > 1e-9 * np.linalg.norm(a, axis=1)):
            out.append(x)
    return out
