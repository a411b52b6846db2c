"""An exact certificate that a decoupling classification is sound and complete.

:func:`certify` checks geoauv's own answer (a :class:`~.decoupling.DecouplingResult`
computed in exact arithmetic) instead of recomputing it.  It derives the decoupling
ideal itself from the exact data — the input distribution, the annihilator W⊥ of the
input wrenches, and per sign pattern s of the drag-relevant twist coordinates the
quadrics q_n(V) = n · σ_s(V), n ∈ W⊥, σ_s the steady-motion wrench with v_j|v_j| =
s_j v_j² (:func:`~geoauv.geometry.connection.steady_motion_wrench`) — in the free twist
coordinates of the pattern's linear space L_s.  Then, for every pattern:

Soundness
    every generator of the decoupling ideal I_s reduces to 0 modulo the ideal P_c of
    every component c that lists the pattern: on c's span (cut to the pattern's zero
    coordinates) each q_n is a linear combination of c's quadrics (0 for a subspace);
    the coefficients are the witness.  Then V(P_c) ⊆ V(I_s): every listed field is
    decoupling.

Completeness
    the residual ideal I_s : J^∞, J = ∏ P_c, has no real zero in the pattern's open
    orthant {s_j v_j > 0} but 0 and points of the components.  The set V(I_s) \\ V(J)
    is covered by a tree of exact steps, each an identity of real sets:
    *split* on a linear generator l of a component (points with l ≠ 0: saturate,
    K : l^∞ by Bayer's trick; points with l = 0: restrict to the hyperplane);
    *restrict* to the common zeros of the linear forms in K, or to the kernel of a
    semidefinite form in K; a node whose subspace lies in a component's span, where the
    decoupling equations cut out exactly that component (its quadrics are in the span
    of the restricted q_n), is covered by it.  A leaf has no real point left: the unit
    ideal, an ideal with a power of every variable, a definite form in K (exact
    inertia), a subspace that misses the orthant (an exact Farkas combination of the
    sign conditions), or finitely many lines — a rational univariate description in
    shape position, or the minimal polynomial of a linear form on the sphere — whose
    real ones (exactly isolated roots) all lie outside the orthant or on a component.

A set of real lines split off a conjugate orbit (:attr:`ConeComponent.orbit`) enters as
one component: the orbit's ideal, whose real lines are re-derived from its description
(lex Gröbner basis in the stored coordinates, Sturm count of the eliminant's real
roots) and matched to the listed lines.

Everything is exact (sympy: Gröbner bases over ℚ or the number field of the data and
components); floats only guide choices (pivots, the search for a definite form, the
Farkas multipliers), and each choice is verified exactly.  The certificate's pieces —
the ideals, the soundness coefficients, the tree with its witnesses — are in
:meth:`Certificate.to_json`, so a third party can re-check them with any computer
algebra system.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._optional import require
from ..errors import InputError
from ..geometry.connection import steady_motion_wrench
from ..vehicle.model import AXIS_NAMES
from ._orthants import sign_on_cone
from .quadrics._backends import _ExactBackend
from .quadrics._exact_algebra import (
    congruence_diagonal,
    inverse,
    multiply,
    null_space,
    row_reduce,
    transposed,
)
from .quadrics._ideals import (
    change_coordinates,
    groebner_basis,
    hyperplane_basis,
    is_unit,
    make_ring,
    minimal_polynomial,
    only_trivial_zero,
    quadric_poly,
    real_root_count,
    saturate_linear,
    shape_position,
)

__all__ = ["Certificate", "CertificateNode", "PatternCertificate", "certify"]

TWIST = ("v1", "v2", "v3", "v4", "v5", "v6")

#: Largest number of nodes of one pattern's completeness tree (work, not time: the
#: certificate gives up, "not certified", beyond it).
MAX_NODES = 4000


@dataclass(frozen=True)
class CertificateNode:
    """One step of a completeness tree.

    step : what the step does ("split", "restrict", "unit ideal", "only zero",
        "definite form", "misses the orthant", "finite lines", "inside component",
        "not certified").  text : a readable sentence.  ideal : the node's ideal (a
        Gröbner basis, as strings).  witness : the step's data (strings).  children :
        the sub-steps.
    """

    step: str
    text: str
    variables: tuple[str, ...] = ()
    ideal: tuple[str, ...] = ()
    witness: dict[str, Any] = field(default_factory=dict)
    children: tuple[CertificateNode, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether this step and all its sub-steps are certified."""
        return self.step != "not certified" and all(c.ok for c in self.children)

    def failures(self) -> list[str]:
        """The texts of the uncertified leaves below this step.

        Returns
        -------
        list of str
        """
        if self.step == "not certified":
            return [self.text]
        return [t for c in self.children for t in c.failures()]

    def size(self) -> int:
        """The number of steps in the tree.

        Returns
        -------
        int
        """
        return 1 + sum(c.size() for c in self.children)

    def to_json(self) -> dict[str, Any]:
        """The step as a JSON-ready dict.

        Returns
        -------
        dict
            ``step``, ``text`` and, where present, ``variables``, ``ideal``, ``witness``
            and ``children``.
        """
        out: dict[str, Any] = {"step": self.step, "text": self.text}
        if self.variables:
            out["variables"] = list(self.variables)
        if self.ideal:
            out["ideal"] = list(self.ideal)
        if self.witness:
            out["witness"] = self.witness
        if self.children:
            out["children"] = [c.to_json() for c in self.children]
        return out


