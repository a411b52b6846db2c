"""Real lines of an exact variety component that is a finite set of lines.

The exact back end adjoins only square roots, so a set of lines conjugate over a cubic
(or higher) number field stays one ``"variety"`` piece: irreducible over the field, but
a union of separate real lines.  :func:`split_lines` finds them from the exact ideal:
a rational univariate description (:func:`~._ideals.shape_position`) proves that the
complex lines are exactly the roots of an eliminant p, the real ones those of its real
roots (isolated exactly), and each real line is then evaluated to 30 digits.  The
:class:`LineOrbit` keeps that description, so the lines stay exact data
(a certificate re-checks them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._ideals import make_ring, quadric_poly, shape_position
from ._numeric_algebra import FloatArray

__all__ = ["LineOrbit", "split_lines"]


@dataclass(frozen=True)
class LineOrbit:
    """The exact description of the real lines of a finite set of lines.

    basis_exact : sympy Matrix (m, d), the subspace the lines lie in; forms_exact : the
    (d, d) sympy forms whose common zeros (in the coordinates y of that subspace) are
    the lines — the ideal of the orbit.  coordinates : (d, d) integer rows M (z = M y);
    eliminant : coefficients (low to high) of p with the lines y = M⁻¹(1, g_1(α), …,
    g_{d−2}(α), α), p(α) = 0; parametrisation : the coefficient lists of the g_k;
    intervals : isolating intervals (a, b) of the real roots of p, increasing.
    """

    basis_exact: Any
    forms_exact: tuple[Any, ...]
    coordinates: tuple[tuple[int, ...], ...]
    eliminant: tuple[Any, ...]
    parametrisation: tuple[tuple[Any, ...], ...]
    intervals: tuple[tuple[Any, Any], ...]

    @property
    def n_real(self) -> int:
        """Number of real lines."""
        return len(self.intervals)

    def to_json(self) -> dict[str, Any]:
        """The description as JSON-ready strings.

        Returns
        -------
        dict
            ``coordinates`` (M), ``eliminant`` and ``parametrisation`` (polynomials in
            t), ``real_root_intervals``.
        """
        import sympy

        t = sympy.Symbol("t")

        def poly(coeffs: Any) -> str:
            return sympy.sstr(sum((sympy.Rational(c) * t**k for k, c in enumerate(coeffs)),
                                  sympy.Integer(0)))

        return {"coordinates": [list(row) for row in self.coordinates],
                "eliminant": poly(self.eliminant),
                "parametrisation": [poly(g) for g in self.parametrisation],
                "real_root_intervals": [[str(a), str(b)] for a, b in self.intervals]}


def split_lines(basis_exact: Any, forms_exact: tuple[Any, ...], basis: FloatArray,
                seed: int = 0) -> tuple[LineOrbit, list[FloatArray]] | None:
    """The real lines of {y : yᵀ F y = 0} when it is a finite set of lines.

    Parameters
    ----------
    basis_exact : sympy Matrix (m, d)
        Exact basis of the component's subspace.
    forms_exact : tuple of sympy Matrices (d, d)
        Its exact forms (rational entries).
    basis : ndarray (m, d)
        The same basis as floats.
    seed : int
        Seed of the random coordinates of the description.

    Returns
    -------
    tuple (LineOrbit, list of ndarray (m,)) or None
        The exact description and one unit direction per real line (in the original
        variables); None when the set is not a finite set of lines, has a multiple
        line, or has irrational data.
    """
    import sympy

    d = basis.shape[1]
    if d < 2 or not forms_exact:
        return None
    if any(not all(x.is_Rational for x in form) for form in forms_exact):
        return None
    r = make_ring(d, sympy.QQ)
    polys = [quadric_poly(r, form) for form in forms_exact]
    found = shape_position(polys, r, seed)
    if found is None:
        return None
    m_rows, p, g = found
    t = sympy.Symbol("t")
    p_poly = sympy.Poly([sympy.QQ.to_sympy(c) for c in reversed(p)], t, domain=sympy.QQ)
    intervals = [iv for iv, _mult in p_poly.intervals()]
    m_inv = sympy.Matrix([[sympy.QQ.to_sympy(x) for x in row] for row in m_rows]).inv()
    lines = []
    for k in range(len(intervals)):
        alpha = sympy.CRootOf(p_poly, k).evalf(40)
        z = [sympy.Integer(1)] + [sum((sympy.QQ.to_sympy(c) * alpha**j
                                       for j, c in enumerate(gk)), sympy.Integer(0))
                                  for gk in g] + [alpha]
        y = m_inv * sympy.Matrix(z)
        v = np.array([float(sympy.N(e, 30)) for e in basis_exact * y], dtype=float)
        lines.append(v / np.linalg.norm(v))
    orbit = LineOrbit(
        basis_exact=basis_exact, forms_exact=tuple(forms_exact),
        coordinates=tuple(tuple(int(x) for x in row) for row in m_rows),
        eliminant=tuple(sympy.QQ.to_sympy(c) for c in p),
        parametrisation=tuple(tuple(sympy.QQ.to_sympy(c) for c in gk) for gk in g),
        intervals=tuple((sympy.Rational(a), sympy.Rational(b)) for a, b in intervals))
    return orbit, lines
