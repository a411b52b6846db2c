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

from typing import Any

import numpy as np

from ..errors import InputError
from .arithmetic import any_exact, assemble_twist, is_exact, twist_components
from .se3 import bracket, coadjoint

__all__ = [
    "Metric",
    "bracket",
    "coadjoint",
    "covariant_derivative",
    "symmetric_product",
    "drag_tensor",
    "modified_covariant_derivative",
    "steady_motion_wrench",
    "geodesic_spray",
    "connection_table",
]


class Metric:
    """A constant kinetic-energy metric G (6×6 SPD), numeric or exact.

    ``matrix`` is a numpy (6, 6) array or a sympy 6×6 Matrix (rationals, algebraic
    numbers or symbols).  ``apply(v)`` = G v, ``solve(w)`` = G⁻¹ w, component-wise on
    twists of either kind.

    Parameters
    ----------
    matrix : array_like (6, 6) or sympy.Matrix (6, 6)
        The metric G.

    Raises
    ------
    InputError
        When a numeric matrix is not (6, 6).
    """

    def __init__(self, matrix: Any) -> None:
        self.exact = is_exact(matrix)
        if self.exact:
            import sympy

            self.matrix = sympy.Matrix(matrix)
            self._inverse = self.matrix.inv()
        else:
            self.matrix = np.asarray(matrix, dtype=float)
            if self.matrix.shape != (6, 6):
                raise InputError(f"metric: expected a (6, 6) matrix, found {self.matrix.shape}")
            self._inverse = np.linalg.inv(self.matrix)

    @property
    def symbolic(self) -> bool:
        """Alias of :attr:`exact` (sympy arithmetic)."""
        return self.exact

    def multiply(self, matrix: Any, v: Any) -> Any:
        """A 6×6 matrix times a twist of either arithmetic.

        Parameters
        ----------
        matrix : ndarray (6, 6) or sympy.Matrix (6, 6)
            The matrix.
        v : ndarray (..., 6) or sympy 6×1 Matrix
            The twist.

        Returns
        -------
        ndarray (..., 6) or sympy.Matrix (6, 1)
            ``matrix @ v``, exact when the metric or ``v`` is.
        """
        if self.exact or is_exact(v):
            import sympy

            return sympy.Matrix(matrix) * sympy.Matrix(twist_components(v))
        return np.einsum("ij,...j->...i", matrix, v)

    def apply(self, v: Any) -> Any:
        """G v.

        Parameters
        ----------
        v : ndarray (..., 6) or sympy 6×1 Matrix
            A twist.

        Returns
        -------
        ndarray (..., 6) or sympy.Matrix (6, 1)
            The momentum G v.
        """
        return self.multiply(self.matrix, v)

    def solve(self, w: Any) -> Any:
        """G⁻¹ w.

        Parameters
        ----------
        w : ndarray (..., 6) or sympy 6×1 Matrix
            A wrench or momentum.

        Returns
        -------
        ndarray (..., 6) or sympy.Matrix (6, 1)
            The twist G⁻¹ w.
        """
        return self.multiply(self._inverse, w)


def _as_metric(metric: Any) -> Metric:
    return metric if isinstance(metric, Metric) else Metric(metric)


def _add(*terms: Any) -> Any:
    comps = [twist_components(t) for t in terms]
    out = [sum(c[i] for c in comps) for i in range(6)]
    return assemble_twist(out, any_exact(*terms))


def _scale(c: Any, x: Any) -> Any:
    return assemble_twist([c * v for v in twist_components(x)], any_exact(c, x))


def _half(exact: bool) -> Any:
    if exact:
        import sympy

        return sympy.Rational(1, 2)
    return 0.5


def symmetric_product(metric: Any, x: Any, y: Any) -> Any:
    """⟨X : Y⟩ = ∇_X Y + ∇_Y X = −G⁻¹(ad_Xᵀ G Y + ad_Yᵀ G X) for left-invariant X, Y.

    Parameters
    ----------
    metric : ndarray (6, 6), sympy.Matrix (6, 6) or Metric
        The kinetic-energy metric G.
    x, y : ndarray (..., 6) or sympy 6×1 Matrix
        Body twists.

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        The symmetric product, exact when any operand is.
    """
    g = _as_metric(metric)
    return _scale(-1, g.solve(_add(coadjoint(x, g.apply(y)), coadjoint(y, g.apply(x)))))


