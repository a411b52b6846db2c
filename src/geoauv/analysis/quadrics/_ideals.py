"""Exact polynomial ideals of homogeneous quadrics: Gröbner bases, saturation, eliminants.

The tools the exact side of the decoupling analysis needs beyond linear algebra: the
split of a conjugate orbit of real lines (:mod:`._orbits`) and the certificate of a
classification (:mod:`geoauv.analysis.certify`).  Polynomials are sympy ring elements
(``sympy.polys.rings``) over the rationals or a real number field; a ring is built by
:func:`make_ring` with grevlex order unless said otherwise.  Every function is exact.

Saturation uses Bayer's trick: for a homogeneous ideal I and the grevlex order with x
last, dividing each element of a Gröbner basis of I by the largest power of x that
divides it gives a Gröbner basis of I : x^∞ (a linear form is made the last variable by
a change of coordinates first).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._exact_algebra import null_space, row_reduce

__all__ = [
    "change_coordinates",
    "groebner_basis",
    "is_unit",
    "linear_poly",
    "make_ring",
    "minimal_polynomial",
    "only_trivial_zero",
    "quadric_poly",
    "real_root_count",
    "restrict_to_hyperplane",
    "saturate_linear",
    "shape_position",
    "standard_monomials",
]

Poly = Any
Ring = Any


def make_ring(n: int | Sequence[str], domain: Any, order: str = "grevlex",
              prefix: str = "y") -> Ring:
    """A polynomial ring in n variables.

    Parameters
    ----------
    n : int or sequence of str
        Number of variables (≥ 1), or their names.
    domain : sympy domain
        QQ or a real number field.
    order : str
        "grevlex" or "lex".
    prefix : str
        Variable names are prefix0, prefix1, … (when ``n`` is a number).

    Returns
    -------
    sympy PolyRing
    """
    from sympy.polys.orderings import grevlex, lex
    from sympy.polys.rings import ring

    names = [f"{prefix}{i}" for i in range(n)] if isinstance(n, int) else list(n)
    return ring(",".join(names), domain, {"grevlex": grevlex, "lex": lex}[order])[0]


def quadric_poly(r: Ring, form: Any) -> Poly:
    """yᵀ F y for a symmetric (n, n) form (sympy Matrix or rows of domain elements).

    Parameters
    ----------
    r : PolyRing
        The ring (n variables).
    form : sympy Matrix or list of rows
        The form's entries (convertible to the ring's domain).

    Returns
    -------
    PolyElement
    """
    n = r.ngens
    gens = r.gens
    out = r.zero
    for i in range(n):
        for j in range(n):
            c = form[i, j] if hasattr(form, "shape") else form[i][j]
            if c:
                out += r.domain.convert(c) * gens[i] * gens[j]
    return out


def linear_poly(r: Ring, row: Sequence[Any]) -> Poly:
    """Σ a_i y_i.

    Parameters
    ----------
    r : PolyRing
        The ring.
    row : sequence of n numbers
        The coefficients a_i.

    Returns
    -------
    PolyElement
    """
    out = r.zero
    for a, g in zip(row, r.gens, strict=True):
        if a:
            out += r.domain.convert(a) * g
    return out


def groebner_basis(polys: Sequence[Poly], r: Ring) -> list[Poly]:
    """Reduced Gröbner basis in the ring's order ([] for the zero ideal, [1] for the unit).

    Parameters
    ----------
    polys : sequence of PolyElement
        Generators.
    r : PolyRing
        Their ring.

    Returns
    -------
    list of PolyElement
    """
    from sympy.polys.groebnertools import groebner

    nonzero = [p for p in polys if p]
    if not nonzero:
        return []
    return list(groebner(nonzero, r))


def is_unit(basis: Sequence[Poly]) -> bool:
    """Whether a reduced Gröbner basis is that of the unit ideal.

    Parameters
    ----------
    basis : sequence of PolyElement
        A reduced Gröbner basis.

    Returns
    -------
    bool
    """
    return any(p.is_ground and p for p in basis)


def only_trivial_zero(basis: Sequence[Poly], n: int) -> bool:
    """Whether a homogeneous ideal vanishes only at 0 (over ℂ): its Gröbner basis has a
    pure power of every variable among its leading monomials.

    Parameters
    ----------
    basis : sequence of PolyElement
        A Gröbner basis.
    n : int
        Number of variables.

    Returns
    -------
    bool
    """
    return is_unit(basis) or len(_pure_powers(basis)) == n


def _pure_powers(basis: Sequence[Poly]) -> dict[int, int]:
    """Variable index → the lowest power of it that is a leading monomial."""
    pure: dict[int, int] = {}
    for p in basis:
        lead = p.LM
        nz = [i for i, e in enumerate(lead) if e]
        if len(nz) == 1:
            pure[nz[0]] = min(pure.get(nz[0], lead[nz[0]]), lead[nz[0]])
    return pure


def change_coordinates(polys: Sequence[Poly], r: Ring, m: Any, target: Ring) -> list[Poly]:
    """The polynomials p(M z): substitute y = M z (M an (n, k) matrix of domain elements).

    Parameters
    ----------
    polys : sequence of PolyElement
        Polynomials in y (ring ``r``, n variables).
    r : PolyRing
        Their ring.
    m : list of rows (n, k) or sympy Matrix
        The substitution.
    target : PolyRing
        The ring of z (k variables, same domain).

    Returns
    -------
    list of PolyElement in ``target``
    """
    n = r.ngens
    images = []
    for i in range(n):
        row = [m[i, j] for j in range(target.ngens)] if hasattr(m, "shape") else m[i]
        images.append(linear_poly(target, row))
    out = []
    for p in polys:
        acc = target.zero
        for mon, c in p.terms():
            term = target.ground_new(c)
            for i, e in enumerate(mon):
                if e:
                    term = term * images[i] ** e
            acc += term
        out.append(acc)
    return out


def _pivot(row: Sequence[Any], domain: Any) -> int:
    """The index of the largest coefficient (a well-conditioned change of coordinates)."""
    sizes = [abs(float(domain.to_sympy(a))) if a else 0.0 for a in row]
    return int(np.argmax(sizes))


def saturate_linear(polys: Sequence[Poly], r: Ring, row: Sequence[Any]) -> list[Poly]:
    """Generators of I : l^∞ for a homogeneous ideal I and a linear form l = Σ a_i y_i.

    The coordinates are changed so that l is the last variable (z_i = y_i for i ≠ p,
    z_last = l), Bayer's trick saturates there, and the result is changed back.

    Parameters
    ----------
    polys : sequence of PolyElement
        Homogeneous generators of I.
    r : PolyRing
        Their ring (grevlex).
    row : sequence of n domain elements
        The coefficients of l (not all zero).

    Returns
    -------
    list of PolyElement
        A Gröbner basis of I : l^∞ in ``r`` (reduced; [1] when V(I) ⊆ {l = 0}).
    """
    dom = r.domain
    n = r.ngens
    p = _pivot(row, dom)
    order = [i for i in range(n) if i != p] + [p]
    # y = T z: z_k = y_{order[k]} for k < n-1, z_{n-1} = l(y)
    t = [[dom.zero] * n for _ in range(n)]
    inv = dom.one / dom.convert(row[p])
    for k, i in enumerate(order[:-1]):
        t[i][k] = dom.one
    for k, i in enumerate(order[:-1]):
        t[p][k] = -dom.convert(row[i]) * inv
    t[p][n - 1] = inv
    z_polys = change_coordinates(polys, r, t, r)
    basis = groebner_basis(z_polys, r)
    divided = []
    for g in basis:
        k = min(mon[n - 1] for mon in g.monoms())
        if k:
            g = g.quo_term(((0,) * (n - 1) + (k,), dom.one))
        divided.append(g)
    # back: z = T⁻¹ y, i.e. z_k = y_{order[k]}, z_{n-1} = l(y)
    back = [[dom.zero] * n for _ in range(n)]
    for k, i in enumerate(order[:-1]):
        back[k][i] = dom.one
    back[n - 1] = [dom.convert(a) for a in row]
    return groebner_basis(change_coordinates(divided, r, back, r), r)


def restrict_to_hyperplane(polys: Sequence[Poly], r: Ring, row: Sequence[Any], target: Ring
                           ) -> tuple[list[Poly], list[list[Any]]]:
    """The polynomials on the hyperplane l = 0, in n − 1 coordinates.

    Parameters
    ----------
    polys : sequence of PolyElement
        Polynomials in y (ring ``r``).
    r : PolyRing
        Their ring (n variables).
    row : sequence of n domain elements
        The coefficients of l (not all zero).
    target : PolyRing
        A ring in n − 1 variables (same domain).

    Returns
    -------
    tuple (list of PolyElement, list of rows)
        The restricted polynomials and the (n, n−1) basis B of the hyperplane used
        (y = B z).
    """
    basis = hyperplane_basis(row, r.domain)
    return change_coordinates(polys, r, basis, target), basis


def hyperplane_basis(row: Sequence[Any], dom: Any) -> list[list[Any]]:
    """An (n, n−1) basis of {l = 0}: identity on every coordinate but the largest one.

    Parameters
    ----------
    row : sequence of n domain elements
        The coefficients of l (not all zero).
    dom : sympy domain
        Their domain.

    Returns
    -------
    list of rows
    """
    n = len(row)
    p = _pivot(row, dom)
    inv = dom.one / dom.convert(row[p])
    keep = [i for i in range(n) if i != p]
    basis = [[dom.zero] * (n - 1) for _ in range(n)]
    for k, i in enumerate(keep):
        basis[i][k] = dom.one
        basis[p][k] = -dom.convert(row[i]) * inv
    return basis


def standard_monomials(basis: Sequence[Poly], n: int) -> list[tuple[int, ...]] | None:
    """The monomials outside the leading-term ideal (a basis of the quotient), or None
    when there are infinitely many (the ideal is not zero-dimensional).

    Parameters
    ----------
    basis : sequence of PolyElement
        A Gröbner basis.
    n : int
        Number of variables.

    Returns
    -------
    list of exponent tuples or None
    """
    if is_unit(basis):
        return []
    leads = [p.LM for p in basis]
    pure = _pure_powers(basis)
    if len(pure) < n:
        return None
    out = []
    for mon in itertools.product(*[range(pure[i]) for i in range(n)]):
        if not any(all(a >= b for a, b in zip(mon, lead, strict=True)) for lead in leads):
            out.append(tuple(mon))
    return out


def minimal_polynomial(basis: Sequence[Poly], r: Ring, u: Poly) -> list[Any] | None:
    """The minimal polynomial of u in the quotient by a zero-dimensional ideal.

    Every point of the ideal's variety has u(x) among its roots, so a minimal
    polynomial without real roots proves that there is no real point.

    Parameters
    ----------
    basis : sequence of PolyElement
        A Gröbner basis of the ideal (any order).
    r : PolyRing
        Its ring.
    u : PolyElement
        The element (e.g. a linear form).

    Returns
    -------
    list of domain elements or None
        Coefficients c_0 … c_k (low to high, monic), or None when the ideal is not
        zero-dimensional.
    """
    std = standard_monomials(basis, r.ngens)
    if std is None:
        return None
    dom = r.domain
    if not std:
        return [dom.one]
    index = {m: i for i, m in enumerate(std)}
    vectors = []
    power = r.one
    for _ in range(len(std) + 1):
        nf = power.rem(list(basis))
        vec = [dom.zero] * len(std)
        for mon, c in nf.terms():
            vec[index[mon]] = c
        vectors.append(vec)
        k = len(vectors)
        # dependency among the vectors so far: null space of the (len(std), k) matrix
        cols = [[vectors[j][i] for j in range(k)] for i in range(len(std))]
        kernel = null_space(dom, cols, k)
        if kernel is not None:
            coeffs = [row[0] for row in kernel]  # the kernel is 1-dimensional here
            lead = coeffs[-1]
            return [c / lead for c in coeffs]
        power = (power * u).rem(list(basis))
    return None  # pragma: no cover - a dependency exists by dimension


def real_root_count(coeffs: Sequence[Any], domain: Any) -> int:
    """Number of distinct real roots of Σ c_i t^i (Sturm sequences, exact).

    Parameters
    ----------
    coeffs : sequence of domain elements
        Coefficients, low to high.
    domain : sympy domain
        Their domain.

    Returns
    -------
    int
    """
    import sympy

    t = sympy.Symbol("t")
    c = list(coeffs)
    while c and not c[-1]:
        c.pop()
    if len(c) <= 1:
        return 0
    poly = sympy.Poly([domain.to_sympy(a) for a in reversed(c)], t, domain=domain)
    return int(poly.sqf_part().count_roots())


def shape_position(polys: Sequence[Poly], r: Ring, seed: int = 0, tries: int = 4
                   ) -> tuple[list[list[Any]], list[Any], list[list[Any]]] | None:
    """A rational univariate description of the finitely many lines of a homogeneous
    ideal, or None.

    Coordinates z = M y (M integer, random, z_0 the dehomogenising form, z_last a
    separating form) are sought in which (a) no line of the ideal lies in z_0 = 0 and
    (b) the lex Gröbner basis of the ideal with z_0 = 1 is in shape form
    z_k − g_k(z_last) (k = 1 … n−2), p(z_last), p square-free.  Then the lines are
    exactly y = M⁻¹ (1, g_1(α), …, g_{n−2}(α), α) for the roots α of p, the real lines
    those of the real roots.

    Parameters
    ----------
    polys : sequence of PolyElement
        Homogeneous generators (ring ``r``, n ≥ 2 variables, domain QQ).
    r : PolyRing
        Their ring.
    seed : int
        Seed of the random coordinates (results are reproducible).
    tries : int
        Number of coordinate systems tried.

    Returns
    -------
    tuple (M, p, g) or None
        M (n, n) rows of integers, p the coefficients of the eliminant (low to high),
        g the coefficient lists of g_1 … g_{n−2}; None when no shape form was found
        (the ideal has a positive-dimensional projective part, a multiple line, or the
        coordinates were unlucky every time).
    """
    n = r.ngens
    dom = r.domain
    if n < 2:
        return None
    rng = np.random.default_rng(seed)
    for _ in range(tries):
        m_int = rng.integers(-3, 4, (n, n))
        m_rows = [[dom.convert(int(x)) for x in row] for row in m_int]
        _, piv = row_reduce(dom, m_rows, n)
        if len(piv) < n:
            continue
        inverse = _inverse_rows(dom, m_rows)
        z_polys = change_coordinates(polys, r, inverse, r)
        # (a) no line in z_0 = 0
        if n > 1:
            r_hyper = make_ring(n - 1, dom)
            on_hyper = change_coordinates(
                z_polys, r, [[dom.zero] * (n - 1)] + [[dom.one if i == j else dom.zero
                                                       for j in range(n - 1)]
                                                      for i in range(n - 1)], r_hyper)
            if not only_trivial_zero(groebner_basis(on_hyper, r_hyper), n - 1):
                continue
        # (b) dehomogenise z_0 = 1; lex in z_1 > … > z_{n-1}
        r_lex = make_ring(n - 1, dom, "lex", prefix="z")
        affine = [_dehomogenise(p, r_lex) for p in z_polys]
        shape = _shape(groebner_basis(affine, r_lex), r_lex)
        if shape is None:
            continue
        p, g = shape
        return m_rows, p, g
    return None


def _dehomogenise(p: Poly, target: Ring) -> Poly:
    """p(1, z_1, …, z_{n-1}) in a ring of n − 1 variables."""
    out = target.zero
    for mon, c in p.terms():
        out += target.term_new(tuple(mon[1:]), c)
    return out


def _shape(basis: list[Poly], r: Ring) -> tuple[list[Any], list[list[Any]]] | None:
    """(p, [g_k]) when a lex basis is z_k − g_k(z_last), p(z_last) with p square-free."""
    k = r.ngens
    dom = r.domain
    if len(basis) != k or is_unit(basis):
        return None
    last = k - 1
    univariate = [b for b in basis if all(all(e == 0 for e in mon[:last]) for mon in b.monoms())]
    if len(univariate) != 1:
        return None
    p_poly = univariate[0]
    p = [dom.zero] * (p_poly.degree(r.gens[last]) + 1)
    for mon, c in p_poly.terms():
        p[mon[last]] = c
    if _has_square_factor(p, dom):
        return None
    gs: list[list[Any]] = []
    for var in range(last):
        hit = [b for b in basis if b.LM == tuple(1 if i == var else 0 for i in range(k))]
        if len(hit) != 1:
            return None
        b = hit[0]
        g = [dom.zero] * max(1, len(p) - 1)
        for mon, c in b.terms():
            if mon[var] == 1 and sum(mon) == 1:
                if c != dom.one:
                    return None
                continue
            if any(e for i, e in enumerate(mon) if i != last):
                return None
            while len(g) <= mon[last]:
                g.append(dom.zero)
            g[mon[last]] = -c
        gs.append(g)
    return p, gs


def _has_square_factor(p: Sequence[Any], dom: Any) -> bool:
    import sympy

    t = sympy.Symbol("t")
    poly = sympy.Poly([dom.to_sympy(a) for a in reversed(list(p))], t, domain=dom)
    return bool(poly.degree() > 0 and poly.sqf_part().degree() < poly.degree())


def _inverse_rows(dom: Any, rows: list[list[Any]]) -> list[list[Any]]:
    from ._exact_algebra import inverse

    return inverse(dom, rows)
