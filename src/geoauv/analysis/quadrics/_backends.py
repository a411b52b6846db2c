"""The two arithmetic back ends of the quadric decomposition and their protocol.

The recursive ``Decomposition`` is written once against :class:`QuadricBackend`
(documented there, method by method); :func:`backend_for` returns one of its two
implementations: ``_NumericBackend`` runs it in floating point (numpy
arrays, orthonormal bases, decisions up to ``tol``), ``_ExactBackend`` in a real
number field (sympy domain elements in lists of rows, exact zero tests, signs by
high-precision evaluation).  A *domain* is the sympy domain of the exact back end
(QQ or QQ<α>; None for the numeric one); a *matrix* is a numpy array or a list of
rows (:data:`~geoauv.analysis.quadrics.exact_algebra.Rows`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal, Protocol

import numpy as np
from scipy import linalg as sla

from ...errors import InputError, MissingDependencyError
from ...geometry.arithmetic import is_exact
from ._exact_algebra import (
    Rows,
    congruence_diagonal,
    determinant,
    identity_rows,
    inverse,
    multiply,
    null_space,
    pencil_cubic,
    restrict_form,
    row_reduce,
    transposed,
    upper_pairs,
)
from ._numeric_algebra import (
    FloatArray,
    definite_member_probe,
    distinct_rows,
    low_rank_parameters,
    macaulay_saturation,
    orthonormal_null_space,
    random_orthonormal,
    rank_two_zero_subspaces,
)
from ._sampling import reduce_basis

__all__ = ["QuadricBackend", "RawComponent", "backend_for", "saturation_branches"]

#: Seed of the fixed pseudo-random projections (results are reproducible).
PROJECTION_SEED = 0x5EED_C0DE

#: A matrix of the back end's arithmetic: a float array or a list of rows.
Matrix = Any
#: What a pencil search found: "definite" (only 0 solves), a (domain, singular
#: semidefinite member) pair, or None.
PencilMember = Literal["definite"] | tuple[Any, Matrix] | None
#: Subspaces to branch into, over a possibly wider domain: (domain, [bases]).
Branches = tuple[Any, list[Matrix]]
#: The split of a saturation step: "empty" (only 0 solves), [(subspace, forms)], None.
SaturationSplit = Literal["empty"] | list[tuple[Matrix, list[Matrix]]] | None


@dataclass(frozen=True)
class RawComponent:
    """A piece found by the decomposition, before its canonical form.

    kind : "linear", "quadric" or "variety"; domain : the number field of the exact
    data (None in numeric mode); basis : (m, d) matrix whose columns span the piece's
    subspace; forms : the (d, d) forms cutting it out of that subspace.
    """

    kind: str
    domain: Any
    basis: Matrix
    forms: tuple[Matrix, ...]


class QuadricBackend(Protocol):
    """The arithmetic the recursive decomposition needs (one implementation each for
    floating point and for exact number fields)."""

    exact: bool

    def read_forms(self, forms: Sequence[Any], size: int) -> tuple[Any, list[Matrix]]:
        """Validate the user's forms; return their domain and the forms to start from.

        Parameters
        ----------
        forms : sequence of matrices (d, d)
            Symmetric quadratic forms.
        size : int
            The number of variables (rows and columns).

        Returns
        -------
        tuple (domain, list of matrices)
            The domain of the entries (None in numeric mode) and the validated
            symmetric forms.
        """

    def identity(self, domain: Any, size: int) -> Matrix:
        """The size × size identity.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        size : int
            The number of variables (rows and columns).

        Returns
        -------
        matrix (size, size)
            The identity.
        """

    def column_count(self, domain: Any, basis: Matrix) -> int:
        """The number of columns of a basis.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        basis : matrix (m, d)
            Columns spanning the current subspace.

        Returns
        -------
        int
            Number of columns of ``basis``.
        """

    def product(self, domain: Any, left: Matrix, right: Matrix) -> Matrix:
        """The matrix product.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        left : matrix
            Left factor.
        right : matrix
            Right factor.

        Returns
        -------
        matrix
            left · right.
        """

    def restrict(self, domain: Any, form: Matrix, subspace: Matrix) -> Matrix:
        """Sᵀ F S: a form restricted to the column span of ``subspace``.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        form : matrix (d, d)
            A symmetric quadratic form.
        subspace : matrix (d, k)
            Columns spanning a subspace.

        Returns
        -------
        matrix (k, k)
            Sᵀ F S.
        """

    def normalize_basis(self, domain: Any, basis: Matrix) -> tuple[Matrix, Matrix]:
        """A canonical basis B' of the same span and the change G with B' = B G.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        basis : matrix (m, d)
            Columns spanning the current subspace.

        Returns
        -------
        tuple (matrix, matrix)
            A canonical basis B' of the same span (orthonormal, or reduced echelon
            in exact mode) and the change G with B' = B G.
        """

    def convert(self, domain: Any, wider: Any, matrix: Matrix) -> Matrix:
        """A matrix over ``domain`` as one over the extension ``wider``.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        wider : sympy domain or None
            An extension of ``domain`` (``domain`` itself when nothing was
            adjoined).
        matrix : matrix
            A matrix of the back end's arithmetic.

        Returns
        -------
        matrix
            The same entries as elements of ``wider``.
        """

    def memo_key(self, domain: Any, basis: Matrix, forms: Sequence[Matrix]) -> Any:
        """A hashable key of a branch for memoisation, or None (no memo).

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        basis : matrix (m, d)
            Columns spanning the current subspace.
        forms : sequence of matrices (d, d)
            Symmetric quadratic forms.

        Returns
        -------
        hashable or None
            Key of the branch; None (no memoisation) in numeric mode.
        """

    def independent_forms(self, domain: Any, forms: Sequence[Matrix]) -> list[Matrix]:
        """A linearly independent subset spanning the same space of forms.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        forms : sequence of matrices (d, d)
            Symmetric quadratic forms.

        Returns
        -------
        list of matrices
            A linearly independent subset spanning the same space of forms.
        """

    def common_kernel(self, domain: Any, forms: Sequence[Matrix]) -> Matrix | None:
        """Basis of the common kernel of the forms, None when it is 0.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        forms : sequence of matrices (d, d)
            Symmetric quadratic forms.

        Returns
        -------
        matrix or None
            Basis of the common kernel; None when it is 0.
        """

    def complement(self, domain: Any, subspace: Matrix) -> Matrix | None:
        """Basis of a complement of the column span of ``subspace``.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        subspace : matrix (d, k)
            Columns spanning a subspace.

        Returns
        -------
        matrix or None
            Basis of a complement of the column span of ``subspace``.
        """

    def inertia(self, domain: Any, form: Matrix) -> tuple[int, int]:
        """The numbers of positive and negative eigenvalues of a form.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        form : matrix (d, d)
            A symmetric quadratic form.

        Returns
        -------
        tuple of int
            The numbers of positive and of negative eigenvalues.
        """

    def kernel(self, domain: Any, form: Matrix) -> Matrix | None:
        """Basis of the kernel of a form, None when it is 0.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        form : matrix (d, d)
            A symmetric quadratic form.

        Returns
        -------
        matrix or None
            Basis of the kernel of ``form``; None when it is 0.
        """

    def split_rank_two(self, domain: Any, form: Matrix) -> Branches:
        """The two hyperplanes of an indefinite rank-2 form (its real zero set).

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        form : matrix (d, d)
            A symmetric quadratic form.

        Returns
        -------
        tuple (domain, list of matrices)
            The (possibly wider) domain and the bases of the two hyperplanes whose
            union is the real zero set.
        """

    def solution_space(self, domain: Any, rows: Any, size: int, tol: float
                       ) -> Matrix | None:
        """Basis of {x : rows · x = 0} (numeric: up to ``tol``), None when only 0.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        rows : matrix (r, n)
            Linear forms, one per row.
        size : int
            The number of variables (rows and columns).
        tol : float
            Singular values, eigenvalues or norms ≤ tol count as zero (numeric).

        Returns
        -------
        matrix or None
            Basis of {x : rows · x = 0}; None when only 0.
        """

    def definite_pencil_member(self, domain: Any, first: Matrix, second: Matrix
                               ) -> PencilMember:
        """Search the pencil first + t·second for a definite or a singular
        semidefinite member.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        first : matrix (d, d)
            First form of the pencil first + t·second.
        second : matrix (d, d)
            Second form of the pencil.

        Returns
        -------
        "definite", tuple (domain, matrix) or None
            "definite" when a definite member exists (only 0 solves), (domain, M)
            for a singular semidefinite member M, None otherwise.
        """

    def low_rank_pencil_split(self, domain: Any, first: Matrix, second: Matrix
                              ) -> Branches | None:
        """A member of rank ≤ 2 of the pencil, as the subspaces of its real zeros.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        first : matrix (d, d)
            First form of the pencil first + t·second.
        second : matrix (d, d)
            Second form of the pencil.

        Returns
        -------
        tuple (domain, list of matrices) or None
            Subspaces whose union is the real zero set of a member of rank ≤ 2, or
            None.
        """

    def saturation_split(self, domain: Any, basis: Matrix, forms: Sequence[Matrix]
                         ) -> SaturationSplit:
        """Split by saturating with an original coordinate (Gröbner bases or Macaulay
        matrices).

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        basis : matrix (m, d)
            Columns spanning the current subspace.
        forms : sequence of matrices (d, d)
            Symmetric quadratic forms.

        Returns
        -------
        "empty", list of (matrix, list of matrices) or None
            "empty" when only 0 solves, branches (subspace, forms) covering every
            solution, or None when saturation adds nothing.
        """

    def extend(self, raw: RawComponent, domain: Any, kernel_basis: Matrix) -> RawComponent:
        """A piece of the quotient by a common kernel, lifted back (⊕ kernel).

        Parameters
        ----------
        raw : RawComponent
            A piece found by the decomposition.
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        kernel_basis : matrix (m, k)
            Basis of the common kernel, in the original variables.

        Returns
        -------
        RawComponent
            The piece ⊕ the kernel, in the original variables.
        """

    def canonical(self, raw: RawComponent) -> tuple[FloatArray, tuple[FloatArray, ...], Any,
                                                    tuple[Any, ...]]:
        """Reduced float basis and forms, and their exact sympy versions (or None, ()).

        Parameters
        ----------
        raw : RawComponent
            A piece found by the decomposition.

        Returns
        -------
        tuple
            Reduced float basis (m, d), float forms, and the exact sympy basis and
            forms (None and () in numeric mode).
        """

    def to_float(self, domain: Any, matrix: Matrix) -> FloatArray:
        """The matrix as floats.

        Parameters
        ----------
        domain : sympy domain or None
            The number field of the data (QQ or QQ<α>); None in numeric mode.
        matrix : matrix
            A matrix of the back end's arithmetic.

        Returns
        -------
        ndarray
            The matrix as floats.
        """


def saturation_branches(backend: QuadricBackend, domain: Any, size: int, hyperplane: Any,
                        forms: Sequence[Any], linear: list[Any], quadrics: list[Any]
                        ) -> list[tuple[Any, list[Any]]] | None:
    """Branches {l = 0} and V(I : l^∞) restricted to degree ≤ 2, if that is progress.

    ``linear`` and ``quadrics`` are the members of the saturation found by the back end;
    ``hyperplane`` is the row of the linear form l.  None when they add nothing.

    Parameters
    ----------
    backend : QuadricBackend
        The arithmetic.
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    size : int
        The number of variables (rows and columns).
    hyperplane : matrix (1, size)
        The row of the linear form l.
    forms : sequence of matrices (d, d)
        Symmetric quadratic forms.
    linear : list of rows
        Linear forms found in the saturation.
    quadrics : list of matrices
        Quadratic forms found in the saturation.

    Returns
    -------
    list of (matrix, list of matrices) or None
        Branches (subspace, forms) covering every solution; None when the saturation
        adds nothing.
    """
    subspace: Any
    if linear:
        subspace = backend.solution_space(domain, linear, size, 1e-9)
    elif quadrics and len(backend.independent_forms(domain, list(forms) + quadrics)) > len(forms):
        subspace = backend.identity(domain, size)
    else:
        return None
    on_hyperplane = backend.solution_space(domain, hyperplane, size, 1e-12)
    branches = [] if on_hyperplane is None else [(on_hyperplane, list(forms))]
    if subspace is not None:
        branches.append((subspace, list(forms) + quadrics))
    return branches


class _NumericBackend:
    """Floating-point arithmetic; bases are orthonormal, decisions compare with tol.

    Parameters
    ----------
    tol : float
        Relative size below which an eigenvalue, singular value or norm counts as zero.
    """

    exact = False

    def __init__(self, tol: float) -> None:
        self.tol = tol
        self._projections: dict[int, tuple[FloatArray, FloatArray]] = {}

    def projections(self, size: int) -> tuple[FloatArray, FloatArray]:
        """Two fixed pseudo-random (size, 3) orthonormal frames for rank tests."""
        if size not in self._projections:
            rng = np.random.default_rng(PROJECTION_SEED + size)
            self._projections[size] = (random_orthonormal(rng, size, 3),
                                       random_orthonormal(rng, size, 3))
        return self._projections[size]

    def read_forms(self, forms: Sequence[Any], size: int) -> tuple[Any, list[FloatArray]]:
        """The input forms as symmetric float arrays scaled to unit Frobenius norm
        (forms whose norm is ≤ tol × the largest are dropped); no domain (None)."""
        out = []
        for k, given in enumerate(forms):
            try:
                matrix = np.asarray(given.evalf() if is_exact(given) else given, dtype=float)
            except (TypeError, ValueError):
                raise InputError(
                    f"forms[{k}]: expected a numeric ({size}, {size}) matrix") from None
            if matrix.shape != (size, size):
                raise InputError(
                    f"forms[{k}]: expected a ({size}, {size}) matrix, found {matrix.shape}")
            if not np.all(np.isfinite(matrix)):
                raise InputError(f"forms[{k}]: expected finite numbers")
            out.append((matrix + matrix.T) / 2)
        norms = [float(np.linalg.norm(matrix)) for matrix in out]
        big = max(norms, default=0.0)
        return None, [matrix / n for matrix, n in zip(out, norms, strict=True)
                      if n > self.tol * big and n > 0]

    def solution_space(self, domain: Any, rows: Any, size: int, tol: float) -> Any:
        """Orthonormal basis of {x : rows · x = 0} (singular values ≤ tol are zero),
        None when only 0."""
        return orthonormal_null_space(np.asarray(rows, dtype=float), tol)

    def canonical(self, raw: RawComponent) -> tuple[FloatArray, tuple[FloatArray, ...], Any,
                                                    tuple[Any, ...]]:
        """Reduced float basis and forms (forms scaled to max-entry 1); no exact data."""
        basis, change, _ = reduce_basis(np.asarray(raw.basis, dtype=float))
        forms = tuple(change.T @ form @ change for form in raw.forms)
        forms = tuple(form / np.max(np.abs(form)) for form in forms)
        return basis, forms, None, ()

    # --- structure -----------------------------------------------------------
    def column_count(self, domain: Any, basis: Any) -> int:
        return int(basis.shape[1])

    def product(self, domain: Any, left: Any, right: Any) -> Any:
        return left @ right

    def restrict(self, domain: Any, form: Any, subspace: Any) -> Any:
        R = subspace.T @ form @ subspace
        return (R + R.T) / 2

    def normalize_basis(self, domain: Any, basis: Any) -> tuple[Any, Any]:
        Q, R = np.linalg.qr(basis)
        return Q, np.linalg.inv(R)

    def identity(self, domain: Any, size: int) -> Any:
        return np.eye(size)

    def convert(self, domain: Any, wider: Any, matrix: Any) -> Any:
        return matrix

    def memo_key(self, domain: Any, basis: Any, forms: Sequence[Any]) -> Any:
        return None

    def _upper_vector(self, form: Any) -> FloatArray:
        d = form.shape[0]
        iu = np.triu_indices(d)
        w = np.where(iu[0] == iu[1], 1.0, math.sqrt(2.0))
        return np.asarray(form[iu] * w, dtype=float)

    def independent_forms(self, domain: Any, forms: Sequence[Any]) -> list[Any]:
        kept: list[Any] = []
        basis: list[FloatArray] = []
        for form in forms:
            v = self._upper_vector(form)
            for _ in range(2):
                for b in basis:
                    v = v - (b @ v) * b
            n = float(np.linalg.norm(v))
            if n > self.tol:
                basis.append(v / n)
                kept.append(form)
        return kept

    def common_kernel(self, domain: Any, forms: Sequence[Any]) -> Any:
        return orthonormal_null_space(np.vstack(forms), self.tol)

    def complement(self, domain: Any, subspace: Any) -> Any:
        return orthonormal_null_space(subspace.T, 1e-12)

    def inertia(self, domain: Any, form: Any) -> tuple[int, int]:
        w = np.linalg.eigvalsh(form)
        return int(np.sum(w > self.tol)), int(np.sum(w < -self.tol))

    def kernel(self, domain: Any, form: Any) -> Any:
        w, v = np.linalg.eigh(form)
        keep = np.abs(w) <= self.tol
        if not np.any(keep):
            return None
        return v[:, keep]

    def split_rank_two(self, domain: Any, form: Any) -> tuple[Any, list[Any]]:
        w, v = np.linalg.eigh(form)
        a, b = math.sqrt(w[-1]), math.sqrt(-w[0])
        normals = [a * v[:, -1] - b * v[:, 0], a * v[:, -1] + b * v[:, 0]]
        subs = [orthonormal_null_space(n[None, :], 1e-12) for n in normals]
        return domain, [subspace for subspace in subs if subspace is not None]

    # --- pencils -------------------------------------------------------------
    def definite_pencil_member(self, domain: Any, first: Any, second: Any) -> Any:
        res = definite_member_probe(first, second, self.tol)
        if res is None:
            return None
        kind, t = res
        if kind == "definite":
            return "definite"
        member = (first + t * second) / math.hypot(1.0, t)
        return (domain, member)

    def low_rank_pencil_split(self, domain: Any, first: Any, second: Any) -> Any:
        for t in low_rank_parameters(first, second, self.projections(first.shape[0]),
                                     self.tol):
            subs = rank_two_zero_subspaces(first + t * second, self.tol)
            if subs:
                return (domain, subs)
        return None

    def saturation_split(self, domain: Any, basis: Any, forms: Sequence[Any]) -> Any:
        """Saturation by an original coordinate h_j (restricted to L), numerically.

        With z coordinates in which z_last = h_j, the quadrics and linear forms q with
        z_last^k q ∈ I (degree-(k + deg q) part of I from a Macaulay matrix, ranks by
        SVD) belong to I : h_j^∞.  If they enlarge the ideal, the branch splits into
        {h_j = 0} and V(I + new) ⊇ closure(V \\ {h_j = 0}).  Any q found is a correct
        member of the saturation, so a low cap on k only makes the split coarser.
        """
        d = basis.shape[1]
        if d < 2:
            return None
        for n in distinct_rows(basis):
            C = orthonormal_null_space(n[None, :], 1e-12)
            R = n[:, None] if C is None else np.hstack([C, n[:, None]])
            Fz = [R.T @ form @ R for form in forms]
            lin, quad = macaulay_saturation(Fz, self.tol)
            lin = [R @ a for a in lin]
            quad = [R @ Q @ R.T for Q in quad]
            split = saturation_branches(self, domain, d, n[None, :], forms, lin, quad)
            if split is not None:
                return split
        return None

    # --- output --------------------------------------------------------------
    def extend(self, raw: RawComponent, domain: Any, kernel_basis: Any) -> RawComponent:
        k = kernel_basis.shape[1]
        basis = np.hstack([raw.basis, kernel_basis])
        forms = tuple(sla.block_diag(form, np.zeros((k, k))) for form in raw.forms)
        return RawComponent(raw.kind, domain, basis, forms)

    def to_float(self, domain: Any, matrix: Any) -> FloatArray:
        return np.asarray(matrix, dtype=float)


_GROEBNER_CACHE: dict[Any, Any] = {}
_GROEBNER_CACHE_SIZE = 4096


class _ExactBackend:
    """Exact arithmetic in a real number field (a sympy domain, QQ or QQ<α>).

    Raises
    ------
    MissingDependencyError
        When sympy is not installed.
    """

    exact = True

    def __init__(self) -> None:
        try:
            import sympy
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise MissingDependencyError("sympy", "exact quadric decomposition",
                                         "exact") from exc
        self.sympy = sympy
        self.numeric = _NumericBackend(1e-9)
        self._theta: dict[Any, float] = {}
        self._sqrt: dict[Any, tuple[Any, Any]] = {}
        self._projections: dict[tuple[Any, int], tuple[Any, Any]] = {}
        self._gens: dict[int, tuple[Any, ...]] = {}
        self._t = sympy.Symbol("t")

    def read_forms(self, forms: Sequence[Any], size: int) -> tuple[Any, list[Rows]]:
        """The input forms over the smallest real number field holding their entries
        (floats are read as the rationals they print as)."""
        m = size
        import sympy as sp
        from sympy.polys.constructor import construct_domain

        entries: list[Any] = []
        for k, given in enumerate(forms):
            M = sp.Matrix(given)
            if M.shape != (m, m):
                raise InputError(f"forms[{k}]: expected a ({m}, {m}) matrix, found {M.shape}")
            for i in range(m):
                for j in range(m):
                    v = sp.sympify((M[i, j] + M[j, i]) / 2)
                    if v.has(sp.Float):
                        v = sp.nsimplify(v, rational=True)
                    if not (v.is_number and v.is_real) or v.free_symbols:
                        raise InputError(
                            f"forms[{k}][{i},{j}]: expected a real number, found {M[i, j]!r}")
                    entries.append(v)
        if not entries:
            return sp.QQ, []
        domain, elems = construct_domain(entries, extension=True)
        if domain.is_ZZ:
            domain = sp.QQ
            elems = [domain.convert(e) for e in elems]
        if not (domain.is_QQ or domain.is_Algebraic):
            raise InputError(
                f"forms: expected rational or algebraic entries, found domain {domain}")
        if domain.is_Algebraic and not all(e.is_real for e in domain.orig_ext):
            raise InputError("forms: expected real entries")
        out = []
        it = iter(elems)
        for _ in forms:
            out.append([[next(it) for _ in range(m)] for _ in range(m)])
        return domain, out

    def solution_space(self, domain: Any, rows: Any, size: int, tol: float) -> Any:
        """Exact basis of {x : rows · x = 0} (``tol`` unused), None when only 0."""
        return null_space(domain, rows, size)

    def canonical(self, raw: RawComponent) -> tuple[FloatArray, tuple[FloatArray, ...], Any,
                                                    tuple[Any, ...]]:
        """Reduced basis and forms as floats and as sympy matrices."""
        domain = raw.domain
        reduced, change = self.normalize_basis(domain, raw.basis)
        forms = [self.restrict(domain, form, change) for form in raw.forms]
        return (self.to_float(domain, reduced),
                tuple(self.to_float(domain, form) for form in forms),
                self.to_sympy(domain, reduced),
                tuple(self.to_sympy(domain, form) for form in forms))

    # --- elements ------------------------------------------------------------
    def element_key(self, domain: Any, element: Any) -> Any:
        return element if domain.is_QQ else tuple(element.to_list())

    def element_float(self, domain: Any, element: Any) -> float:
        if domain.is_QQ:
            return float(element)
        th = self._theta.get(domain)
        if th is None:
            th = float(domain.ext.as_expr().evalf(30))
            self._theta[domain] = th
        v = 0.0
        for c in element.to_list():
            v = v * th + float(c)
        return v

    def sign(self, domain: Any, element: Any) -> int:
        if not element:
            return 0
        if domain.is_QQ:
            return 1 if element > 0 else -1
        expr = domain.to_sympy(element)
        prec = 30
        while True:
            v = expr.evalf(prec)
            if abs(v) > self.sympy.Float(10) ** (5 - prec):
                return 1 if v > 0 else -1
            prec *= 2

    def square_root(self, domain: Any, value: Any) -> tuple[Any, Any]:
        """(wider, s) with domain ⊆ wider and s = √value ∈ wider (value > 0)."""
        key = (domain, self.element_key(domain, value))
        if key in self._sqrt:
            return self._sqrt[key]
        sp = self.sympy
        expr = sp.sqrtdenest(sp.sqrt(domain.to_sympy(value)))
        try:
            res = (domain, domain.from_sympy(expr))
        except Exception:  # not in domain: adjoin it
            gens = () if domain.is_QQ else tuple(domain.orig_ext)
            wider = sp.QQ.algebraic_field(*gens, expr)
            res = (wider, wider.from_sympy(expr))
        self._sqrt[key] = res
        return res

    def projections(self, domain: Any, size: int) -> tuple[Any, Any]:
        """Two fixed pseudo-random (size, 3) integer matrices for exact rank tests."""
        key = (domain, size)
        if key not in self._projections:
            rng = np.random.default_rng(PROJECTION_SEED + 7 * size)
            left = [[domain.convert(int(x)) for x in row]
                    for row in rng.integers(-3, 4, (size, 3))]
            right = [[domain.convert(int(x)) for x in row]
                     for row in rng.integers(-3, 4, (size, 3))]
            self._projections[key] = (left, right)
        return self._projections[key]

    # --- structure -----------------------------------------------------------
    def column_count(self, domain: Any, basis: Any) -> int:
        return len(basis[0])

    def product(self, domain: Any, left: Any, right: Any) -> Any:
        return multiply(domain, left, right)

    def restrict(self, domain: Any, form: Any, subspace: Any) -> Any:
        return restrict_form(domain, form, subspace)

    def normalize_basis(self, domain: Any, basis: Any) -> tuple[Any, Any]:
        R, piv = row_reduce(domain, transposed(basis), len(basis))
        G = inverse(domain, [basis[p] for p in piv])
        return transposed(R), G

    def identity(self, domain: Any, size: int) -> Any:
        return identity_rows(domain, size)

    def convert(self, domain: Any, wider: Any, matrix: Any) -> Any:
        if domain == wider:
            return matrix
        return [[wider.convert_from(a, domain) for a in row] for row in matrix]

    def _vecs(self, domain: Any, forms: Sequence[Any]) -> list[list[Any]]:
        idx = upper_pairs(len(forms[0]))
        return [[form[i][j] for i, j in idx] for form in forms]

    def span_key(self, domain: Any, forms: Sequence[Any]) -> Any:
        if not forms:
            return ()
        vecs = self._vecs(domain, forms)
        R, _ = row_reduce(domain, vecs, len(vecs[0]))
        return tuple(tuple(self.element_key(domain, a) for a in row) for row in R)

    def memo_key(self, domain: Any, basis: Any, forms: Sequence[Any]) -> Any:
        bkey = tuple(tuple(self.element_key(domain, a) for a in row) for row in basis)
        return (domain, bkey, self.span_key(domain, forms))

    def independent_forms(self, domain: Any, forms: Sequence[Any]) -> list[Any]:
        kept: list[Any] = []
        echelon: list[tuple[int, list[Any]]] = []
        for form, v in zip(forms, self._vecs(domain, forms) if forms else [], strict=True):
            v = list(v)
            for p, row in echelon:
                if v[p]:
                    f = v[p]
                    v = [a - f * b for a, b in zip(v, row, strict=True)]
            lead = next((i for i, a in enumerate(v) if a), None)
            if lead is not None:
                inv = domain.one / v[lead]
                echelon.append((lead, [a * inv for a in v]))
                kept.append(form)
        return kept

    def common_kernel(self, domain: Any, forms: Sequence[Any]) -> Any:
        rows = [row for form in forms for row in form]
        return null_space(domain, rows, len(forms[0]))

    def complement(self, domain: Any, subspace: Any) -> Any:
        d = len(subspace)
        _, piv = row_reduce(domain, transposed(subspace), d)
        cols = [j for j in range(d) if j not in piv]
        return [[domain.one if j == c else domain.zero for c in cols] for j in range(d)]

    def inertia(self, domain: Any, form: Any) -> tuple[int, int]:
        D, _ = congruence_diagonal(domain, form)
        signs = [self.sign(domain, a) for a in D]
        return signs.count(1), signs.count(-1)

    def kernel(self, domain: Any, form: Any) -> Any:
        return null_space(domain, form, len(form))

    def rank(self, domain: Any, form: Any) -> int:
        return len(row_reduce(domain, form, len(form[0]))[1])

    def split_rank_two(self, domain: Any, form: Any) -> tuple[Any, list[Any]]:
        D, W = congruence_diagonal(domain, form)
        wider, s = self.square_root(domain, -D[1] / D[0])
        W = self.convert(domain, wider, W)
        d = len(form)
        subs = []
        for sg in (wider.one, -wider.one):
            normal = [a + sg * s * b for a, b in zip(W[0], W[1], strict=True)]
            subspace = null_space(wider, [normal], d)
            if subspace is not None:
                subs.append(subspace)
        return wider, subs

    def to_float(self, domain: Any, matrix: Any) -> FloatArray:
        return np.array([[self.element_float(domain, a) for a in row] for row in matrix],
                        dtype=float)

    def to_sympy(self, domain: Any, matrix: Any) -> Any:
        return self.sympy.Matrix([[domain.to_sympy(a) for a in row] for row in matrix])

    # --- roots of polynomials over domain (linear and real quadratic factors) --------
    def real_roots(self, domain: Any, coeffs_low: Sequence[Any]) -> list[tuple[Any, Any]]:
        coeffs = list(coeffs_low)
        while coeffs and not coeffs[-1]:
            coeffs.pop()
        if len(coeffs) < 2:
            return []
        poly = self.sympy.Poly.from_list(coeffs[::-1], self._t, domain=domain)
        _, facs = poly.factor_list()
        out: list[tuple[Any, Any]] = []
        for f, _mult in facs:
            dom = f.get_domain()
            cs = [c if dom == domain else domain.convert_from(c, dom) for c in f.rep.to_list()]
            if len(cs) == 2:
                out.append((domain, -cs[1] / cs[0]))
            elif len(cs) == 3:
                a, b, c = cs
                disc = b * b - domain.convert(4) * a * c
                if self.sign(domain, disc) > 0:
                    wider, s = self.square_root(domain, disc)
                    a2, b2 = wider.convert_from(a, domain), wider.convert_from(b, domain)
                    two = wider.convert(2)
                    out.append((wider, (-b2 + s) / (two * a2)))
                    out.append((wider, (-b2 - s) / (two * a2)))
                elif not disc:
                    out.append((domain, -b / (domain.convert(2) * a)))
        return out

    def pencil_member(self, domain: Any, wider: Any, first: Any, second: Any, t: Any) -> Any:
        """first + t·second over the extension ``wider``."""
        first_wide = self.convert(domain, wider, first)
        second_wide = self.convert(domain, wider, second)
        return [[a + t * b for a, b in zip(ra, rb, strict=True)]
                for ra, rb in zip(first_wide, second_wide, strict=True)]

    # --- pencils -------------------------------------------------------------
    def definite_pencil_member(self, domain: Any, first: Any, second: Any) -> Any:
        first_float, second_float = self.to_float(domain, first), self.to_float(domain, second)
        scale = max(np.linalg.norm(first_float), np.linalg.norm(second_float))
        res = definite_member_probe(first_float / scale, second_float / scale, 1e-9)
        if res is None:
            return None
        kind, tf = res
        d = len(first)
        if kind == "definite":
            for cand in (Fraction(tf).limit_denominator(64),
                         Fraction(tf).limit_denominator(10**6), Fraction(tf)):
                t = domain.convert(cand.numerator) / domain.convert(cand.denominator)
                p, n = self.inertia(domain, self.pencil_member(domain, domain, first, second, t))
                if (p == d and n == 0) or (n == d and p == 0):
                    return "definite"
            return None
        # singular semidefinite member: an exact root of det(A + tB)
        vals = []
        pts = [domain.convert(j) for j in range(d + 1)]
        for t in pts:
            vals.append(determinant(domain, self.pencil_member(domain, domain, first, second, t)))
        vand = [[t**k for k in range(d + 1)] + [v] for t, v in zip(pts, vals, strict=True)]
        R, _ = row_reduce(domain, vand, d + 1)
        coeffs = [row[-1] for row in R]
        for wider, t0 in self.real_roots(domain, coeffs):
            if abs(self.element_float(wider, t0) - tf) > 1e-6 * (1.0 + abs(tf)):
                continue
            candidate = self.pencil_member(domain, wider, first, second, t0)
            p, n = self.inertia(wider, candidate)
            if (p == 0 or n == 0) and p + n < d:
                return (wider, candidate)
        return None

    def low_rank_pencil_split(self, domain: Any, first: Any, second: Any) -> Any:
        d = len(first)
        first_float, second_float = self.to_float(domain, first), self.to_float(domain, second)
        scale = max(np.linalg.norm(first_float), np.linalg.norm(second_float))
        ts = [t.real for t in low_rank_parameters(first_float / scale, second_float / scale,
                                                  self.numeric.projections(d), 1e-7)
              if t.imag == 0.0]
        if not ts:
            return None
        left, right = self.projections(domain, d)
        first_small = multiply(domain, transposed(left), multiply(domain, first, right))
        second_small = multiply(domain, transposed(left), multiply(domain, second, right))
        cubic = pencil_cubic(first_small, second_small, domain.zero)
        for wider, t0 in self.real_roots(domain, cubic):
            tf = self.element_float(wider, t0)
            if not any(abs(tf - t) <= 1e-6 * (1.0 + abs(t)) for t in ts):
                continue
            member = self.pencil_member(domain, wider, first, second, t0)
            if self.rank(wider, member) > 2:
                continue
            p, n = self.inertia(wider, member)
            if p and n:
                return self.split_rank_two(wider, member)
            return (wider, [self.kernel(wider, member)])
        return None

    # --- Gröbner fallback ------------------------------------------------------
    def generators(self, size: int) -> tuple[Any, ...]:
        """The polynomial variables y0 … y(size−1)."""
        if size not in self._gens:
            self._gens[size] = tuple(self.sympy.symbols(f"y0:{size}"))
        return self._gens[size]

    def groebner_basis(self, domain: Any, forms: Sequence[Any], last: int) -> list[dict[Any, Any]]:
        d = len(forms[0])
        key = (domain, self.span_key(domain, forms), last)
        hit = _GROEBNER_CACHE.get(key)
        if hit is not None:
            return hit  # type: ignore[no-any-return]
        order = [j for j in range(d) if j != last] + [last]
        pos = {j: p for p, j in enumerate(order)}
        gens = self.generators(d)
        two = domain.convert(2)
        polys = []
        for form in forms:
            terms: dict[tuple[int, ...], Any] = {}
            for i, j in upper_pairs(d):
                if form[i][j]:
                    e = [0] * d
                    e[pos[i]] += 1
                    e[pos[j]] += 1
                    terms[tuple(e)] = form[i][j] if i == j else two * form[i][j]
            polys.append(self.sympy.Poly.from_dict(terms, *gens, domain=domain))
        G = self.sympy.groebner(polys, *gens, order="grevlex", domain=domain)
        out = []
        for g in G.polys:
            rep = g.rep.to_dict()
            lead = g.monoms(order="grevlex")[0]
            # back to original variable indices
            terms_o = {}
            for mon, c in rep.items():
                e = [0] * d
                for p, j in enumerate(order):
                    e[j] = mon[p]
                terms_o[tuple(e)] = (c if g.get_domain() == domain
                                     else domain.convert_from(c, g.get_domain()))
            e_lead = [0] * d
            for p, j in enumerate(order):
                e_lead[j] = lead[p]
            out.append({"terms": terms_o, "lead": tuple(e_lead)})
        if len(_GROEBNER_CACHE) >= _GROEBNER_CACHE_SIZE:
            _GROEBNER_CACHE.clear()
        _GROEBNER_CACHE[key] = out
        return out

    def saturation_split(self, domain: Any, basis: Any, forms: Sequence[Any]) -> Any:
        d = len(forms[0])
        if d < 2:
            return None
        G0 = self.groebner_basis(domain, forms, d - 1)
        pure = set()
        for g in G0:
            nz = [j for j, e in enumerate(g["lead"]) if e]
            if len(nz) == 1:
                pure.add(nz[0])
        if len(pure) == d:
            return "empty"  # the ideal contains a power of every variable
        half = domain.one / domain.convert(2)
        seen: set[Any] = set()
        for row in basis:  # saturate by each original coordinate h_j restricted to L
            p = next((i for i, a in enumerate(row) if a), None)
            if p is None:
                continue
            inv = domain.one / row[p]
            key = tuple(self.element_key(domain, a * inv) for a in row)
            if key in seen:
                continue
            seen.add(key)
            # z = T y with z_last = h_j; y = T^{-1} z
            T = [e for i, e in enumerate(identity_rows(domain, d)) if i != p] + [list(row)]
            Ti = inverse(domain, T)
            Fz = [restrict_form(domain, form, Ti) for form in forms]
            G = G0 if T == identity_rows(domain, d) else self.groebner_basis(domain, Fz, d - 1)
            lin: list[list[Any]] = []
            quad: list[list[list[Any]]] = []
            last = d - 1
            for g in G:
                terms = g["terms"]
                k = min(mon[last] for mon in terms)
                if k == 0:
                    continue
                deg = sum(next(iter(terms))) - k
                if deg == 1:
                    a = [domain.zero] * d
                    for mon, c in terms.items():
                        e = list(mon)
                        e[last] -= k
                        a[e.index(1)] = c
                    lin.append(multiply(domain, [a], T)[0])
                elif deg == 2:
                    Q = [[domain.zero] * d for _ in range(d)]
                    for mon, c in terms.items():
                        e = list(mon)
                        e[last] -= k
                        i, j = [v for v in range(d) for _ in range(e[v])]
                        if i == j:
                            Q[i][i] = c
                        else:
                            Q[i][j] = c * half
                            Q[j][i] = c * half
                    quad.append(restrict_form(domain, Q, T))
            split = saturation_branches(self, domain, d, [list(row)], forms, lin, quad)
            if split is not None:
                return split
        return None

    # --- output --------------------------------------------------------------
    def extend(self, raw: RawComponent, domain: Any, kernel_basis: Any) -> RawComponent:
        wider = raw.domain
        kernel_basis = self.convert(domain, wider, kernel_basis)
        basis = [ra + rb for ra, rb in zip(raw.basis, kernel_basis, strict=True)]
        k = len(kernel_basis[0])
        forms = tuple(
            [row + [wider.zero] * k for row in form]
            + [[wider.zero] * (len(form) + k) for _ in range(k)]
            for form in raw.forms
        )
        return RawComponent(raw.kind, wider, basis, forms)


def backend_for(exact: bool, tol: float) -> QuadricBackend:
    """The arithmetic of a decomposition: the one place that builds a back end.

    Parameters
    ----------
    exact : bool
        Exact arithmetic in real number fields (needs sympy) or floating point.
    tol : float
        Numeric mode: eigenvalues, singular values and norms ≤ tol count as zero.

    Returns
    -------
    QuadricBackend
        A fresh back end (each keeps its own caches of projections and square roots).

    Raises
    ------
    MissingDependencyError
        For exact arithmetic without sympy.
    """
    return _ExactBackend() if exact else _NumericBackend(tol)