@dataclass(frozen=True)
class PatternCertificate:
    """The certificate of one sign pattern of the drag-relevant twist coordinates.

    signs : axis index → sign (empty without drag outside the inputs).  variables :
    the free twist coordinates of L_s.  twist : V in those coordinates (strings).
    ideal : the generators q_n of I_s.  components : per listed component its index,
    ideal and soundness witness.  sound : soundness holds for every listed component.
    tree : the completeness tree.
    """

    signs: dict[int, int]
    variables: tuple[str, ...]
    twist: tuple[str, ...]
    ideal: tuple[str, ...]
    components: tuple[dict[str, Any], ...]
    sound: bool
    soundness_failures: tuple[str, ...]
    tree: CertificateNode

    @property
    def complete(self) -> bool:
        """Whether the completeness tree is certified."""
        return self.tree.ok

    def label(self) -> str:
        """The pattern as text.

        Returns
        -------
        str
            E.g. "sway +, yaw 0", or "all fields" without drag outside the inputs.
        """
        if not self.signs:
            return "all fields"
        return ", ".join(f"{AXIS_NAMES[k]} {'+' if s > 0 else '-' if s < 0 else '0'}"
                         for k, s in self.signs.items())

    def to_json(self) -> dict[str, Any]:
        """The pattern's certificate as a JSON-ready dict.

        Returns
        -------
        dict
            ``signs``, ``variables``, ``twist``, ``ideal``, ``components`` (ideals and
            soundness coefficients), ``sound``, ``soundness_failures``, ``complete`` and
            ``completeness`` (the tree).
        """
        return {"signs": {AXIS_NAMES[k]: s for k, s in self.signs.items()},
                "variables": list(self.variables), "twist": list(self.twist),
                "ideal": list(self.ideal), "components": list(self.components),
                "sound": self.sound, "soundness_failures": list(self.soundness_failures),
                "complete": self.complete, "completeness": self.tree.to_json()}


@dataclass(frozen=True)
class Certificate:
    """An exact certificate of a decoupling classification (:func:`certify`).

    status : "certified" (sound and complete) or "not certified".
    sound, complete : the two halves.
    reasons : what could not be certified and why (empty when certified).
    patterns : one :class:`PatternCertificate` per sign pattern.
    domain : the number field of the computation (e.g. "QQ").
    """

    status: str
    sound: bool
    complete: bool
    reasons: tuple[str, ...]
    patterns: tuple[PatternCertificate, ...]
    domain: str

    @property
    def certified(self) -> bool:
        """True when sound and complete."""
        return self.status == "certified"

    def summary(self) -> str:
        """One line for people.

        Returns
        -------
        str
            "certified complete: …" or "NOT certified: …" with the reasons.
        """
        n = len(self.patterns)
        where = f"{n} sign patterns" if n > 1 else "one ideal"
        if self.certified:
            steps = sum(p.tree.size() for p in self.patterns)
            return (f"certified complete: every listed field is decoupling and every "
                    f"decoupling field is listed (exact, {where}, {steps} steps over "
                    f"{self.domain})")
        return "NOT certified: " + "; ".join(self.reasons)

    def to_json(self) -> dict[str, Any]:
        """The certificate with all its pieces, as a JSON-ready dict.

        Returns
        -------
        dict
            ``status``, ``summary``, ``sound``, ``complete``, ``reasons``, ``domain`` and
            ``patterns`` (each with its ideal, the components' ideals and soundness
            coefficients, and the completeness tree with its witnesses).
        """
        return {"status": self.status, "summary": self.summary(), "sound": self.sound,
                "complete": self.complete, "reasons": list(self.reasons),
                "domain": self.domain, "patterns": [p.to_json() for p in self.patterns]}


# -----------------------------------------------------------------------------------
# the entry point
# -----------------------------------------------------------------------------------
def certify(result: Any, components: Sequence[Any] | None = None) -> Certificate:
    """Certify exactly that a classification's components are sound and complete.

    Parameters
    ----------
    result : DecouplingResult
        An exact classification (``decoupling_fields(..., exact=True)`` or "auto" on
        exact data).
    components : sequence of DecouplingComponent, optional
        The answer to check (default ``result.components``): pass a modified list to
        see the certificate reject it.

    Returns
    -------
    Certificate

    Raises
    ------
    InputError
        The result is not exact (no exact data or components to certify).
    MissingDependencyError
        sympy (the ``exact`` extra) is not installed.
    """
    require("sympy", "the certificate of a decoupling analysis", "exact")
    if not result.exact or result.exact_data is None:
        raise InputError("result: expected an exact classification (exact=True), found a "
                         "numeric one: its components have no exact ideals to certify")
    comps = list(result.components if components is None else components)
    try:
        return _Certifier(result, comps).run()
    except OverflowError as exc:  # sympy's number theory on huge numbers
        return Certificate("not certified", False, False,
                           (f"exact arithmetic overflowed ({exc})",), (), "unknown")


# -----------------------------------------------------------------------------------
# the work
# -----------------------------------------------------------------------------------
@dataclass
class _Component:
    """A listed component in exact form: twist basis T (6, d) and forms F (d, d) over
    the certificate's domain; ``members`` the listed components it stands for (the
    lines of an orbit share one)."""

    members: list[int]
    basis: list[list[Any]]
    forms: list[list[list[Any]]]
    signs: tuple[dict[int, int], ...] | None
    name: str


@dataclass
class _PatternComponent:
    """A component on one pattern's space: its ideal in the pattern's variables."""

    index: int
    linear: list[list[Any]]        # rows l with l · h = 0 on the component
    quadrics: list[Any]            # ring elements
    cut_out: bool                  # I_s restricted to its span generates its quadrics


