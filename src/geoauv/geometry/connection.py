"""The Levi-Civita connection of a left-invariant metric on SE(3), and its modification
by drag (seed §2.4, Eqs. 2.50, 2.81–2.85, 2.90; Table 4; Proposition 5.1).

One definition, two arithmetics: every function works component-wise, so the same code
evaluates on numpy arrays (shape (…, 6), floats) and on sympy matrices (6×1, exact
rationals or symbols).  For left-invariant vector fields X, Y (constant body twists)
and a constant metric G, Koszul's formula gives

.. math::

    \\nabla_X Y = \\tfrac12\\big([X, Y] - G^{-1}(\\mathrm{ad}_X^T G Y + \\mathrm{ad}_Y^T G X)\\big),

with the bracket of seed Eq. 5.10 (docs/conventions.md).  The symmetric product is
⟨X : Y⟩ = ∇_X Y + ∇_Y X = −G⁻¹(ad_Xᵀ G Y + ad_Yᵀ G X), and the geodesic spray's
acceleration is ξ̇ = −∇_ξ ξ = G⁻¹ ad_ξᵀ G ξ, the force-free case of
:func:`geoauv.dynamics.body_acceleration`.

Drag.  Quadratic drag D_i ξ_i|ξ_i| along a curve whose twist keeps the signs s_i of its
components is the symmetric (1, 2)-tensor Δ_s(X, Y) = G⁻¹ diag(s ∘ D)(X ∘ Y) evaluated
on (γ', γ'), so ∇̃ = ∇ + Δ_s absorbs it (Eq. 2.85; the seed takes s = +1, Remark 2.3).
With a diagonal metric, Δ(X_i, X_i) = (D_i / G_ii) X_i: this is Table 4's diagonal;
Eq. 2.85 and Proposition 5.1 print it as −(D_i/G_ii) X_i (see docs/thesis-errata.md).
Linear damping is of degree one in the velocity and is not a connection; it is kept as
the separate term G⁻¹ D_L ξ in :func:`geodesic_spray`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from . import se3

__all__ = [
    "Metric",
    "bracket",
    "coadjoint",
    "covariant_derivative",
    "symmetric_product",
    "drag_tensor",
    "modified_covariant_derivative",
    "geodesic_spray",
    "connection_table",
]


def _is_symbolic(x: Any) -> bool:
    return type(x).__module__.startswith("sympy")


def _comps(x: Any) -> list[Any]:
    """The six components of a twist (numpy (…, 6) or sympy 6×1/1×6 or a sequence)."""
    if isinstance(x, np.ndarray):
        return [x[..., i] for i in range(6)]
    return [x[i] for i in range(6)]


def _assemble(comps: Sequence[Any], symbolic: bool) -> Any:
    if symbolic:
        import sympy

        return sympy.Matrix(list(comps))
    return np.stack([np.asarray(c, dtype=float) for c in comps], axis=-1)


def _symbolic_any(*xs: Any) -> bool:
    return any(_is_symbolic(x) for x in xs)


class Metric:
    """A constant kinetic-energy metric G (6×6 SPD), numeric or exact.

    ``matrix`` is a numpy (6, 6) array or a sympy 6×6 Matrix (rationals, algebraic
    numbers or symbols).  ``apply(v)`` = G v, ``solve(w)`` = G⁻¹ w, component-wise on
    twists of either kind.
    """

    def __init__(self, matrix: Any) -> None:
        self.symbolic = _is_symbolic(matrix)
        if self.symbolic:
            import sympy

            self.matrix = sympy.Matrix(matrix)
            self._inverse = self.matrix.inv()
        else:
            self.matrix = np.asarray(matrix, dtype=float)
            if self.matrix.shape != (6, 6):
                raise InputError(f"metric: expected a (6, 6) matrix, found {self.matrix.shape}")
            self._inverse = np.linalg.inv(self.matrix)

    def _mul(self, m: Any, v: Any) -> Any:
        if self.symbolic or _is_symbolic(v):
            import sympy

            return sympy.Matrix(m) * sympy.Matrix(_comps(v))
        return np.einsum("ij,...j->...i", m, v)

    def apply(self, v: Any) -> Any:
        """G v."""
        return self._mul(self.matrix, v)

    def solve(self, w: Any) -> Any:
        """G⁻¹ w."""
        return self._mul(self._inverse, w)


def _as_metric(metric: Any) -> Metric:
    return metric if isinstance(metric, Metric) else Metric(metric)


def bracket(x: Any, y: Any) -> Any:
    """[x, y] = ad_x y = (Ω_x × ν_y − Ω_y × ν_x, Ω_x × Ω_y) (seed Eq. 5.10)."""
    if not _symbolic_any(x, y):
        return se3.bracket(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    a, b = _comps(x), _comps(y)
    nx, ox, ny, oy = a[:3], a[3:], b[:3], b[3:]
    lin = [c1 - c2 for c1, c2 in zip(_cross(ox, ny), _cross(oy, nx), strict=True)]
    return _assemble(lin + _cross(ox, oy), _symbolic_any(x, y))


def coadjoint(x: Any, mu: Any) -> Any:
    """ad_xᵀ μ = (P × Ω, P × ν + Π × Ω) for x = (ν, Ω), μ = (P, Π) (seed Eqs. 2.41–2.42)."""
    if not _symbolic_any(x, mu):
        return se3.coadjoint(np.asarray(x, dtype=float), np.asarray(mu, dtype=float))
    a, m = _comps(x), _comps(mu)
    nu, om, p, pi = a[:3], a[3:], m[:3], m[3:]
    ang = [c1 + c2 for c1, c2 in zip(_cross(p, nu), _cross(pi, om), strict=True)]
    return _assemble(_cross(p, om) + ang, _symbolic_any(x, mu))


def _cross(a: Sequence[Any], b: Sequence[Any]) -> list[Any]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _add(*terms: Any) -> Any:
    comps = [_comps(t) for t in terms]
    out = [sum(c[i] for c in comps) for i in range(6)]
    return _assemble(out, _symbolic_any(*terms))


def _scale(c: Any, x: Any) -> Any:
    return _assemble([c * v for v in _comps(x)], _symbolic_any(c, x))


def symmetric_product(metric: Any, x: Any, y: Any) -> Any:
    """⟨X : Y⟩ = ∇_X Y + ∇_Y X = −G⁻¹(ad_Xᵀ G Y + ad_Yᵀ G X) for left-invariant X, Y."""
    g = _as_metric(metric)
    return _scale(-1, g.solve(_add(coadjoint(x, g.apply(y)), coadjoint(y, g.apply(x)))))


def covariant_derivative(metric: Any, x: Any, y: Any) -> Any:
    """∇_X Y of the Levi-Civita connection of G, for left-invariant X, Y (Koszul)."""
    return _scale(sympy_half() if _symbolic_any(metric, x, y) else 0.5,
                  _add(bracket(x, y), symmetric_product(metric, x, y)))


def sympy_half() -> Any:
    import sympy

    return sympy.Rational(1, 2)


def drag_tensor(metric: Any, drag: Any, x: Any, y: Any, signs: Any = None) -> Any:
    """Δ_s(X, Y) = G⁻¹ diag(s ∘ D)(X ∘ Y): the drag part of the modified connection.

    drag : (6,) per-axis quadratic coefficients D_i.  signs : (6,) of ±1 (default +1,
    the seed's assumption ν|ν| = ν², Remark 2.3).
    """
    g = _as_metric(metric)
    d, a, b = list(drag), _comps(x), _comps(y)
    s = [1] * 6 if signs is None else list(signs)
    return g.solve(_assemble([s[i] * d[i] * a[i] * b[i] for i in range(6)],
                             _symbolic_any(metric, x, y) or any(_is_symbolic(v) for v in d)))


def modified_covariant_derivative(metric: Any, drag: Any, x: Any, y: Any,
                                  signs: Any = None) -> Any:
    """∇̃_X Y = ∇_X Y + Δ_s(X, Y) (seed Eqs. 2.81, 2.85; Proposition 5.1)."""
    return _add(covariant_derivative(metric, x, y), drag_tensor(metric, drag, x, y, signs))


def geodesic_spray(metric: Any, twist: Any, drag: Any = None, linear_damping: Any = None
                   ) -> Any:
    """Body acceleration of a force-free motion, ξ̇ = −∇_ξ ξ − G⁻¹(D_Q(ξ) + D_L ξ)
    (the velocity part of seed Eq. 2.90's spray), with the true ξ|ξ| drag."""
    g = _as_metric(metric)
    out = _scale(-1, covariant_derivative(g, twist, twist))
    comps = _comps(twist)
    if drag is not None:
        d = list(drag)
        absf = (lambda v: abs(v)) if _is_symbolic(twist) else np.abs
        q = _assemble([d[i] * comps[i] * absf(comps[i]) for i in range(6)], g.symbolic)
        out = _add(out, _scale(-1, g.solve(q)))
    if linear_damping is not None:
        out = _add(out, _scale(-1, g.solve(g._mul(linear_damping, twist))))
    return out


def connection_table(metric: Any, drag: Any = None, signs: Any = None) -> list[list[Any]]:
    """The 6×6 table T[i][j] = ∇̃_{X_i} X_j in the basis X_1..X_6 (seed Table 4).

    Without ``drag`` this is the Levi-Civita table.  Entries are numpy (6,) arrays or
    sympy 6×1 matrices, like the metric.
    """
    g = _as_metric(metric)
    if g.symbolic:
        import sympy

        basis = [sympy.Matrix([1 if k == i else 0 for k in range(6)]) for i in range(6)]
    else:
        basis = list(np.eye(6))
    table = []
    for i in range(6):
        row = []
        for j in range(6):
            if drag is None:
                row.append(covariant_derivative(g, basis[i], basis[j]))
            else:
                row.append(modified_covariant_derivative(g, drag, basis[i], basis[j], signs))
        table.append(row)
    return table
