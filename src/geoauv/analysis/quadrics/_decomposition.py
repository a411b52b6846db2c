"""The shared recursive decomposition and the entry point :func:`real_cone_components`."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...errors import InfeasibleError, InputError
from ...geometry.arithmetic import choose_exact, is_exact
from ._backends import QuadricBackend, RawComponent, backend_for
from ._orbits import split_lines
from ._sampling import jacobian_dimension, reduce_basis, variety_points
from .components import ConeComponent

__all__ = ["Decomposition", "ambient_dimension", "real_cone_components"]


class Decomposition:
    """The recursive decomposition (steps 1–8 of :mod:`geoauv.analysis.quadrics`), in
    either arithmetic.

    Parameters
    ----------
    backend : QuadricBackend
        The arithmetic (see :func:`~geoauv.analysis.quadrics._backends.backend_for`).
    """

    def __init__(self, backend: QuadricBackend) -> None:
        self.backend = backend
        self.memo: dict[Any, list[RawComponent]] = {}

    def solve(self, domain: Any, basis: Any, forms: Sequence[Any]) -> list[RawComponent]:
        """Pieces of {h ∈ span(basis) : the forms vanish}.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (None in numeric mode).
        basis : matrix (m, d)
            Columns spanning the current subspace L.
        forms : sequence of (d, d) matrices
            The forms in the coordinates of ``basis``.

        Returns
        -------
        list of RawComponent
            Pieces whose union is the real zero set in L ([] when only 0 solves).
        """
        backend = self.backend
        basis, change = backend.normalize_basis(domain, basis)
        forms = backend.independent_forms(
            domain, [backend.restrict(domain, form, change) for form in forms])
        key = backend.memo_key(domain, basis, forms)
        if key is not None and key in self.memo:
            return self.memo[key]
        out = self._solve(domain, basis, list(forms))
        if key is not None:
            self.memo[key] = out
        return out

    def _restricted(self, domain: Any, basis: Any, forms: Sequence[Any], subspace: Any
                    ) -> list[RawComponent]:
        backend = self.backend
        return self.solve(domain, backend.product(domain, basis, subspace),
                          [backend.restrict(domain, form, subspace) for form in forms])

    def _branches(self, domain: Any, wider: Any, basis: Any, forms: Sequence[Any],
                  subspaces: Sequence[Any]) -> list[RawComponent]:
        backend = self.backend
        if wider is not domain and wider != domain:
            basis = backend.convert(domain, wider, basis)
            forms = [backend.convert(domain, wider, form) for form in forms]
        out: list[RawComponent] = []
        for subspace in subspaces:
            out += self._restricted(wider, basis, forms, subspace)
        return out

    def _solve(self, domain: Any, basis: Any, forms: list[Any]) -> list[RawComponent]:
        backend = self.backend
        if not forms:
            return [RawComponent("linear", domain, basis, ())]
        common = backend.common_kernel(domain, forms)
        if common is not None:
            quotient = backend.complement(domain, common)
            sub = self._restricted(domain, basis, forms, quotient)
            kernel_basis = backend.product(domain, basis, common)
            if not sub:  # only 0 in the quotient: the kernel itself
                return [RawComponent("linear", domain, kernel_basis, ())]
            return [backend.extend(raw, domain, kernel_basis) for raw in sub]
        inertias = [backend.inertia(domain, form) for form in forms]
        for form, (positive, negative) in zip(forms, inertias, strict=True):
            if positive == 0 and negative == 0:  # numerically zero form
                return self.solve(domain, basis, [other for other in forms if other is not form])
            if positive == 0 or negative == 0:
                kernel = backend.kernel(domain, form)
                if kernel is None:
                    return []
                return self._branches(domain, domain, basis, forms, [kernel])
        for form, (positive, negative) in zip(forms, inertias, strict=True):
            if positive == 1 and negative == 1:
                wider, subspaces = backend.split_rank_two(domain, form)
                return self._branches(domain, wider, basis, forms, subspaces)
        if len(forms) == 1:
            return [RawComponent("quadric", domain, basis, (forms[0],))]
        pairs = list(itertools.combinations(forms, 2))
        for first, second in pairs:
            found = backend.definite_pencil_member(domain, first, second)
            if found == "definite":
                return []
            if found is not None:
                wider, member = found
                kernel = backend.kernel(wider, member)
                if kernel is None:
                    return []
                if backend.column_count(wider, kernel) < backend.column_count(domain, basis):
                    return self._branches(domain, wider, basis, forms, [kernel])
        for first, second in pairs:
            split = backend.low_rank_pencil_split(domain, first, second)
            if split is not None:
                wider, subspaces = split
                return self._branches(domain, wider, basis, forms, subspaces)
        saturated = backend.saturation_split(domain, basis, forms)
        if saturated == "empty":
            return []
        if saturated is not None:
            out: list[RawComponent] = []
            for subspace, new_forms in saturated:
                out += self._restricted(domain, basis, new_forms, subspace)
            return out
        return [RawComponent("variety", domain, basis, tuple(forms))]


def _build(backend: QuadricBackend, raw: RawComponent, rng: np.random.Generator
           ) -> list[ConeComponent]:
    """The canonical ConeComponents of a raw piece ([]: a variety without real points;
    several: the real lines of a finite set of lines, split in exact mode)."""
    basis, forms, basis_exact, forms_exact = backend.canonical(raw)
    d = basis.shape[1]
    if raw.kind == "linear":
        dim = d
    elif raw.kind == "quadric":
        dim = d - 1
    else:
        probe = ConeComponent("variety", basis, forms, d, backend.exact, basis_exact,
                              forms_exact)
        pts = variety_points(probe.orthonormal_forms, rng) or variety_points(
            probe.orthonormal_forms, rng, want=4, starts=200)
        if pts:
            dim = jacobian_dimension(probe.orthonormal_forms, pts)
        elif len(forms) == 2 and d >= 3:
            dim = d - 2  # real points exist (Calabi), the search just missed them
        else:
            return []
        if backend.exact and dim == 1:
            split = split_lines(basis_exact, forms_exact, basis)
            if split is not None:
                orbit, lines = split
                return [ConeComponent("linear", reduce_basis(line[:, None])[0], (), 1, True,
                                      orbit=orbit) for line in lines]
    return [ConeComponent(raw.kind, basis, forms, dim, backend.exact, basis_exact,
                          forms_exact)]


def _contained(c1: ConeComponent, c2: ConeComponent, rng: np.random.Generator,
               tol: float) -> bool:
    """Is c1 ⊆ c2 (as real sets)?"""
    Q1, Q2 = c1.orthonormal_basis, c2.orthonormal_basis
    if Q1.shape[1] > Q2.shape[1] and c2.kind == "linear":
        return False
    inside = np.linalg.norm(Q1 - Q2 @ (Q2.T @ Q1)) <= tol
    if c1.kind in ("linear", "quadric"):
        if not inside:
            return False
        X = Q2.T @ Q1
        for G in c2.orthonormal_forms:
            Gr = X.T @ G @ X
            if c1.kind == "linear":
                if np.linalg.norm(Gr) > tol:
                    return False
            else:
                F1 = c1.orthonormal_forms[0]
                if np.linalg.norm(Gr - (np.sum(Gr * F1)) * F1) > tol:
                    return False
        return True
    # variety: dense sampling (its real points need not span its subspace)
    if c2.dimension < c1.dimension:
        return False
    for _ in range(24):
        try:
            h = c1.sample(rng)
        except InfeasibleError:
            return False
        if c2.residual(h) > 1e-6:
            return False
    return True


def _prune(comps: list[ConeComponent], rng: np.random.Generator,
           tol: float) -> list[ConeComponent]:
    order = sorted(range(len(comps)), key=lambda i: (-comps[i].dimension,
                                                     {"variety": 0, "quadric": 1,
                                                      "linear": 2}[comps[i].kind]))
    kept: list[ConeComponent] = []
    for i in order:
        c = comps[i]
        if any(_contained(c, k, rng, tol) for k in kept):
            continue
        kept = [k for k in kept if not _contained(k, c, rng, tol)]
        kept.append(c)
    kept.sort(key=lambda c: (-c.dimension, c.kind, tuple(-np.abs(c.basis).sum(axis=1))))
    return kept



# ----------------------------------------------------------------------------------
# the entry point
# ----------------------------------------------------------------------------------


def ambient_dimension(forms: Sequence[Any], m: int | None) -> int:
    """The number of variables: the size of the forms (checked against ``m``), or ``m``.

    Parameters
    ----------
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    m : int or None
        The number of variables given by the caller (needed when forms is empty).

    Returns
    -------
    int
        The number of variables.
    """
    if forms:
        shape = np.shape(forms[0]) if not is_exact(forms[0]) else forms[0].shape
        if len(shape) != 2 or shape[0] != shape[1]:
            raise InputError(f"forms[0]: expected a square matrix, found shape {shape}")
        if m is not None and m != shape[0]:
            raise InputError(f"m: expected {shape[0]} (the size of the forms), found {m}")
        return int(shape[0])
    if m is None or m < 1:
        raise InputError("m: expected the number of variables (≥ 1) when forms is empty")
    return int(m)


def real_cone_components(
    forms: Sequence[Any],
    *,
    exact: bool | None = None,
    tol: float = 1e-9,
    m: int | None = None,
    seed: int = 0,
) -> list[ConeComponent]:
    """Irreducible components of Z = {h ∈ R^m : hᵀ A_k h = 0 for all k}.

    Parameters
    ----------
    forms : sequence of r symmetric (m, m) matrices A_k: sympy Matrices (exact
        mode; rational or real algebraic entries such as ``sqrt(2)``) or array-likes
        (numeric mode).  Only the symmetric part (A + Aᵀ)/2 matters.  An empty
        sequence means no equation (pass ``m``).
    exact : True for exact arithmetic (needs sympy), False for floating point, None
        to infer it (exact iff some form is a sympy Matrix).
    tol : numeric mode only: forms are scaled to unit Frobenius norm and every rank,
        definiteness and vanishing decision treats a singular value / eigenvalue /
        norm ≤ tol (in orthonormal coordinates of the current subspace) as zero.
    m : number of variables; required only when ``forms`` is empty.
    seed : seed of the random numbers used to sample varieties (results are
        reproducible for a given seed).

    Returns
    -------
    list of ConeComponent, none contained in another; [] when only h = 0 solves.
    """
    mm = ambient_dimension(forms, m)
    exact = choose_exact(exact, *forms)
    rng = np.random.default_rng(seed)
    backend = backend_for(exact, tol)
    domain, start = backend.read_forms(forms, mm)
    raws = Decomposition(backend).solve(domain, backend.identity(domain, mm), start)
    comps = [c for r in raws for c in _build(backend, r, rng)]
    cont_tol = 1e-8 if exact else max(1e-8, 10.0 * tol)
    return _prune(comps, rng, cont_tol)