class _Certifier:
    def __init__(self, result: Any, components: list[Any]) -> None:
        import sympy
        from sympy.polys.constructor import construct_domain

        self.sympy = sympy
        self.result = result
        self.listed = components
        self.reasons: list[str] = []        # unsound: the answer's data
        self.gaps: list[str] = []           # incomplete: the problem's structure
        self.exact = _ExactBackend()
        data = result.exact_data
        entries: list[Any] = []
        for name in ("metric", "drag", "linear damping", "input wrench directions"):
            entries += list(data[name])
        self.comps = self._components(components)
        for c in self.comps:
            entries += [e for row in c.basis for e in row]
            entries += [e for f in c.forms for row in f for e in row]
        dom, elems = construct_domain(entries, extension=True)
        if dom.is_ZZ:
            dom = sympy.QQ
        self.dom = dom
        self.to_dom = {id(e): x for e, x in zip(entries, elems, strict=True)}
        conv = self._conv
        self.g = _rows(data["metric"], conv)
        self.d = [conv(x) for x in data["drag"]]
        self.dl = _rows(data["linear damping"], conv)
        self.w = _rows(data["input wrench directions"], conv)
        for c in self.comps:
            c.basis = [[conv(x) for x in row] for row in c.basis]
            c.forms = [[[conv(x) for x in row] for row in f] for f in c.forms]

    def _conv(self, x: Any) -> Any:
        v = self.to_dom.get(id(x))
        if v is not None:
            return v
        return self.dom.convert(x) if not isinstance(x, self.sympy.Basic) \
            else self.dom.from_sympy(x)

    # --- the listed components in exact form ------------------------------------------
    def _components(self, components: list[Any]) -> list[_Component]:
        sp = self.sympy
        out: list[_Component] = []
        orbits: dict[int, _Component] = {}
        for k, c in enumerate(components):
            cone = c.cone
            sub = c._to_twist_exact
            if sub is None:
                self.reasons.append(f"component {k + 1} ({c.name}) has no exact data")
                continue
            if cone.orbit is not None:
                key = id(cone.orbit)
                if key in orbits:
                    orbits[key].members.append(k)
                    continue
                basis = sub * cone.orbit.basis_exact
                forms = list(cone.orbit.forms_exact)
                comp = _Component([k], _sym_rows(basis), [_sym_rows(f) for f in forms],
                                  c.signs, c.name)
                orbits[key] = comp
                out.append(comp)
                continue
            if cone.basis_exact is None:
                self.reasons.append(f"component {k + 1} ({c.name}) has no exact data")
                continue
            basis = sub * cone.basis_exact
            out.append(_Component([k], _sym_rows(basis),
                                  [_sym_rows(sp.Matrix(f)) for f in cone.forms_exact],
                                  c.signs, c.name))
        return out

    # --- the problem -------------------------------------------------------------------
    def run(self) -> Certificate:
        dom = self.dom
        ann = (null_space(dom, transposed(self.w), 6) if self.w and self.w[0]
               else _identity(dom, 6))
        ann_cols = [] if ann is None else [[ann[i][k] for i in range(6)]
                                           for k in range(len(ann[0]))]
        self.ann = ann_cols
        lin = []
        for n in ann_cols:
            for mat in (self.g, self.dl):
                row = [sum((n[i] * mat[i][j] for i in range(6)), dom.zero) for j in range(6)]
                if any(row):
                    lin.append(row)
        self.linear = lin
        base = null_space(dom, lin, 6) if lin else _identity(dom, 6)
        relevant = []
        if base is not None:
            for j in range(6):
                if self.d[j] and any(n[j] for n in ann_cols) and any(base[j]):
                    relevant.append(j)
        self.relevant = relevant
        if tuple(relevant) != tuple(self.result.drag_relevant):
            self.gaps.append(
                "the drag-relevant axes differ: exactly "
                + (", ".join(AXIS_NAMES[j] for j in relevant) or "none") + ", the answer "
                + (", ".join(AXIS_NAMES[j] for j in self.result.drag_relevant) or "none"))
        self._check_orbits()
        patterns = []
        pattern_list = (list(itertools.product((-1, 0, 1), repeat=len(relevant)))
                        if relevant else [()])
        for pattern in pattern_list:
            patterns.append(self._pattern(dict(zip(relevant, pattern, strict=True))))
        sound = all(p.sound for p in patterns) and not self.reasons
        complete = all(p.complete for p in patterns) and not self.gaps
        reasons = list(self.reasons) + list(self.gaps)
        for p in patterns:
            for f in p.soundness_failures:
                reasons.append(f"unsound ({p.label()}): {f}")
            for f in p.tree.failures():
                reasons.append(f"incomplete ({p.label()}): {f}")
        status = "certified" if sound and complete and not reasons else "not certified"
        return Certificate(status, sound, complete, tuple(reasons[:20]), tuple(patterns),
                           str(dom))

    def _check_orbits(self) -> None:
        """The lines of an orbit: its description re-derived, its real lines counted."""
        import sympy

        seen: set[int] = set()
        for c in self.listed:
            orbit = c.cone.orbit
            if orbit is None or id(orbit) in seen:
                continue
            seen.add(id(orbit))
            members = [i for i, other in enumerate(self.listed) if other.cone.orbit is orbit]
            d = orbit.basis_exact.shape[1]
            r = make_ring(d, sympy.QQ)
            polys = [quadric_poly(r, f) for f in orbit.forms_exact]
            found = shape_position(polys, r)
            ok = found is not None
            if found is not None:
                m_rows, p, _ = found
                ok = ([tuple(int(x) for x in row) for row in m_rows] == list(orbit.coordinates)
                      and [sympy.QQ.to_sympy(x) for x in p] == list(orbit.eliminant))
            n_real = real_root_count([sympy.QQ.convert(x) for x in orbit.eliminant], sympy.QQ)
            label = ", ".join(str(i + 1) for i in members)
            if not ok:
                self.reasons.append(f"the orbit of components {label}: its description "
                                    "does not re-derive from its ideal")
                continue
            lines, exact_lines = self._orbit_lines(orbit, c._to_twist_exact)
            listed = [self.listed[i].span[:, 0] for i in members]
            hit = [[k for k, b in enumerate(lines) if abs(float(np.dot(a, b))) > 1 - 1e-9]
                   for a in listed]
            if any(len(h) != 1 for h in hit) or len({h[0] for h in hit}) < len(hit):
                self.reasons.append(f"the orbit of components {label}: a listed line is not "
                                    "one of its real lines")
                continue
            # an unlisted real line must lack the signs of every pattern the orbit claims
            patterns: list[dict[int, int]] = []
            for i in members:
                signs = self.listed[i].signs
                patterns += [{}] if signs is None else list(signs)
            used = {h[0] for h in hit}
            for k, v in enumerate(exact_lines):
                if k in used:
                    continue
                if any(_line_has_signs(v, pattern) for pattern in patterns):
                    self.gaps.append(f"the orbit of components {label} lists "
                                     f"{len(members)} of its {n_real} real lines; line "
                                     f"V = {_vector_text(lines[k])} has the signs of a listed "
                                     "pattern")
                    break

    def _orbit_lines(self, orbit: Any, sub: Any) -> tuple[list[Any], list[Any]]:
        """The orbit's real lines from its stored description: unit twists (floats) and
        exact twists (algebraic numbers of the eliminant's real roots)."""
        sp = self.sympy
        t = sp.Symbol("t")
        p_poly = sp.Poly(list(reversed(orbit.eliminant)), t, domain=sp.QQ)
        m_inv = sp.Matrix(orbit.coordinates).inv()
        floats, exact = [], []
        for k in range(len(p_poly.intervals())):
            alpha = sp.CRootOf(p_poly, k)
            z = [sp.Integer(1)] + [sum((c * alpha**j for j, c in enumerate(gk)), sp.Integer(0))
                                   for gk in orbit.parametrisation] + [alpha]
            v = sub * orbit.basis_exact * m_inv * sp.Matrix(z)
            f = np.array([float(sp.N(e, 30)) for e in v], dtype=float)
            floats.append(f / np.linalg.norm(f))
            exact.append(v)
        return floats, exact

    def _pattern(self, signs: dict[int, int]) -> PatternCertificate:
        dom = self.dom
        rows = list(self.linear) + [[dom.one if i == j else dom.zero for i in range(6)]
                                    for j, s in signs.items() if s == 0]
        basis = null_space(dom, rows, 6) if rows else _identity(dom, 6)
        if basis is None:
            empty = CertificateNode("only zero", "the pattern's space is {0}")
            return PatternCertificate(signs, (), (), (), (), True, (), empty)
        n = len(basis[0])
        free = [next(i for i in range(6) if basis[i][k] == dom.one
                     and all(basis[i][kk] == dom.zero for kk in range(n) if kk != k))
                for k in range(n)]
        names = tuple(TWIST[i] for i in free)
        ring = make_ring(names, dom)
        full = [signs.get(j, 0) for j in range(6)]
        cols = [[basis[i][k] for i in range(6)] for k in range(n)]
        sigma = {(a, b): self._sigma(cols[a], cols[b], full)
                 for a in range(n) for b in range(a, n)}
        forms = []
        for nvec in self.ann:
            form = [[sum((nvec[i] * sigma[min(a, b), max(a, b)][i] for i in range(6)),
                         dom.zero) for b in range(n)] for a in range(n)]
            if any(any(row) for row in form):
                forms.append(form)
        gens = [_quadric(ring, f) for f in forms]
        twist = tuple(f"{TWIST[i]} = {_poly_text(_linear(ring, basis[i]))}"
                      for i in range(6))
        pcomps, comp_json, failures = [], [], []
        for ci, comp in enumerate(self.comps):
            if not _lists(comp, signs, self.relevant):
                continue
            pc, info, fail = self._component_on_pattern(ci, comp, signs, rows, basis, free,
                                                        forms, ring)
            comp_json.append(info)
            if fail:
                failures.append(fail)
            if pc is not None:
                pcomps.append(pc)
        strict = [(j, s) for j, s in signs.items() if s != 0]
        orth = [[dom.convert(s) * basis[j][k] for k in range(n)] for j, s in strict]
        self.nodes = 0
        tree = self._cover(ring, gens, _identity(dom, n), pcomps, orth, basis)
        return PatternCertificate(signs, names, twist, tuple(_poly_text(g) for g in gens),
                                  tuple(comp_json), not failures, tuple(failures), tree)

    def _sigma(self, a: list[Any], b: list[Any], signs: list[int]) -> list[Any]:
        """σ_s(a, b), the polarised steady-motion wrench with drag signs s (the one
        model's formula, :func:`steady_motion_wrench`), over the domain."""
        sp = self.sympy
        dom = self.dom
        if not hasattr(self, "_g_sym"):
            self._g_sym = sp.Matrix([[dom.to_sympy(x) for x in row] for row in self.g])
            self._d_sym = [dom.to_sympy(x) for x in self.d]
        va = sp.Matrix([dom.to_sympy(x) for x in a])
        vb = sp.Matrix([dom.to_sympy(x) for x in b])
        w = steady_motion_wrench(self._g_sym, va, vb, drag=self._d_sym, signs=signs)
        return [dom.from_sympy(sp.expand(w[i])) for i in range(6)]

    def _component_on_pattern(self, ci: int, comp: _Component, signs: dict[int, int],
                              rows: list[list[Any]], basis: list[list[Any]], free: list[int],
                              forms: list[Any], ring: Any
                              ) -> tuple[_PatternComponent | None, dict[str, Any], str]:
        dom = self.dom
        label = ", ".join(str(i + 1) for i in comp.members)
        t = comp.basis
        d = len(t[0]) if t else 0
        zeros = [j for j, s in signs.items() if s == 0]
        kz = null_space(dom, [t[j] for j in zeros], d) if zeros else _identity(dom, d)
        info: dict[str, Any] = {"components": [i + 1 for i in comp.members],
                                "name": comp.name}
        if kz is None:
            info["on_pattern"] = "only 0"
            return None, info, ""
        t2 = multiply(dom, t, kz)
        e = len(t2[0])
        f2 = [multiply(dom, transposed(kz), multiply(dom, f, kz)) for f in comp.forms]
        if any(any(x for x in multiply(dom, [row], t2)[0]) for row in rows):
            return None, info, (f"component {label} ({comp.name}) leaves the input "
                                "distribution or the pattern's zero coordinates")
        m = [t2[i] for i in free]  # h-coordinates of the span (n, e)
        # soundness: each q_n on the span is a combination of the component's quadrics
        vec_f = [_upper(f) for f in f2]
        coefficients = []
        restricted = []
        for q in forms:
            qr = multiply(dom, transposed(m), multiply(dom, q, m))
            restricted.append(qr)
            lam = _combination(dom, vec_f, _upper(qr))
            if lam is None:
                poly = _poly_text(_quadric(make_ring(e, dom, prefix="z"), qr))
                return None, info, (f"component {label} ({comp.name}): the generator "
                                    f"{_poly_text(_quadric(ring, q))} restricts on it to "
                                    f"{poly}, not in its ideal")
            coefficients.append([str(dom.to_sympy(x)) for x in lam])
        info["soundness_coefficients"] = coefficients
        cut_out = not f2 or _rank(dom, [_upper(q) for q in restricted] + vec_f) == _rank(
            dom, [_upper(q) for q in restricted])
        # the component's ideal in the pattern's variables
        n = len(m)
        ann = null_space(dom, transposed(m), n)
        linear = [] if ann is None else [[ann[i][k] for i in range(n)]
                                         for k in range(len(ann[0]))]
        quadrics = []
        if f2:
            _, piv = row_reduce(dom, transposed(m), n)
            pinv = inverse(dom, [m[i] for i in piv])
            for f in f2:
                small = multiply(dom, transposed(pinv), multiply(dom, f, pinv))
                big = [[dom.zero] * n for _ in range(n)]
                for a, ia in enumerate(piv):
                    for b, ib in enumerate(piv):
                        big[ia][ib] = small[a][b]
                quadrics.append(_quadric(ring, big))
        info["ideal"] = ([_poly_text(_linear(ring, row)) for row in linear]
                         + [_poly_text(q) for q in quadrics])
        info["cut_out"] = cut_out
        return _PatternComponent(ci, linear, quadrics, cut_out), info, ""

    # --- completeness -----------------------------------------------------------------
    def _cover(self, r: Any, gens: list[Any], basis: list[list[Any]],
               comps: list[_PatternComponent], orth: list[list[Any]],
               twist: list[list[Any]]) -> CertificateNode:
        """Cover the real points of V(gens) in the current subspace (coordinates of
        ``r``; ``basis`` maps them to the pattern's variables) by the components."""
        self.nodes += 1
        names = tuple(str(g) for g in r.gens)
        if self.nodes > MAX_NODES:
            return CertificateNode("not certified", f"more than {MAX_NODES} steps", names)
        dom = self.dom
        n = r.ngens
        here = [multiply(dom, [row], basis)[0] for row in orth]
        farkas = _farkas(dom, here, self.exact) if here else None
        if farkas is not None:
            return CertificateNode("misses the orthant",
                                   "the subspace has no point with the pattern's signs",
                                   names, witness={"multipliers": farkas})
        basis_gb = groebner_basis(gens, r)
        ideal = tuple(_poly_text(g) for g in basis_gb)
        if not basis_gb and not comps:
            v = self._twist_point(twist, basis, [dom.one] * n)
            return CertificateNode(
                "not certified", f"every field V = {_vector_text(v)} + … of a "
                f"{n}-dimensional subspace is decoupling and it lies on no listed component",
                names)
        if is_unit(basis_gb):
            return CertificateNode("unit ideal", "no point at all", names, ideal)
        if only_trivial_zero(basis_gb, n):
            return CertificateNode("only zero", "a power of every variable is in the ideal",
                                   names, ideal)
        linear = [_coefficients(g, r) for g in basis_gb if _degree(g) == 1]
        if linear:
            sub = null_space(dom, linear, n)
            if sub is None:
                return CertificateNode("only zero", "linear forms of the ideal vanish only "
                                                    "at 0", names, ideal)
            child = self._restrict(r, basis_gb, basis, sub, comps, orth, twist)
            return CertificateNode("restrict", "to the common zeros of the ideal's linear "
                                               "forms", names, ideal, children=(child,))
        # a component containing the subspace covers it
        best = None
        for pc in comps:
            rows_here = [row for row in (multiply(dom, [lr], basis)[0] for lr in pc.linear)
                         if any(row)]
            if not rows_here:
                quads = change_coordinates(pc.quadrics, _ring_of(pc, r, basis), basis, r) \
                    if pc.quadrics else []
                if pc.cut_out or all(not q for q in quads):
                    return CertificateNode(
                        "inside component", f"the subspace lies in the span of component "
                        f"{self._label(pc)}, where the decoupling equations cut it out",
                        names, ideal)
                continue
            if best is None or len(rows_here) < len(best[1]):
                best = (pc, rows_here)
        if best is not None:
            pc, rows_here = best
            row = rows_here[0]
            lform = _poly_text(_linear(r, row))
            rest = [c for c in comps if c is not pc]
            off = self._cover(r, saturate_linear(basis_gb, r, row), basis, rest, orth, twist)
            off = CertificateNode("saturate", f"points with {lform} != 0 (off component "
                                             f"{self._label(pc)}): the ideal saturated by it",
                                  names, children=(off,), witness={"by": lform})
            hyper = hyperplane_basis(row, dom)
            on = self._restrict(r, basis_gb, basis, hyper, comps, orth, twist)
            on = CertificateNode("restrict", f"points with {lform} = 0", names,
                                 children=(on,), witness={"to": f"{lform} = 0"})
            return CertificateNode("split", f"on {lform}", names, ideal,
                                   children=(off, on))
        return self._leaf(r, basis_gb, basis, orth, twist, names, ideal, comps)

    def _label(self, pc: _PatternComponent) -> str:
        return ", ".join(str(i + 1) for i in self.comps[pc.index].members)

    def _restrict(self, r: Any, gens: list[Any], basis: list[list[Any]], sub: list[list[Any]],
                  comps: list[_PatternComponent], orth: list[list[Any]],
                  twist: list[list[Any]]) -> CertificateNode:
        """Recurse on the subspace spanned by the columns of ``sub`` (identity rows on the
        kept variables)."""
        dom = self.dom
        k = len(sub[0])
        keep = [next(i for i in range(len(sub)) if sub[i][j] == dom.one
                     and all(sub[i][jj] == dom.zero for jj in range(k) if jj != j))
                for j in range(k)]
        r2 = make_ring(tuple(str(r.gens[i]) for i in keep), dom)
        gens2 = change_coordinates(gens, r, sub, r2)
        return self._cover(r2, gens2, multiply(dom, basis, sub), comps, orth, twist)

    def _leaf(self, r: Any, gb: list[Any], basis: list[list[Any]], orth: list[list[Any]],
              twist: list[list[Any]], names: tuple[str, ...], ideal: tuple[str, ...],
              comps: list[_PatternComponent]) -> CertificateNode:
        dom = self.dom
        quadrics = [g for g in gb if _degree(g) == 2]
        found = _definite(dom, [_form_of(q, r) for q in quadrics], self.exact)
        if found is not None:
            kind, coeffs, kernel = found
            combo = _poly_text(sum((c * q for c, q in zip(coeffs, quadrics, strict=True)),
                                   r.zero))
            if kind == "definite":
                return CertificateNode("definite form", f"{combo} is definite: only 0 is real",
                                       names, ideal, witness={"form": combo})
            child = self._restrict(r, gb, basis, kernel, comps, orth, twist)
            return CertificateNode("restrict", f"{combo} is semidefinite: real points lie in "
                                               "its kernel", names, ideal,
                                   witness={"form": combo}, children=(child,))
        here = [multiply(dom, [row], basis)[0] for row in orth]
        meets = None
        if here:
            for q in quadrics:
                sign, data = sign_on_cone(dom, _form_of(q, r), here, self.exact)
                if sign in ("positive", "negative"):
                    return CertificateNode(
                        "sign on the orthant", f"{_poly_text(q)} is {sign} on the "
                        "pattern's open orthant: no point of the ideal has its signs",
                        names, ideal, witness={"form": _poly_text(q), "pieces": data})
                if sign == "meets" and len(gb) == 1:
                    meets = data
        lines = self._lines(r, gb, basis, orth, comps, twist)
        if lines is not None:
            ok, text, witness = lines
            return CertificateNode("finite lines" if ok else "not certified", text, names,
                                   ideal, witness=witness)
        if meets is not None:
            v = self._twist_point(twist, basis, meets)
            return CertificateNode(
                "not certified", f"the residual quadric {ideal[0]} has real points with the "
                f"pattern's signs on no listed component, e.g. V = {_vector_text(v)}",
                names, ideal)
        return CertificateNode("not certified", "the residual ideal (" + ", ".join(ideal)
                               + ") has real points that could not be excluded", names, ideal)

    def _lines(self, r: Any, gb: list[Any], basis: list[list[Any]], orth: list[list[Any]],
               comps: list[_PatternComponent], twist: list[list[Any]]
               ) -> tuple[bool, str, dict[str, Any]] | None:
        """Finitely many lines left: their real ones all off the orthant or on a
        component (None when the real points are not finitely many lines)."""
        sp = self.sympy
        dom = self.dom
        n = r.ngens
        sphere = gb + [sum((g * g for g in r.gens), r.zero) - r.one]
        sphere_gb = groebner_basis(sphere, r)
        if is_unit(sphere_gb):
            return True, "no real point on the unit sphere", {}
        rng = np.random.default_rng(11)
        for _ in range(3):
            u = _linear(r, [dom.convert(int(x)) for x in rng.integers(-5, 6, n)])
            mp = minimal_polynomial(sphere_gb, r, u)
            if mp is None:
                return None  # not zero-dimensional: a curve or more is left
            if real_root_count(mp, dom) == 0:
                return True, ("finitely many lines, none real: the minimal polynomial of "
                              f"{_poly_text(u)} on the sphere has no real root"), {
                    "form": _poly_text(u), "minimal_polynomial": _upoly(mp, dom)}
        if not dom.is_QQ or n < 2:
            return False, "real lines of the residual ideal could not be excluded", {}
        shape = shape_position(gb, r)
        if shape is None:
            return False, ("the residual ideal has real lines (or a multiple line) that "
                           "could not be described exactly"), {}
        m_rows, p, g = shape
        t = sp.Symbol("t")
        p_poly = sp.Poly([dom.to_sympy(c) for c in reversed(p)], t, domain=dom)
        m_inv = sp.Matrix([[dom.to_sympy(x) for x in row] for row in m_rows]).inv()
        bad = []
        for k in range(len(p_poly.intervals())):
            alpha = sp.CRootOf(p_poly, k)
            z = [sp.Integer(1)] + [sum((dom.to_sympy(c) * alpha**j for j, c in enumerate(gk)),
                                       sp.Integer(0)) for gk in g] + [alpha]
            y = m_inv * sp.Matrix(z)
            if self._line_covered(y, basis, orth, comps, p_poly, t):
                continue
            bad.append(self._twist_point(twist, basis, [float(sp.N(v, 20)) for v in y]))
        witness = {"coordinates": [list(map(int, row)) for row in m_rows],
                   "eliminant": _upoly(p, dom),
                   "parametrisation": [_upoly(gk, dom) for gk in g]}
        if bad:
            return False, (f"the residual ideal has {len(bad)} real line(s) of decoupling "
                           "fields with the pattern's signs on no listed component, e.g. "
                           f"V = {_vector_text(bad[0])}"), witness
        return True, ("finitely many lines (shape-form lex basis); each real one is off the "
                      "orthant or on a component"), witness

    def _twist_point(self, twist: list[list[Any]], basis: list[list[Any]],
                     x: Sequence[Any]) -> list[float]:
        """The unit twist of the point x (current coordinates)."""
        dom = self.dom
        tw = np.array([[self.exact.element_float(dom, a) for a in row] for row in twist])
        b = np.array([[self.exact.element_float(dom, a) for a in row] for row in basis])
        xf = np.array([float(a) if not hasattr(a, "numerator") or isinstance(a, float)
                       else self.exact.element_float(dom, a) for a in x], dtype=float)
        v = tw @ (b @ xf)
        return [float(a) for a in v / max(1e-300, float(np.linalg.norm(v)))]

    def _line_covered(self, y: Any, basis: list[list[Any]], orth: list[list[Any]],
                      comps: list[_PatternComponent], p_poly: Any, t: Any) -> bool:
        """Whether the real line through y (algebraic numbers, exact) misses the open
        orthant or lies on a component."""
        sp = self.sympy
        dom = self.dom
        to_sym = [[dom.to_sympy(x) for x in row] for row in basis]
        h = sp.Matrix(to_sym) * y  # pattern variables
        signs = []
        for row in orth:
            val = sum((dom.to_sympy(row[i]) * h[i] for i in range(len(row))), sp.Integer(0))
            signs.append(_algebraic_sign(val))
        if orth and not (all(s > 0 for s in signs) or all(s < 0 for s in signs)):
            return True
        for pc in comps:
            if not all(_algebraic_sign(sum((dom.to_sympy(a) * h[i] for i, a in enumerate(row)),
                                           sp.Integer(0))) == 0 for row in pc.linear):
                continue
            gens = pc.quadrics[0].ring.gens if pc.quadrics else ()
            if all(_algebraic_sign(q.as_expr().subs(
                    {sp.Symbol(str(g)): h[i] for i, g in enumerate(gens)})) == 0
                   for q in pc.quadrics):
                return True
        return False


