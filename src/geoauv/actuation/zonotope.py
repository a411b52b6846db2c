"""The attainable wrench set of a group of thrusters as a zonotope, in H-representation.

With thruster forces u bounded by lo ≤ u ≤ hi, the wrenches the thrusters can give are

.. math::

    Z = \\{B u : lo \\le u \\le hi\\}
      = c + \\Big\\{\\sum_i t_i\\, g_i : |t_i| \\le 1\\Big\\},
    \\qquad c = B\\,\\tfrac{lo + hi}{2}, \\quad g_i = \\tfrac{hi_i - lo_i}{2}\\, b_i ,

a zonotope (Minkowski sum of segments) in the span of the columns b_i of B.  Let Q
(6, d) be an orthonormal basis of that span and y = Qᵀw the span coordinates.  When
the scaled generators Qᵀg_i span R^d, every facet of Z is parallel to d − 1 linearly
independent generators: its normal n is orthogonal to them, and the support function
gives the offset,

.. math::

    \\max_{y \\in Z} n^T y = n^T c + \\sum_i |n^T g_i| ,

so Z = {y : |nᵀ(y − c)| ≤ Σ_i |nᵀg_i| for every such n}.  The normals come from the
(d−1)-subsets of generators (the null vector of each independent subset; parallel
duplicates removed), each giving the pair of facets ±n.  Directions of the span not
reached by any generator of positive width (thrusters with lo = hi) become slabs of
zero width.  This is computed once per input set.

For an affine request w(σ) = A σ + r (σ scalar, e.g. the path acceleration s̈),
w(σ) ∈ Z is a set of scalar linear inequalities p_j σ ≤ q_j with p_j = n_jᵀQᵀA and
q_j = o_j − n_jᵀQᵀr, so the admissible σ form the closed-form interval

.. math::

    \\max_{p_j < 0} q_j / p_j \\;\\le\\; \\sigma \\;\\le\\; \\min_{p_j > 0} q_j / p_j ,

empty when the bounds cross or some q_j < 0 with p_j = 0.  The part of A σ + r outside
span(B) must vanish: the complement directions enter as slabs |e_lᵀ(Aσ + r)| ≤ tol.
Everything is vectorised over a leading batch of (A, r).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array
from ..analysis.inputs import InputSet
from ..errors import InputError
from ..vehicle.model import Vehicle

__all__ = ["Zonotope", "DEFAULT_TOL"]

Array = NDArray[np.float64]

#: Default feasibility tolerance, relative to the size of the zonotope.
DEFAULT_TOL = 1e-9

#: Largest number of (d−1)-subsets enumerated for the facets.
_MAX_SUBSETS = 500_000


def _orthonormal_basis(m: Array, rtol: float = 1e-10) -> tuple[Array, Array]:
    """(basis (n, r), complement (n, n − r)) of the column span of m (n, k)."""
    n = m.shape[0]
    if m.shape[1] == 0 or not np.any(m):
        return np.zeros((n, 0)), np.eye(n)
    u, sv, _ = np.linalg.svd(m, full_matrices=True)
    rank = int(np.sum(sv > rtol * sv[0]))
    return u[:, :rank].copy(), u[:, rank:].copy()


def _subset_normals(gen: Array) -> Array:
    """Unit normals (M, d) orthogonal to each independent (d−1)-subset of gen (d, k),
    one per parallel class (sign arbitrary)."""
    d, k = gen.shape
    if d == 1:
        return np.ones((1, 1))
    if k < d - 1:
        return np.zeros((0, d))
    count = 1
    for j in range(d - 1):
        count = count * (k - j) // (j + 1)
    if count > _MAX_SUBSETS:
        raise InputError(f"generators: expected at most {_MAX_SUBSETS} facet subsets, "
                         f"found {count} ({k} generators in {d} dimensions)")
    unit = gen / np.linalg.norm(gen, axis=0)
    idx = np.array(list(combinations(range(k), d - 1)), dtype=np.intp)
    mats = np.transpose(unit[:, idx], (1, 2, 0))  # (M, d−1, d): rows are generators
    _, sv, vh = np.linalg.svd(mats, full_matrices=True)
    independent = sv[:, -1] > 1e-9
    normals = vh[independent, -1, :]
    if normals.shape[0] == 0:
        return normals
    # remove parallel duplicates (n and −n describe the same pair of facets)
    gram = np.abs(normals @ normals.T)
    dup = np.triu(gram > 1.0 - 1e-10, 1).any(axis=0)
    return np.asarray(normals[~dup], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Zonotope:
    """Attainable wrenches {B u : lo ≤ u ≤ hi} of a set of working thrusters.

    generators : (6, k) columns b_i of the thruster matrix for the working thrusters.
    lo, hi : (k,) thrust limits, N, lo ≤ hi.
    thrusters : optional (k,) indices of these thrusters in the vehicle (0-based), so
        that an allocation on the zonotope (:func:`geoauv.actuation.allocate`) gives
        forces for all n thrusters of the vehicle.
    n_total : number of thrusters of the vehicle (default k).
    dropping : optional (6, 6) map P from a wrench to the part of it that is dropped when
        only its attainable part is asked for
        (:meth:`geoauv.analysis.inputs.InputSet.unattainable_projector`, the one rule the
        controls use); None: the Euclidean projection onto span(B)⊥.

    Geometry only: thruster forces for a wrench come from the one allocator,
    ``allocate(zonotope, w)``.

    Attributes (computed once): ``basis`` (6, d) orthonormal basis of span(B),
    ``facets`` = (normals (F, d), offsets (F,)) in span coordinates y = basisᵀ w with
    Z = {y : normals · y ≤ offsets}, ``center`` (6,), ``scale`` (size of Z, for
    relative tolerances).
    """

    generators: Array
    lo: Array
    hi: Array
    thrusters: NDArray[np.intp] | None = None
    n_total: int | None = None
    dropping: Array | None = None

    def __post_init__(self) -> None:
        g = as_array(self.generators, "generators", (6, None))
        k = g.shape[1]
        lo = as_array(self.lo, "lo", (k,))
        hi = as_array(self.hi, "hi", (k,))
        if np.any(lo > hi):
            raise InputError(f"lo, hi: expected lo <= hi for every thruster, found "
                             f"lo = {lo}, hi = {hi}")
        object.__setattr__(self, "generators", g)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        if self.thrusters is not None:
            idx = np.asarray(self.thrusters, dtype=np.intp)
            if idx.shape != (k,):
                raise InputError(f"thrusters: expected {k} indices, found shape {idx.shape}")
            object.__setattr__(self, "thrusters", idx)
        total = k if self.n_total is None else int(self.n_total)
        object.__setattr__(self, "n_total", total)

    # ---- construction -----------------------------------------------------------
    @classmethod
    def from_vehicle(cls, vehicle: Vehicle, failed: Any = ()) -> Zonotope:
        """The zonotope of a vehicle's working thrusters.

        Parameters
        ----------
        vehicle : the vehicle (thruster matrix and thrust limits).
        failed : 0-based indices of the thrusters that do not work (default none).

        Returns
        -------
        Zonotope
        """
        failed_set = {int(i) for i in np.atleast_1d(np.asarray(failed, dtype=int))}
        n = vehicle.n_thrusters
        bad = [i for i in failed_set if not 0 <= i < n]
        if bad:
            raise InputError(f"failed: expected thruster indices in 0..{n - 1}, found {bad}")
        work = np.array([i for i in range(n) if i not in failed_set], dtype=np.intp)
        lo, hi = vehicle.thrust_limits
        return cls(vehicle.thruster_matrix[:, work], lo[work], hi[work], thrusters=work,
                   n_total=n)

    @classmethod
    def from_inputs(cls, vehicle: Vehicle, inputs: InputSet) -> Zonotope:
        """The zonotope of the thrusters an input set works with: the one place that
        builds it for planning, time-optimal scaling and few-switch schedules.

        Parameters
        ----------
        vehicle : the vehicle.
        inputs : the input set; its working thrusters are
            ``inputs.working_thrusters(vehicle.thruster_matrix)`` (for an axis-based
            set, those whose wrench lies in its span).

        Returns
        -------
        Zonotope
        """
        from ..dynamics.equations import parameters_of

        working = set(inputs.working_thrusters(vehicle.thruster_matrix))
        zon = cls.from_vehicle(vehicle, failed=[k for k in range(vehicle.n_thrusters)
                                                if k not in working])
        object.__setattr__(zon, "dropping", inputs.unattainable_projector(
            parameters_of(vehicle).metric))
        return zon

    # ---- geometry ---------------------------------------------------------------
    @cached_property
    def center(self) -> Array:
        """(6,) wrench at mid-range thrust, B (lo + hi) / 2."""
        return np.asarray(self.generators @ (0.5 * (self.lo + self.hi)), dtype=np.float64)

    @cached_property
    def half_widths(self) -> Array:
        """(k,) (hi − lo) / 2."""
        return np.asarray(0.5 * (self.hi - self.lo), dtype=np.float64)

    @cached_property
    def _spans(self) -> tuple[Array, Array]:
        return _orthonormal_basis(self.generators)

    @property
    def basis(self) -> Array:
        """(6, d) orthonormal basis of span(B)."""
        return self._spans[0]

    @property
    def complement(self) -> Array:
        """(6, 6 − d) orthonormal basis of the orthogonal complement of span(B)."""
        return self._spans[1]

    @property
    def dimension(self) -> int:
        """d, the dimension of span(B)."""
        return int(self.basis.shape[1])

    @cached_property
    def scale(self) -> float:
        """A size of Z (N-ish): Σ_i |g_i| (hi_i − lo_i)/2 + |c|, at least 1e-12."""
        widths = np.linalg.norm(self.generators, axis=0) * self.half_widths
        return float(max(np.sum(widths) + np.linalg.norm(self.center), 1e-12))

    @cached_property
    def facets(self) -> tuple[Array, Array]:
        """(normals (F, d), offsets (F,)): Z = {y = basisᵀw : normals · y ≤ offsets}.

        Unit normals; facets come in pairs ±n (zero-width pairs for span directions
        that no generator of positive width reaches).
        """
        q = self.basis
        d = q.shape[1]
        if d == 0:
            return np.zeros((0, 0)), np.zeros(0)
        gy = q.T @ self.generators  # (d, k)
        cy = q.T @ self.center
        h = self.half_widths
        eff = (h > 0) & (np.linalg.norm(gy, axis=0) > 1e-12 * max(1.0, np.abs(gy).max()))
        ge = gy[:, eff]
        qe, ce = _orthonormal_basis(ge)
        parts = []
        if qe.shape[1] > 0:
            m = _subset_normals(qe.T @ ge)  # normals in effective coordinates
            parts.append(m @ qe.T)
        if ce.shape[1] > 0:
            parts.append(ce.T)
        n = np.vstack(parts) if parts else np.zeros((0, d))
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        width = np.abs(n @ gy) @ h
        normals = np.vstack([n, -n])
        offsets = np.concatenate([n @ cy + width, -(n @ cy) + width])
        return np.asarray(normals, dtype=np.float64), np.asarray(offsets, dtype=np.float64)

    @cached_property
    def _wrench_halfspaces(self) -> tuple[Array, Array]:
        """Facets lifted to wrench space: normals (F, 6) = facet normals · basisᵀ."""
        normals, offsets = self.facets
        return np.asarray(normals @ self.basis.T, dtype=np.float64), offsets

    def halfspaces(self, tol: float | None = None, margin: float = 0.0
                   ) -> tuple[Array, Array]:
        """(normals (F', 6), offsets (F',)) in wrench space, including the slabs
        |e_lᵀ w| ≤ tol for the directions e_l outside span(B); offsets inflated by tol.

        Parameters
        ----------
        tol : absolute (N, N·m); default DEFAULT_TOL · scale.
        margin : ≥ 0 (N, N·m), moves every facet inward (the facets of the shrunken
            set Z ⊖ margin·ball along each normal; the out-of-span slabs keep their
            width ``tol``).

        Returns
        -------
        normals : (F', 6) unit normals.
        offsets : (F',) N, N·m.
        """
        t = self._tol(tol)
        n6, off = self._wrench_halfspaces
        e = self.complement.T
        normals = np.vstack([n6, e, -e])
        offsets = np.concatenate([off + t - float(margin), np.full(2 * e.shape[0], t)])
        return normals, offsets

    def _tol(self, tol: float | None) -> float:
        return DEFAULT_TOL * self.scale if tol is None else float(tol)

    # ---- queries ----------------------------------------------------------------
    def out_of_span(self, w: Any) -> Array:
        """Component of w outside span(B): w − Q Qᵀ w.

        Parameters
        ----------
        w : (…, 6) wrenches, N and N·m.

        Returns
        -------
        (…, 6) array
        """
        w = np.asarray(w, dtype=float)
        q = self.basis
        return np.asarray(w - (w @ q) @ q.T, dtype=np.float64)

    def dropped_part(self, w: Any) -> Array:
        """The part of w that is dropped when only what the thrusters can give is asked
        for: ``dropping`` applied to w (the controls' rule), else :meth:`out_of_span`.

        Parameters
        ----------
        w : (…, 6) wrenches, N and N·m.

        Returns
        -------
        (…, 6) array
        """
        if self.dropping is None:
            return self.out_of_span(w)
        return np.asarray(np.asarray(w, dtype=float) @ np.asarray(self.dropping).T,
                          dtype=np.float64)

    def contains(self, w: Any, tol: float | None = None) -> NDArray[np.bool_]:
        """Whether each wrench lies in Z.

        Parameters
        ----------
        w : (…, 6) wrenches, N and N·m.
        tol : absolute tolerance (N, N·m); default DEFAULT_TOL · scale.

        Returns
        -------
        (…,) bool array
        """
        w = np.asarray(w, dtype=float)
        normals, offsets = self.halfspaces(tol)
        return np.asarray(np.all(w @ normals.T <= offsets, axis=-1))

    def violation(self, w: Any) -> Array:
        """Largest facet (or out-of-span) excess max_j(n_jᵀw − o_j); ≤ 0 inside.

        Parameters
        ----------
        w : (…, 6) wrenches, N and N·m.

        Returns
        -------
        (…,) array
        """
        w = np.asarray(w, dtype=float)
        normals, offsets = self.halfspaces(0.0)
        if normals.shape[0] == 0:
            return np.zeros(w.shape[:-1])
        return np.asarray(np.max(w @ normals.T - offsets, axis=-1), dtype=np.float64)

    def facet_violation(self, w: Any) -> Array:
        """Largest facet excess max_j(n_jᵀw − o_j) (…,) of the facets of Z alone (the
        out-of-span slabs left out): ≤ 0 inside, and then minus the distance from w
        to the nearest facet plane (unit normals), N or N·m.

        Parameters
        ----------
        w : (…, 6) wrenches, N and N·m.

        Returns
        -------
        (…,) array
        """
        w = np.asarray(w, dtype=float)
        normals, offsets = self._wrench_halfspaces
        if normals.shape[0] == 0:
            return np.zeros(w.shape[:-1])
        return np.asarray(np.max(w @ normals.T - offsets, axis=-1), dtype=np.float64)

    def interval(self, A: Any, r: Any, tol: float | None = None, margin: float = 0.0
                 ) -> tuple[Array, Array]:
        """Admissible σ with A σ + r ∈ Z (closed form, module docstring).

        Parameters
        ----------
        A, r : (…, 6) broadcastable, N and N·m (per unit σ for A).
        tol : absolute (N, N·m), inflates Z.
        margin : N, N·m, shrinks its facets (see :meth:`halfspaces`).

        Returns
        -------
        lo, hi : (…,) the interval; empty where lo > hi.
        """
        a = np.asarray(A, dtype=float)
        rr = np.asarray(r, dtype=float)
        normals, offsets = self.halfspaces(tol, margin)
        p = a @ normals.T
        q = offsets - rr @ normals.T
        return interval_from_halfspaces(p, q)


def interval_from_halfspaces(p: Array, q: Array) -> tuple[Array, Array]:
    """Interval of σ with p_j σ ≤ q_j for all j (last axis); scale-aware zero test.

    Parameters
    ----------
    p, q : (…, F) coefficients and offsets of the inequalities.

    Returns
    -------
    lo, hi : (…,) the interval; (inf, −inf) where some q_j < 0 with p_j = 0.
    """
    pscale = np.max(np.abs(p), axis=-1, keepdims=True) if p.shape[-1] else np.zeros(
        p.shape[:-1] + (1,))
    zero = np.abs(p) <= 1e-12 * pscale
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = q / np.where(zero, 1.0, p)
    up = np.where(~zero & (p > 0), ratio, np.inf)
    low = np.where(~zero & (p < 0), ratio, -np.inf)
    hi = np.min(up, axis=-1, initial=np.inf)
    lo = np.max(low, axis=-1, initial=-np.inf)
    bad = np.any(zero & (q < 0), axis=-1)
    lo = np.where(bad, np.inf, lo)
    hi = np.where(bad, -np.inf, hi)
    return np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
