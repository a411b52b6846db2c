"""The exact sign of a quadratic form on the open orthant of a drag sign pattern.

With drag outside the input span, a piece of the decoupling set counts for a sign
pattern s only where the drag-relevant twist coordinates have those signs: on an open
polyhedral cone C = {x : rows · x > 0}.  The classification decides numerically
whether a quadric cone meets C (:func:`geoauv.analysis.quadrics.regions.sign_region`);
the certificate (:mod:`geoauv.analysis.certify`) proves the opposite exactly when it can:
:func:`sign_on_cone` shows that a form of the residual ideal has one sign on C.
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

__all__ = ["sign_on_cone"]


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
        rays of every piece, as strings); ("meets", x) when the form vanishes at a
        point x of C (floats, found by
        :func:`~geoauv.analysis.quadrics.regions.sign_region`); ("unknown", None).
    """
    from .quadrics.regions import sign_region

    n = len(form)
    q = np.array([[exact.element_float(dom, x) for x in row] for row in form])
    q = (q + q.T) / 2
    a = np.array([[exact.element_float(dom, x) for x in row] for row in rows])
    region = sign_region("quadric", (q / max(1e-300, float(np.linalg.norm(q))),), a)
    if not region.empty and region.witness is not None:
        return "meets", [float(x) for x in region.witness]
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