# -----------------------------------------------------------------------------------
# small exact helpers
# -----------------------------------------------------------------------------------
def _identity(dom: Any, n: int) -> list[list[Any]]:
    return [[dom.one if i == j else dom.zero for j in range(n)] for i in range(n)]


def _rows(m: Any, conv: Any) -> list[list[Any]]:
    return [[conv(m[i, j]) for j in range(m.shape[1])] for i in range(m.shape[0])]


def _sym_rows(m: Any) -> list[list[Any]]:
    return [[m[i, j] for j in range(m.shape[1])] for i in range(m.shape[0])]


def _lists(comp: _Component, signs: dict[int, int], relevant: list[int]) -> bool:
    """Whether a component claims the pattern (no restriction: every pattern when no
    drag is relevant, else only the all-zero one)."""
    if comp.signs is None:
        return all(s == 0 for s in signs.values())
    return any(all(p.get(j, 0) == signs.get(j, 0) for j in relevant) for p in comp.signs)


def _quadric(r: Any, form: list[list[Any]]) -> Any:
    out = r.zero
    n = r.ngens
    for i in range(n):
        for j in range(n):
            if form[i][j]:
                out += form[i][j] * r.gens[i] * r.gens[j]
    return out


def _linear(r: Any, row: Sequence[Any]) -> Any:
    out = r.zero
    for a, g in zip(row, r.gens, strict=True):
        if a:
            out += a * g
    return out