def covariant_derivative(metric: Any, x: Any, y: Any) -> Any:
    """∇_X Y of the Levi-Civita connection of G, for left-invariant X, Y (Koszul).

    Parameters
    ----------
    metric, x, y
        As for :func:`symmetric_product`.

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        ½([X, Y] + ⟨X : Y⟩), exact when any operand is.
    """
    exact = any_exact(metric.matrix if isinstance(metric, Metric) else metric, x, y)
    return _scale(_half(exact), _add(bracket(x, y), symmetric_product(metric, x, y)))


def drag_tensor(metric: Any, drag: Any, x: Any, y: Any, signs: Any = None) -> Any:
    """Δ_s(X, Y) = G⁻¹ diag(s ∘ D)(X ∘ Y): the drag part of the modified connection.

    Parameters
    ----------
    metric : ndarray (6, 6), sympy.Matrix (6, 6) or Metric
        The kinetic-energy metric G.
    drag : sequence of 6
        Per-axis quadratic drag coefficients D_i.
    x, y : ndarray (..., 6) or sympy 6×1 Matrix
        Body twists.
    signs : sequence or array (..., 6) of ±1, optional
        The signs s of the twist's components along the curve (default +1, the seed's
        assumption ν|ν| = ν², Remark 2.3).

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        Δ_s(X, Y).
    """
    g = _as_metric(metric)
    d, a, b = twist_components(drag), twist_components(x), twist_components(y)
    s = [1] * 6 if signs is None else twist_components(signs)
    exact = any_exact(g.matrix, x, y) or any(is_exact(v) for v in d)
    return g.solve(assemble_twist([s[i] * d[i] * a[i] * b[i] for i in range(6)], exact))


def modified_covariant_derivative(metric: Any, drag: Any, x: Any, y: Any,
                                  signs: Any = None) -> Any:
    """∇̃_X Y = ∇_X Y + Δ_s(X, Y) (seed Eqs. 2.81, 2.85; Proposition 5.1).

    Parameters
    ----------
    metric, drag, x, y, signs
        As for :func:`drag_tensor`.

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        ∇̃_X Y.
    """
    return _add(covariant_derivative(metric, x, y), drag_tensor(metric, drag, x, y, signs))


def steady_motion_wrench(metric: Any, twist: Any, other: Any = None, *, drag: Any = None,
                         signs: Any = None) -> Any:
    """The wrench that holds a constant body twist: σ(V) = G ∇_V V + D∘V∘|V|.

    Along a kinematic motion γ(t) = g0·exp(s(t) V) the control wrench is
    σ = G V s̈ + (G ∇_V V + D_Q(V)) ṡ² + D_L V ṡ (seed Eqs. 4.10, 5.44, without the
    potential forces); this is the coefficient of ṡ², with G ∇_V V = −ad_Vᵀ G V (seed
    Eqs. 2.41–2.42) — the steady-motion wrench of the one model
    (:func:`geoauv.dynamics.inverse_dynamics` at constant twist, W = B, CG = CB, no
    linear damping).  It is G ∇̃_V V of the drag-modified connection (Eq. 2.85).  The
    decoupling condition (Corollary 4.1) asks it to lie in the input span; the
    decoupling analysis and the planner use this function for it.

    Given ``other`` = W, the symmetric bilinear form whose diagonal is σ:
    σ_s(V, W) = −½(ad_Vᵀ G W + ad_Wᵀ G V) + diag(s∘D)(V∘W).

    Parameters
    ----------
    metric : ndarray (6, 6), sympy.Matrix (6, 6) or Metric
        The kinetic-energy metric G.
    twist : ndarray (..., 6) or sympy 6×1 Matrix
        The body twist V.
    other : ndarray (..., 6) or sympy 6×1 Matrix, optional
        A second twist W (polarised form); default V itself.
    drag : sequence of 6, optional
        Quadratic drag coefficients D_i (default none: the ideal fluid).
    signs : sequence or array (..., 6) of ±1, optional
        Signs s for the drag term.  Default: the true V|V| for σ(V), +1 for σ(V, W).

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        The body wrench (N, N·m per unit ṡ²), exact when any operand is.
    """
    matrix = metric.matrix if isinstance(metric, Metric) else metric
    y = twist if other is None else other
    if any_exact(matrix, twist, y) or (drag is not None and any(
            is_exact(v) for v in twist_components(drag))):
        import sympy

        def as_matrix(value: Any) -> Any:
            if isinstance(value, sympy.MatrixBase):
                return value
            return sympy.Matrix(twist_components(value))

        gm = matrix if isinstance(matrix, sympy.MatrixBase) else sympy.Matrix(matrix)
        vx = as_matrix(twist)
        vy = vx if other is None else as_matrix(y)
        if other is None:
            out = -coadjoint(vx, gm * vx)
        else:
            out = -sympy.Rational(1, 2) * (coadjoint(vx, gm * vy) + coadjoint(vy, gm * vx))
        if drag is not None:
            d = twist_components(drag)
            if signs is None and other is None:
                extra = [d[i] * vx[i] * abs(vx[i]) for i in range(6)]
            else:
                s = [1] * 6 if signs is None else twist_components(signs)
                extra = [s[i] * d[i] * vx[i] * vy[i] for i in range(6)]
            out = out + sympy.Matrix(extra)
        return out
    gm = np.asarray(matrix, dtype=float)
    vx = np.asarray(twist, dtype=float)

    def times_g(v: Any) -> Any:
        return gm @ v if v.ndim == 1 else np.einsum("ij,...j->...i", gm, v)

    if other is None:
        out = -coadjoint(vx, times_g(vx))
        vy = vx
    else:
        vy = np.asarray(other, dtype=float)
        out = -0.5 * (coadjoint(vx, times_g(vy)) + coadjoint(vy, times_g(vx)))
    if drag is not None:
        coefficients = np.asarray(drag, dtype=float)
        if signs is None and other is None:
            out = out + coefficients * vx * np.abs(vx)
        else:
            sign = 1.0 if signs is None else np.asarray(signs, dtype=float)
            out = out + sign * coefficients * vx * vy
    return out


