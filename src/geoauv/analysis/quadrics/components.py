"""Components of a real quadratic cone: their canonical form, points and text."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg as sla
from scipy.optimize import least_squares

from ...errors import InfeasibleError, InputError
from .exact_algebra import upper_pairs
from .numeric_algebra import FloatArray, random_orthonormal

__all__ = [
    "ConeComponent",
    "free_rows",
    "jacobian_dimension",
    "reduce_basis",
    "sample_quadric",
    "sample_variety",
    "solve_on_sphere",
    "variety_points",
]

# names of the parameters of a parametrisation
_PARAMS = "abcdefgh"


def free_rows(basis: FloatArray) -> tuple[int, ...] | None:
    """Rows of ``basis`` that form the identity (a reduced basis), or None."""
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
    """Reduced basis ``basis @ G`` (identity on the returned rows), G and those rows."""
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
    """

    kind: str
    basis: FloatArray
    forms: tuple[FloatArray, ...]
    dimension: int
    exact: bool
    basis_exact: Any = None
    forms_exact: tuple[Any, ...] = ()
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
    def ambient_dimension(self) -> int:
        """m, the number of original variables."""
        return int(self.basis.shape[0])

    @property
    def free(self) -> tuple[int, ...]:
        """Indices of the original variables that serve as coordinates y of L."""
        return self._free

    # --- points --------------------------------------------------------------
    def sample(self, rng: np.random.Generator) -> FloatArray:
        """A random nonzero real point h (m,) of the component, of unit norm."""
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
        """max(distance of h/|h| to L, |yᵀ F y| of the unit-normalised forms F)."""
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
        """True when h lies on the component, relative to |h| (h = 0 is contained)."""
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
        """
        nm = self._symbols(names)
        eqs = self._linear_equations(nm)
        return eqs + self._quadratic_texts([nm[f] for f in self._free])

    def parametrization(self, names: Sequence[str]) -> str:
        """E.g. ``"h = a*(1, 0, 0, 0) + b*(0, 0, 1, 0)"`` (with the quadratic
        conditions on the parameters for quadric and variety components)."""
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


def sample_quadric(form: FloatArray, rng: np.random.Generator) -> FloatArray:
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
    max residual)."""
    n = z0.shape[0]
    nres = len(forms) + 1
    pad = max(0, n - nres)

    def fun(z: FloatArray) -> FloatArray:
        r = [float(z @ form @ z) for form in forms] + [float(z @ z) - 1.0]
        return np.array(r + [0.0] * pad)

    def jac(z: FloatArray) -> FloatArray:
        rows = [2.0 * form @ z for form in forms] + [2.0 * z] + [np.zeros(n)] * pad
        return np.array(rows)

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
    d = forms[0].shape[0]
    best = 0
    for z in pts:
        J = np.array([form @ z for form in forms])
        s = np.linalg.svd(J, compute_uv=False)
        best = max(best, int(np.sum(s > 1e-7 * max(1.0, float(s[0])))))
    return d - best