def _degree(p: Any) -> int:
    return max((sum(m) for m in p.monoms()), default=0)


def _coefficients(p: Any, r: Any) -> list[Any]:
    row = [r.domain.zero] * r.ngens
    for mon, c in p.terms():
        row[mon.index(1)] = c
    return row


def _form_of(p: Any, r: Any) -> list[list[Any]]:
    n = r.ngens
    dom = r.domain
    half = dom.one / dom.convert(2)
    form = [[dom.zero] * n for _ in range(n)]
    for mon, c in p.terms():
        idx = [i for i in range(n) for _ in range(mon[i])]
        i, j = idx
        if i == j:
            form[i][i] = c
        else:
            form[i][j] = c * half
            form[j][i] = c * half
    return form


def _upper(form: list[list[Any]]) -> list[Any]:
    n = len(form)
    return [form[i][j] for i in range(n) for j in range(i, n)]


def _rank(dom: Any, vectors: list[list[Any]]) -> int:
    if not vectors or not vectors[0]:
        return 0
    return len(row_reduce(dom, vectors, len(vectors[0]))[1])


def _combination(dom: Any, basis: list[list[Any]], target: list[Any]) -> list[Any] | None:
    """Coefficients λ with Σ λ_i basis_i = target, or None."""
    if not any(target):
        return [dom.zero] * len(basis)
    if not basis:
        return None
    k = len(basis)
    aug = [[basis[i][e] for i in range(k)] + [target[e]] for e in range(len(target))]
    reduced, piv = row_reduce(dom, aug, k + 1)
    if k in piv:
        return None
    lam = [dom.zero] * k
    for row, p in zip(reduced, piv, strict=True):
        lam[p] = row[k]
    return lam