def geodesic_spray(metric: Any, twist: Any, drag: Any = None, linear_damping: Any = None
                   ) -> Any:
    """Body acceleration of a force-free motion (the velocity part of seed Eq. 2.90's
    spray), with the true ξ|ξ| drag.

    ξ̇ = −G⁻¹(σ(ξ) + D_L ξ), σ the steady-motion wrench (:func:`steady_motion_wrench`,
    i.e. −ad_ξᵀ G ξ + D∘ξ∘|ξ|): with D_L = 0 this is −∇̃_ξ ξ of the modified connection
    with the twist's own signs.  It equals :func:`geoauv.dynamics.body_acceleration`
    without control, with W = B and CG = CB (tests/test_connection.py checks it); the
    dynamics package sits above geometry in the layer order, so the spray is written
    with the connection's terms rather than by calling it.

    Parameters
    ----------
    metric : ndarray (6, 6), sympy.Matrix (6, 6) or Metric
        The kinetic-energy metric G.
    twist : ndarray (..., 6) or sympy 6×1 Matrix
        The body twist ξ.
    drag : sequence of 6, optional
        Quadratic drag coefficients D_i.
    linear_damping : ndarray (6, 6) or sympy.Matrix (6, 6), optional
        Linear damping D_L.

    Returns
    -------
    ndarray (..., 6) or sympy.Matrix (6, 1)
        ξ̇ (m/s², rad/s²).
    """
    g = _as_metric(metric)
    wrench = steady_motion_wrench(g, twist, drag=drag)
    if linear_damping is not None:
        wrench = _add(wrench, g.multiply(linear_damping, twist))
    return _scale(-1, g.solve(wrench))


def connection_table(metric: Any, drag: Any = None, signs: Any = None) -> list[list[Any]]:
    """The 6×6 table T[i][j] = ∇̃_{X_i} X_j in the basis X_1..X_6 (seed Table 4).

    Parameters
    ----------
    metric : ndarray (6, 6), sympy.Matrix (6, 6) or Metric
        The kinetic-energy metric G.
    drag : sequence of 6, optional
        Quadratic drag coefficients; without it this is the Levi-Civita table.
    signs : sequence of 6 of ±1, optional
        Signs of the drag term (see :func:`drag_tensor`).

    Returns
    -------
    list of 6 lists of 6
        Entries are numpy (6,) arrays or sympy 6×1 matrices, like the metric.
    """
    g = _as_metric(metric)
    if g.exact:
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
