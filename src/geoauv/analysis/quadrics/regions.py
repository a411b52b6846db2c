"""Real points of a cone piece inside an open polyhedral region, found without sampling.

With drag outside the input span the decoupling set is cut into pieces by the signs of
the drag-relevant twist coordinates (:mod:`geoauv.analysis.decoupling`): each piece is a
linear subspace, a quadric cone or an intersection of quadrics, in orthonormal
coordinates z of its subspace, intersected with the open polyhedral cone

    P = {z : a_jᵀ z > 0 for every row a_j of A}     (the sign pattern's strict signs).

A thin P (e.g. a wedge |v1| < 10⁻³ |v4|) defeats rejection sampling; this module decides
whether the piece has a nonzero point in P, and draws points of it, by construction:

* **P is nonempty** iff the linear programme  max s  s.t.  a_jᵀz ≥ s‖a_j‖, |z|∞ ≤ 1
  has s > 0 (HiGHS); its solution c is a deep interior point.
* **Extremes of q(z) = zᵀFz on K ∩ S** (K the closure of P, S the unit sphere) by
  enumerating active sets: at an extremum z* with active set J (a_jᵀz* = 0 exactly for
  j ∈ J), z* is a stationary point of q on the unit sphere of L_J = {a_jᵀz = 0, j ∈ J}
  (the other constraints are strict nearby), i.e. a unit vector of an eigenspace of the
  compression Bᵀ F B (B an orthonormal basis of L_J) that meets the region where the
  inactive constraints are positive (a small LP when the eigenspace has dimension > 1).
  Every active set is visited, so the extremes are exact up to rounding.
* **Z ∩ P ≠ {0}** for the quadric cone Z = {q = 0} iff q takes both signs on P — then
  the segment between an interior point with q > 0 and one with q < 0 lies in P
  (convexity) and crosses Z at an explicit root of a quadratic — or q vanishes at an
  interior point.  That point is then an extremum of q on the sphere without active
  constraints, an eigenvector of F of eigenvalue 0: a kernel vector inside P (an LP on
  ker F).
* **Points**: hit-and-run from c inside P (the chord through c along a random direction
  is computed exactly), then the root of q on the segment from that point to the stored
  interior point of the opposite sign.  Every draw lands on Z ∩ P.

Intersections of several quadrics ("variety" pieces) have no such closed form: their
points are searched by Levenberg–Marquardt on the sphere from interior points of P (a
fixed, deterministic set of starts), and a piece with none found is reported as such,
with that reason.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import InfeasibleError
from ._numeric_algebra import FloatArray
from ._sampling import sample_variety, solve_on_sphere

__all__ = ["CAUSES", "SignRegion", "has_interior", "sign_region"]

#: why a piece has no point in its sign region, in a few words
CAUSES = {
    "no-signs": "no twist of the inputs has those strict signs",
    "definite": "the quadric is definite on the sign region",
    "boundary": "the quadric vanishes on the sign region's boundary only",
    "not-found": "no point found by the numerical search (varieties; not a proof)",
}

#: a point counts as strictly inside P when a_jᵀz/‖a_j‖ exceeds this (z unit)
_INSIDE = 1e-12
#: a constraint row this small (relative) is a coordinate that vanishes on the subspace
_ZERO_ROW = 1e-9
#: starts of the point search on variety pieces
_VARIETY_STARTS = 24


def _unit(z: FloatArray) -> FloatArray:
    return np.asarray(z / np.linalg.norm(z), dtype=float)


def _interior(rows: FloatArray, basis: FloatArray | None = None
              ) -> tuple[FloatArray, float] | None:
    """A deep interior point of {z = basis·c : rows·z > 0} (unit z) and its depth
    min_j a_jᵀz/‖a_j‖, or None when the region is empty.

    Gordan's alternative: the open cone is empty iff 0 lies in the convex hull of the
    normalised rows â_j.  Otherwise the hull's point p of least norm satisfies
    â_jᵀp ≥ ‖p‖² for every j, and p/‖p‖ is the direction of greatest depth
    max_{‖z‖=1} min_j â_jᵀz = ‖p‖.  p comes from a non-negative least-squares problem
    (Lawson–Hanson, scipy); a near-zero ‖p‖ is settled by a linear programme (HiGHS).
    """
    d = rows.shape[1] if basis is None else basis.shape[1]
    m = rows if basis is None else rows @ basis
    if m.shape[0] == 0:
        z = np.zeros(d)
        z[0] = 1.0
        z = z if basis is None else basis @ z
        return _unit(z), math.inf
    norms = np.linalg.norm(rows, axis=1)
    if np.any(np.linalg.norm(m, axis=1) <= _ZERO_ROW * max(1.0, float(norms.max()))):
        return None                  # a coordinate that vanishes here cannot be strict
    from scipy.optimize import linprog, nnls  # here: scipy.optimize is slow to import

    scaled = m / norms[:, None]
    weight = 1e3
    lam, _ = nnls(np.vstack([scaled.T, np.full((1, m.shape[0]), weight)]),
                  np.r_[np.zeros(d), weight])
    total = float(lam.sum())
    c = scaled.T @ (lam / total) if total > 0 else np.zeros(d)
    depth = float(np.linalg.norm(c))
    if depth > 1e-8 and np.all(scaled @ c > 0):
        z = c if basis is None else basis @ c
        return _unit(z), float(np.min(rows @ z / norms)) / float(np.linalg.norm(z))
    if depth < 1e-12:
        return None
    a_ub = np.hstack([-scaled, np.ones((m.shape[0], 1))])
    res = linprog(np.r_[np.zeros(d), -1.0], A_ub=a_ub, b_ub=np.zeros(m.shape[0]),
                  bounds=[(-1.0, 1.0)] * d + [(None, 1.0)], method="highs")
    if res.status != 0 or not res.x[-1] > _INSIDE * max(1.0, math.sqrt(d)):
        return None
    z = np.asarray(res.x[:d], dtype=float)
    z = z if basis is None else basis @ z
    depth = float(np.min(rows @ z / norms)) / float(np.linalg.norm(z))
    return _unit(z), depth


def has_interior(rows: FloatArray) -> bool:
    """Whether some z has rows·z > 0 (every row strictly positive).

    Parameters
    ----------
    rows : (k, d) array
        The constraints.

    Returns
    -------
    bool
    """
    return _interior(np.asarray(rows, dtype=float)) is not None


def _null(rows: FloatArray, d: int, tol: float = 1e-10) -> FloatArray:
    if rows.shape[0] == 0:
        return np.eye(d)
    _, s, vt = np.linalg.svd(rows)
    rank = int(np.sum(s > tol * max(1.0, float(s[0]))))
    return np.ascontiguousarray(vt[rank:].T)


def _extremes(form: FloatArray, rows: FloatArray
              ) -> tuple[float, FloatArray | None, float, FloatArray | None]:
    """(min, argmin, max, argmax) of zᵀFz over unit z with rows·z ≥ 0 (module doc)."""
    d = form.shape[0]
    k = rows.shape[0]
    norms = np.linalg.norm(rows, axis=1) if k else np.zeros(0)
    lo, lo_z, hi, hi_z = math.inf, None, -math.inf, None
    scale = max(1e-300, float(np.abs(form).max()))
    for size in range(0, min(k, d - 1) + 1):
        for active in itertools.combinations(range(k), size):
            if size:
                _, sv, vt = np.linalg.svd(rows[list(active)])
                if sv[-1] <= 1e-10 * sv[0]:
                    continue                  # the same subspace as a smaller active set
                basis = np.ascontiguousarray(vt[size:].T)
            else:
                basis = np.eye(d)
            if basis.shape[1] == 0:
                continue
            inactive = [j for j in range(k) if j not in active
                        and np.abs(rows[j] @ basis).max() > 1e-10 * norms[j]]
            lam, vec = np.linalg.eigh(basis.T @ form @ basis)
            start = 0
            while start < lam.size:         # clusters of equal eigenvalues
                stop = start + 1
                while stop < lam.size and lam[stop] - lam[stop - 1] <= 1e-12 * scale:
                    stop += 1
                space = basis @ vec[:, start:stop]
                z = _in_relative_interior(rows[inactive], space)
                if z is not None:
                    value = float(np.mean(lam[start:stop]))
                    if value < lo:
                        lo, lo_z = value, z
                    if value > hi:
                        hi, hi_z = value, z
                start = stop
    return lo, lo_z, hi, hi_z


def _in_relative_interior(rows: FloatArray, space: FloatArray) -> FloatArray | None:
    """A unit vector of span(space) with every row strictly positive on it, or None."""
    if rows.shape[0] == 0:
        return _unit(space[:, 0])
    if space.shape[1] == 1:
        v = space[:, 0]
        norms = np.linalg.norm(rows, axis=1)
        for s in (1.0, -1.0):
            if np.all(s * (rows @ v) > _INSIDE * norms):
                return _unit(s * v)
        return None
    found = _interior(rows, space)
    return None if found is None else found[0]


def _push_inside(z: FloatArray, center: FloatArray, form: FloatArray, rows: FloatArray,
                 sign: float) -> FloatArray | None:
    """z moved toward the interior point so that it is strictly inside P and q keeps its
    sign (at least half its value)."""
    target = abs(float(z @ form @ z))
    norms = np.linalg.norm(rows, axis=1) if rows.shape[0] else np.zeros(0)
    eps = 0.5
    for _ in range(60):
        y = _unit(z + eps * center)
        q = float(y @ form @ y)
        if sign * q >= 0.5 * target and np.all(rows @ y > _INSIDE * norms):
            return y
        eps *= 0.5
    return None


def _cheap_crossing(form: FloatArray, rows: FloatArray, center: FloatArray, tol: float
                    ) -> tuple[FloatArray, FloatArray] | None:
    """Interior points with q < 0 and q > 0 among the centre and the points of the
    chords from it toward ± each eigenvector of F (most regions are settled here; the
    exhaustive extremes decide the rest)."""
    probe = SignRegion("linear", (), rows, False, "", witness=center, center=center)
    _, vec = np.linalg.eigh(form)
    neg = pos = None
    for y in [center] + [probe.chord_toward(s * vec[:, i]) for i in range(vec.shape[1])
                         for s in (1.0, -1.0)]:
        q = float(y @ form @ y)
        if q < -tol and neg is None:
            neg = y
        elif q > tol and pos is None:
            pos = y
        if neg is not None and pos is not None:
            return neg, pos
    return None


def _root_between(a: FloatArray, b: FloatArray, form: FloatArray) -> FloatArray:
    """The point of the segment [a, b] where q changes sign (q(a) < 0 < q(b), or one of
    them 0), unit."""
    qa = float(a @ form @ a)
    qb = float(b @ form @ b)
    if qa == 0.0:
        return _unit(a)
    if qb == 0.0:
        return _unit(b)
    d = b - a
    alpha = float(d @ form @ d)
    beta = 2.0 * float(a @ form @ d)
    gamma = qa
    # q(a + t d) = alpha t² + beta t + gamma, with a root in (0, 1): the stable formula
    if abs(alpha) <= 1e-14 * (abs(beta) + abs(gamma)):
        t = -gamma / beta
    else:
        disc = max(0.0, beta * beta - 4.0 * alpha * gamma)
        sq = math.sqrt(disc)
        roots = []
        qq = -0.5 * (beta + math.copysign(sq, beta))
        if qq != 0.0:
            roots += [qq / alpha, gamma / qq]
        else:
            roots += [-beta / (2 * alpha)]
        inside = [r for r in roots if -1e-12 <= r <= 1 + 1e-12]
        t = min(inside, key=lambda r: abs(r - 0.5)) if inside else -gamma / (qb - qa)
    z = a + min(1.0, max(0.0, t)) * d
    # one Newton step along the gradient polishes the rounding of the root
    g = 2.0 * form @ z
    gg = float(g @ g)
    if gg > 0:
        z = z - (float(z @ form @ z) / gg) * g
    return _unit(z)


@dataclass(frozen=True)
class SignRegion:
    """A cone piece inside the open polyhedral region P = {z : rows·z > 0}.

    Attributes
    ----------
    kind : "linear", "quadric" or "variety" (as :class:`ConeComponent`).
    forms : the piece's quadratic forms in the coordinates z (unit Frobenius norm).
    rows : (k, d) the strict constraints a_jᵀ z > 0 (no rows: no sign restriction).
    empty : True when the piece has no nonzero point in P; ``reason`` says why, ``cause``
        in a few words (a key of :data:`CAUSES`).
    witness : (d,) a unit point of the piece inside P (None when empty).
    center : (d,) a deep interior point of P (unit).
    positive, negative : interior points with q > 0 and q < 0 (quadric crossing).
    kernel : (d, r) basis of ker F when the piece's points in P are kernel vectors.
    points : found points of a variety piece.
    """

    kind: str
    forms: tuple[FloatArray, ...]
    rows: FloatArray
    empty: bool
    reason: str
    cause: str = ""
    witness: FloatArray | None = None
    center: FloatArray | None = None
    positive: FloatArray | None = None
    negative: FloatArray | None = None
    kernel: FloatArray | None = None
    points: tuple[FloatArray, ...] = ()

    def _chord(self, c: FloatArray, u: FloatArray) -> tuple[float, float]:
        """The interval of t with c + t·u inside P (|t| ≤ 4; c inside P)."""
        ac, au = self.rows @ c, self.rows @ u
        lo, hi = -4.0, 4.0
        for x, y in zip(ac, au, strict=True):
            if y > 0:
                lo = max(lo, -x / y)
            elif y < 0:
                hi = min(hi, -x / y)
        return lo, hi

    def chord_toward(self, u: FloatArray) -> FloatArray:
        """The unit point nine tenths of the way from the centre to the region's boundary
        along u (the centre itself when u points nowhere new).

        Parameters
        ----------
        u : ndarray (d,)
            The direction.

        Returns
        -------
        ndarray (d,)
            A point strictly inside P.
        """
        assert self.center is not None
        _, hi = self._chord(self.center, u)
        return _unit(self.center + 0.9 * hi * u)

    def _chord_point(self, rng: np.random.Generator, basis: FloatArray | None = None,
                     center: FloatArray | None = None) -> FloatArray:
        """A point of P on a random chord through the centre (hit-and-run)."""
        c = self.center if center is None else center
        assert c is not None
        d = c.size
        u = rng.standard_normal(d if basis is None else basis.shape[1])
        u = u if basis is None else basis @ u
        u = u / max(1e-300, float(np.linalg.norm(u)))
        lo, hi = self._chord(c, u)
        t = lo + (hi - lo) * (0.02 + 0.96 * float(rng.random()))
        return np.asarray(c + t * u, dtype=float)

    def sample(self, rng: np.random.Generator) -> FloatArray:
        """A random unit point of the piece inside P (never fails for a non-empty piece).

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of randomness.

        Returns
        -------
        ndarray (d,)
            The point z.

        Raises
        ------
        InfeasibleError
            For an empty piece (it has no point to draw).
        """
        if self.empty:
            raise InfeasibleError(f"the piece is empty: {self.reason}")
        if self.kind == "linear":
            return _unit(self._chord_point(rng))
        if self.kind == "variety":
            return self.points[int(rng.integers(len(self.points)))]
        form = self.forms[0]
        if self.kernel is not None:
            assert self.witness is not None
            return _unit(self._chord_point(rng, self.kernel, self.witness))
        assert self.positive is not None and self.negative is not None
        y = self._chord_point(rng)
        q = float(y @ form @ y)
        return (_root_between(self.negative, y, form) if q > 0 else
                _root_between(y, self.positive, form))

    def contains(self, z: FloatArray, tol: float = 1e-9) -> bool:
        """Whether a unit z is strictly inside P and on the piece (|q| ≤ tol).

        Parameters
        ----------
        z : ndarray (d,)
            The point.
        tol : float
            Largest residual of the forms accepted.

        Returns
        -------
        bool
        """
        z = _unit(np.asarray(z, dtype=float))
        norms = np.linalg.norm(self.rows, axis=1) if self.rows.shape[0] else np.zeros(0)
        return bool(np.all(self.rows @ z > _INSIDE * norms)
                    and all(abs(float(z @ f @ z)) <= tol for f in self.forms))


def sign_region(kind: str, forms: Sequence[FloatArray], rows: FloatArray, *,
                dimension: int | None = None, tol: float = 1e-9) -> SignRegion:
    """Decide whether a cone piece has a point in {z : rows·z > 0} and prepare its points.

    Parameters
    ----------
    kind : str
        "linear", "quadric" or "variety".
    forms : sequence of (d, d) arrays
        The piece's forms in orthonormal coordinates, unit Frobenius norm (none for
        "linear"; one for "quadric").
    rows : (k, d) array
        The strict constraints (k may be 0).
    dimension : int, optional
        The piece's dimension (guides the point search on a variety).
    tol : float
        Values of q with |q| ≤ tol count as zero.

    Returns
    -------
    SignRegion
        ``empty`` with its ``reason``, or a witness point and what :meth:`SignRegion.sample`
        needs.
    """
    forms = tuple(np.asarray(f, dtype=float) for f in forms)
    rows = np.asarray(rows, dtype=float).reshape(-1, forms[0].shape[0] if forms else
                                                 np.asarray(rows).shape[-1])
    d = rows.shape[1]
    inner = _interior(rows)
    if inner is None:
        return SignRegion(kind, forms, rows, True,
                          "no twist of the piece's subspace has the required strict signs",
                          "no-signs")
    center, _ = inner
    if kind == "linear":
        return SignRegion(kind, forms, rows, False, "", witness=center, center=center)
    if kind == "variety":
        return _variety_region(forms, rows, center, dimension or 1)
    form = forms[0]
    crossing = _cheap_crossing(form, rows, center, tol)
    if crossing is not None:
        neg, pos = crossing
        return SignRegion(kind, forms, rows, False, "", witness=_root_between(neg, pos, form),
                          center=center, positive=pos, negative=neg)
    lo, lo_z, hi, hi_z = _extremes(form, rows)
    if hi > tol and lo < -tol:
        assert lo_z is not None and hi_z is not None
        inside_pos = _push_inside(hi_z, center, form, rows, 1.0)
        inside_neg = _push_inside(lo_z, center, form, rows, -1.0)
        if inside_pos is not None and inside_neg is not None:
            return SignRegion(kind, forms, rows, False, "",
                              witness=_root_between(inside_neg, inside_pos, form),
                              center=center, positive=inside_pos, negative=inside_neg)
    lam, vec = np.linalg.eigh(form)
    ker = vec[:, np.abs(lam) <= tol]
    if ker.shape[1]:
        found = _interior(rows, ker) if rows.shape[0] else (_unit(ker[:, 0]), math.inf)
        if found is not None:
            return SignRegion(kind, forms, rows, False, "", witness=found[0], center=center,
                              kernel=ker)
    if max(abs(lo), abs(hi)) <= tol:
        return SignRegion(kind, forms, rows, False, "", witness=center, center=center,
                          kernel=np.eye(d))
    if lo > tol or hi < -tol:
        side = "positive" if lo > tol else "negative"
        bound = lo if lo > tol else hi
        return SignRegion(kind, forms, rows, True,
                          f"the quadratic form is {side} definite on the sign region "
                          f"(its extreme value there is {bound:.3g} per unit twist², "
                          "found over every active set)", "definite", center=center)
    return SignRegion(kind, forms, rows, True,
                      "the quadratic form is semidefinite on the sign region and vanishes "
                      "only on its boundary (where a drag-relevant speed is 0: another "
                      "sign pattern)", "boundary", center=center)


def _variety_region(forms: tuple[FloatArray, ...], rows: FloatArray,
                    center: FloatArray, dimension: int) -> SignRegion:
    """Points of an intersection of quadrics inside P by Levenberg–Marquardt on the sphere
    from a fixed set of starts: interior points of P, and (without sign restriction)
    points on random slices of the dimension's size (:func:`sample_variety`)."""
    probe = SignRegion("linear", (), rows, False, "", witness=center, center=center)
    rng = np.random.default_rng(0)
    norms = np.linalg.norm(rows, axis=1) if rows.shape[0] else np.zeros(0)
    found: list[FloatArray] = []
    for k in range(_VARIETY_STARTS):
        if rows.shape[0] == 0:
            try:
                z, res = sample_variety(forms, dimension, rng, tries=40), 0.0
            except InfeasibleError:
                continue
        else:
            start = center if k == 0 else _unit(probe._chord_point(rng))
            z, res = solve_on_sphere(forms, start)
        if res > 1e-11:
            continue
        for s in (1.0, -1.0):
            if np.all(s * (rows @ z) > _INSIDE * norms):
                found.append(_unit(s * z))
                break
    if not found:
        return SignRegion("variety", forms, rows, True,
                          f"no real point inside the sign region was found from "
                          f"{_VARIETY_STARTS} starts (a numerical search, not a proof)",
                          "not-found", center=center)
    return SignRegion("variety", forms, rows, False, "", witness=found[0], center=center,
                      points=tuple(found))