def _vector_text(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


def _poly_text(p: Any) -> str:
    import sympy

    return sympy.sstr(p.as_expr()) if p else "0"


def _upoly(coeffs: Sequence[Any], dom: Any) -> str:
    import sympy

    t = sympy.Symbol("t")
    return sympy.sstr(sum((dom.to_sympy(c) * t**k for k, c in enumerate(coeffs)),
                          sympy.Integer(0)))


def _ring_of(pc: _PatternComponent, r: Any, basis: list[list[Any]]) -> Any:
    """The ring of a component's quadrics (the pattern's variables)."""
    return pc.quadrics[0].ring


def _line_has_signs(v: Any, pattern: dict[int, int]) -> bool:
    """Whether the line through v (exact twist) meets the pattern's open orthant (a
    pattern's zero coordinates must vanish, its other ones have its signs or all the
    opposite ones)."""
    signs = {j: _algebraic_sign(v[j]) for j in pattern}
    if any(signs[j] != 0 for j, s in pattern.items() if s == 0):
        return False
    strict = [(j, s) for j, s in pattern.items() if s != 0]
    return (all(signs[j] == s for j, s in strict)
            or all(signs[j] == -s for j, s in strict))


def _algebraic_sign(value: Any) -> int:
    """The exact sign of a real algebraic number (0 only when it is 0)."""
    import sympy

    v = sympy.nsimplify(value) if value.has(sympy.Float) else value
    if v == 0:
        return 0
    prec = 30
    while prec <= 960:
        x = sympy.N(v, prec)
        if x != 0 and abs(x) > sympy.Float(10) ** (5 - prec):
            return 1 if x > 0 else -1
        prec *= 2
    simplified = sympy.simplify(v)
    if simplified == 0:
        return 0
    return 1 if sympy.N(simplified, 60) > 0 else -1


def _farkas(dom: Any, rows: list[list[Any]], exact: _ExactBackend) -> list[str] | None:
    """λ ≥ 0, λ ≠ 0 with Σ λ_j rows_j = 0 (exact), proving that no x has rows_j · x > 0
    for every j (Gordan's theorem), or None.

    A float LP finds a vertex λ; its support S is then solved exactly (the left null
    space of rows_S, one-dimensional at a vertex) and the sign checked exactly.
    """
    from scipy.optimize import linprog

    k = len(rows)
    n = len(rows[0]) if rows else 0
    if n == 0 or k == 0:
        return None
    a = np.array([[exact.element_float(dom, x) for x in row] for row in rows], dtype=float)
    scale = np.abs(a).max(axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    a = a / scale
    # is there x with rows·x >= 1 (after scaling each row)?  infeasible: the cone misses
    res = linprog(np.zeros(n), A_ub=-a, b_ub=-np.ones(k), bounds=[(None, None)] * n,
                  method="highs")
    if res.status == 0:
        return None
    lp = linprog(np.zeros(k), A_eq=np.vstack([a.T, np.ones((1, k))]),
                 b_eq=np.r_[np.zeros(n), 1.0], bounds=[(0, None)] * k, method="highs")
    if lp.status != 0:
        return None
    support = [j for j in range(k) if lp.x[j] > 1e-9]
    left = null_space(dom, transposed([rows[j] for j in support]), len(support))
    if left is None or len(left[0]) != 1:
        return None
    lam_s = [left[i][0] for i in range(len(support))]
    signs = [exact.sign(dom, x) for x in lam_s]
    if all(x <= 0 for x in signs):
        lam_s = [-x for x in lam_s]
        signs = [-x for x in signs]
    if not all(x >= 0 for x in signs) or not any(signs):
        return None
    lam = [dom.zero] * k
    for j, x in zip(support, lam_s, strict=True):
        lam[j] = x
    return [str(dom.to_sympy(x)) for x in lam]


def _definite(dom: Any, forms: list[list[list[Any]]], exact: _ExactBackend
              ) -> tuple[str, list[Any], list[list[Any]]] | None:
    """A definite member Σ c_i F_i of the span of the forms, or a semidefinite one with a
    proper kernel: ("definite", c, []) or ("semidefinite", c, kernel basis); None."""
    from fractions import Fraction

    if not forms:
        return None
    n = len(forms[0])
    mats = [np.array([[exact.element_float(dom, x) for x in row] for row in f]) for f in forms]
    mats = [m / max(1e-300, float(np.linalg.norm(m))) for m in mats]
    candidates = []
    k = len(mats)
    for i in range(k):
        for s in (1.0, -1.0):
            c = np.zeros(k)
            c[i] = s
            candidates.append(c)
    for i, j in itertools.combinations(range(k), 2):
        for t in np.linspace(-3, 3, 25):
            for s in (1.0, -1.0):
                c = np.zeros(k)
                c[i], c[j] = s, s * t
                candidates.append(c)
    best = None
    for c in candidates:
        m = sum(ci * mi for ci, mi in zip(c, mats, strict=True))
        w = np.linalg.eigvalsh(m)
        score = float(w[0]) / max(1e-300, float(np.abs(w).max()))
        if best is None or score > best[0]:
            best = (score, c)
    if best is None or best[0] < -1e-9:
        return None
    c = best[1] / np.abs(best[1]).max()
    exact_c = []
    for x in c:
        fr = Fraction(float(x)).limit_denominator(1000)
        exact_c.append(dom.convert(fr.numerator) / dom.convert(fr.denominator))
    member = [[sum((exact_c[q] * forms[q][i][j] for q in range(k)), dom.zero)
               for j in range(n)] for i in range(n)]
    diag, _ = congruence_diagonal(dom, member)
    signs = [exact.sign(dom, x) for x in diag]
    if any(s < 0 for s in signs) and any(s > 0 for s in signs):
        return None
    if len(diag) == n:
        return "definite", exact_c, []
    kernel = null_space(dom, member, n)
    if kernel is None or len(kernel[0]) == n:
        return None
    return "semidefinite", exact_c, kernel
