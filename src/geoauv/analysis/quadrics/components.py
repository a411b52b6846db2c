"""Components of a real quadratic cone: their canonical form, points and text."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import InputError
from ._exact_algebra import upper_pairs
from ._numeric_algebra import FloatArray
from ._sampling import free_rows, reduce_basis, sample_quadric, sample_variety

__all__ = ["ConeComponent"]

# names of the parameters of a parametrisation
_PARAMS = "abcdefgh"


def _fmt(c: float) -> str:
    return f"{c:.6g}"


def _num_poly(terms: list[tuple[float, str]]) -> str:
    big = max((abs(c) for c, _ in terms), default=0.0)
    parts: list[str] = []
    for c, mon in terms:
        if abs(c) <= 1e-12 * big:
            continue
        mag = abs(c)
        coef = "" if abs(mag - 1.0) < 5e-7 else _fmt(mag) + "*"
        if not parts:
            parts.append(("-" if c < 0 else "") + coef + mon)
        else:
            parts.append((" - " if c < 0 else " + ") + coef + mon)
    return "".join(parts) if parts else "0"


@dataclass(frozen=True)
class ConeComponent:
    """One irreducible piece of the real cone Z.

    Attributes
    ----------
    kind : ``"linear"`` (a linear subspace), ``"quadric"`` (an irreducible quadric cone
        with real points inside a subspace) or ``"variety"`` (the real points of
        several quadrics inside a subspace that could not be split further).
    basis : float array (m, d). Its columns span the subspace L the component lies
        in; it is in reduced form: the rows ``free`` are the identity, so the
        coordinates y (h = basis @ y) are the original variables h[free].
    forms : tuple of float arrays (d, d), symmetric: the quadratic forms yᵀ F y = 0
        that cut the component out of L (empty for ``"linear"``).
    dimension : real dimension of the cone (d for linear, d − 1 for a quadric,
        d − rank of the Jacobian at sample points for a variety).
    exact : True when computed in exact arithmetic; then ``basis_exact`` (sympy
        Matrix (m, d)) and ``forms_exact`` (sympy Matrices (d, d)) hold the exact data.
    orbit : for a real line split off a finite set of lines conjugate over a number
        field (exact mode), the set's exact description
        (:class:`~geoauv.analysis.quadrics._orbits.LineOrbit`; ``basis_exact`` is then
        None); else None.
    """

    kind: str
    basis: FloatArray
    forms: tuple[FloatArray, ...]
    dimension: int
    exact: bool
    basis_exact: Any = None
    forms_exact: tuple[Any, ...] = ()
    orbit: Any = None
    _orthonormal: FloatArray = field(init=False, repr=False, compare=False)
    _orthonormal_forms: tuple[FloatArray, ...] = field(init=False, repr=False, compare=False)
    _free: tuple[int, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        B = np.asarray(self.basis, dtype=float)
        object.__setattr__(self, "basis", B)
        Q, R = np.linalg.qr(B)
        Rinv = np.linalg.inv(R)
        qforms = []
        for form in self.forms:
            Fo = Rinv.T @ np.asarray(form, dtype=float) @ Rinv
            Fo = (Fo + Fo.T) / 2
            qforms.append(Fo / max(np.linalg.norm(Fo), 1e-300))
        object.__setattr__(self, "_orthonormal", Q)
        object.__setattr__(self, "_orthonormal_forms", tuple(qforms))
        free = free_rows(B)
        if free is None:
            free = reduce_basis(B)[2]
        object.__setattr__(self, "_free", free)

    @property
    def orthonormal_basis(self) -> FloatArray:
        """(m, d) orthonormal basis Q of the component's subspace L."""
        return self._orthonormal

    @property
    def orthonormal_forms(self) -> tuple[FloatArray, ...]:
        """The forms in the coordinates of :attr:`orthonormal_basis`, unit Frobenius
        norm."""
        return self._orthonormal_forms

    @property
    def ambient_dimension(self) -> int:
        """m, the number of original variables."""
        return int(self.basis.shape[0])

    @property
    def free(self) -> tuple[int, ...]:
        """Indices of the original variables that serve as coordinates y of L."""
        return self._free

    # --- points --------------------------------------------------------------
    def sample(self, rng: np.random.Generator) -> FloatArray:
        """A random nonzero real point of the component, of unit norm.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of randomness.

        Returns
        -------
        ndarray (m,)
            The point h.

        Raises
        ------
        InfeasibleError
            When no real point of a quadric or variety is found.
        """
        Q = self._orthonormal
        d = Q.shape[1]
        z: FloatArray
        if self.kind == "linear":
            z = np.asarray(rng.standard_normal(d), dtype=float)
        elif self.kind == "quadric":
            z = sample_quadric(self._orthonormal_forms[0], rng)
        else:
            z = sample_variety(self._orthonormal_forms, self.dimension, rng)
        h = Q @ z
        return np.asarray(h / np.linalg.norm(h), dtype=float)

    def residual(self, h: Any) -> float:
        """How far a point is from the component.

        Parameters
        ----------
        h : array_like (m,)
            The point.

        Returns
        -------
        float
            max(distance of h/|h| to L, |yᵀ F y| of the unit-normalised forms F);
            0 for h = 0.
        """
        h = np.asarray(h, dtype=float).reshape(-1)
        n = float(np.linalg.norm(h))
        if n == 0.0:
            return 0.0
        h = h / n
        z = self._orthonormal.T @ h
        res = float(np.linalg.norm(h - self._orthonormal @ z))
        for form in self._orthonormal_forms:
            res = max(res, abs(float(z @ form @ z)))
        return res

    def contains(self, h: Any, tol: float = 1e-9) -> bool:
        """Whether a point lies on the component, relative to its norm.

        Parameters
        ----------
        h : array_like (m,)
            The point (h = 0 is contained).
        tol : float
            Largest :meth:`residual` accepted.

        Returns
        -------
        bool
        """
        return self.residual(h) <= tol

    # --- text ----------------------------------------------------------------
    def _symbols(self, names: Sequence[str]) -> list[str]:
        names = list(names)
        if len(names) != self.ambient_dimension:
            raise InputError(
                f"names: expected {self.ambient_dimension} variable names, found {len(names)}"
            )
        return names

    def _linear_equations(self, names: list[str]) -> list[str]:
        free = self._free
        out = []
        if self.exact and self.basis_exact is not None:
            import sympy as sp

            syms = [sp.Symbol(n) for n in names]
            for j in range(len(names)):
                if j in free:
                    continue
                expr = syms[j] - sum(
                    (self.basis_exact[j, i] * syms[f] for i, f in enumerate(free)),
                    sp.Integer(0),
                )
                out.append(_sym_eq(expr))
            return out
        for j in range(len(names)):
            if j in free:
                continue
            terms = [(1.0, names[j])] + [
                (-float(self.basis[j, i]), names[f]) for i, f in enumerate(free)
            ]
            out.append(_num_poly(terms) + " = 0")
        return out

    def _quadratic_texts(self, syms: Sequence[str]) -> list[str]:
        d = len(syms)
        out = []
        if self.exact and self.forms_exact:
            import sympy as sp

            s = [sp.Symbol(n) for n in syms]
            for form in self.forms_exact:
                expr = sp.expand(sum((form[i, j] * s[i] * s[j] for i in range(d)
                                      for j in range(d)), sp.Integer(0)))
                out.append(_sym_eq(expr))
            return out
        for form in self.forms:
            terms = []
            for i, j in upper_pairs(d):
                c = float(form[i, j]) if i == j else 2.0 * float(form[i, j])
                mon = f"{syms[i]}^2" if i == j else f"{syms[i]}*{syms[j]}"
                terms.append((c, mon))
            out.append(_num_poly(terms) + " = 0")
        return out

    def equations(self, names: Sequence[str]) -> list[str]:
        """Defining equations in the original variables ``names`` (m strings).

        Linear equations of L come first (solved for the non-free variables), then
        the quadratic equations written in the free variables.  Exact mode prints
        rationals and square roots, numeric mode 6 significant digits.

        Parameters
        ----------
        names : sequence of m str
            Names of the original variables.

        Returns
        -------
        list of str
            Equations such as ``"h2 - 2*h1 = 0"``.
        """
        nm = self._symbols(names)
        eqs = self._linear_equations(nm)
        return eqs + self._quadratic_texts([nm[f] for f in self._free])

    def parametrization(self, names: Sequence[str]) -> str:
        """A readable parametrisation of the component.

        Parameters
        ----------
        names : sequence of m str
            Names of the original variables.

        Returns
        -------
        str
            E.g. ``"(h1, h2) = a*(1, 0) + b*(0, 1)"``, with the quadratic conditions on
            the parameters for quadric and variety components.
        """
        nm = self._symbols(names)
        d = self.basis.shape[1]
        params = list(_PARAMS[:d]) if d <= len(_PARAMS) else [f"t{i + 1}" for i in range(d)]
        vecs = []
        for i in range(d):
            if self.exact and self.basis_exact is not None:
                col = [str(self.basis_exact[j, i]) for j in range(len(nm))]
            else:
                col = [_fmt(float(x)) if x != 0 else "0" for x in self.basis[:, i]]
            vecs.append(f"{params[i]}*({', '.join(col)})")
        lhs = "(" + ", ".join(nm) + ")" if len(nm) > 1 else nm[0]
        text = f"{lhs} = " + " + ".join(vecs)
        if self.kind != "linear":
            text += " with " + ", ".join(self._quadratic_texts(params))
        return text


def _sym_eq(expr: Any) -> str:
    import sympy as sp

    expr = sp.expand(expr)
    if expr == 0:
        return "0 = 0"
    _, prim = expr.as_content_primitive()
    prim = sp.expand(prim)
    if prim.could_extract_minus_sign():
        prim = -prim
    return f"{sp.sstr(prim)} = 0"

