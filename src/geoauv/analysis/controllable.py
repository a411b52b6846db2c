"""Controllability of an affine connection control system with a given input set.

Three verdicts, each with what fails (seed §4.3–4.4; Bullo & Lewis 2005):

* **Configuration accessibility**: rank of Lie(Sym(∞)(Y)) (Lewis & Murray 1997).
* **STLCC, sufficient condition** (Lewis & Murray 1997): accessible and every *bad*
  symmetric product of the input fields (each input an even number of times) is a
  linear combination of *good* ones of lower degree.  Checked to degree 4 with the
  bad products named.  The second-order *necessary* condition (Hirschorn & Lewis) is
  reported too: if some λ ∈ ann(Y) makes λ·B_Y positive definite, the vehicle is not
  STLCC.
* **Kinematic controllability** (Proposition 4.1): the involutive closure of the
  spans of the decoupling vector fields is all of se(3).

The symmetric products use the Levi-Civita connection of the kinetic-energy metric;
drag, being a dissipative quadratic term that the seed folds into ∇̃, does not change
these verdicts for coordinate inputs (Theorem 5.3) and is reported separately by the
decoupling analysis.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations_with_replacement, product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..geometry.connection import symmetric_product
from ..vehicle.model import AXIS_NAMES
from .closure import accessibility_closure, complement_text, orthonormal_span, span_contains
from .inputs import InputSet

__all__ = ["BadProduct", "ControllabilityReport", "controllability"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BadProduct:
    """A bad symmetric product, e.g. ⟨Y3 : Y3⟩, and whether lower-degree good products
    neutralise it (contain it in their span)."""

    name: str
    degree: int
    neutralised: bool


@dataclass(frozen=True)
class ControllabilityReport:
    """Verdicts for one input set.

    accessible / accessibility_rank / accessibility_missing : Lie(Sym(∞)(Y)).
    stlcc_sufficient : the Lewis–Murray condition holds (so the vehicle is STLCC).
    bad_products : the bad symmetric products up to degree 4 and their fate.
    second_order_definite : B_Y is definite, so the vehicle is *not* STLCC.
    kinematically_controllable / kinematic_rank / kinematic_missing : Proposition 4.1,
        or None when no decoupling analysis was supplied.
    """

    input_label: str
    accessible: bool
    accessibility_rank: int
    accessibility_missing: str
    stlcc_sufficient: bool
    bad_products: tuple[BadProduct, ...]
    second_order_definite: bool
    kinematically_controllable: bool | None = None
    kinematic_rank: int | None = None
    kinematic_missing: str | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def stlcc_verdict(self) -> str:
        """Small-time local configuration controllability, in words: yes / no / undecided
        with the condition that decided it."""
        if not self.accessible:
            return "no (not accessible)"
        if self.stlcc_sufficient:
            return "yes (Lewis-Murray sufficient condition)"
        if self.second_order_definite:
            return "no (second-order definite: Hirschorn-Lewis)"
        return "undecided (sufficient condition fails, necessary condition holds)"

    def to_json(self) -> dict[str, object]:
        """The verdicts as a JSON-ready dict.

        Returns
        -------
        dict
            Keys ``inputs``, ``accessible``, ``stlcc`` (the verdict text),
            ``bad_products``, ``kinematically_controllable``, … (the fields above).
        """
        return {
            "inputs": self.input_label,
            "accessible": self.accessible,
            "accessibility_rank": self.accessibility_rank,
            "accessibility_missing": self.accessibility_missing,
            "stlcc": self.stlcc_verdict,
            "stlcc_sufficient": self.stlcc_sufficient,
            "second_order_definite": self.second_order_definite,
            "bad_products": [{"name": b.name, "degree": b.degree, "neutralised": b.neutralised}
                             for b in self.bad_products],
            "kinematically_controllable": self.kinematically_controllable,
            "kinematic_rank": self.kinematic_rank,
            "kinematic_missing": self.kinematic_missing,
            "notes": list(self.notes),
        }


def _input_basis(inputs: InputSet, metric: Array) -> tuple[list[Array], list[str]]:
    """Independent input fields G⁻¹ w (dropping redundant thrusters) and their names."""
    fields = inputs.input_fields(metric)
    if inputs.axes is not None:
        names = [f"I{a + 1}" for a in inputs.axes]
    elif inputs.thrusters is not None:
        names = [f"T{k + 1}" for k in inputs.thrusters]
    else:
        names = [f"Y{k + 1}" for k in range(fields.shape[1])]
    chosen: list[Array] = []
    chosen_names: list[str] = []
    for k in range(fields.shape[1]):
        trial = chosen + [fields[:, k]]
        if orthonormal_span(trial).shape[1] == len(trial):
            chosen, chosen_names = trial, chosen_names + [names[k]]
    return chosen, chosen_names


def _products(metric: Array, fields: list[Array], names: list[str], max_degree: int):
    """Iterated symmetric products up to ``max_degree`` with their input multiplicities
    (each degree's products in one batched call of :func:`symmetric_product`)."""
    k = len(fields)
    by_degree: dict[int, list[tuple[Array, tuple[int, ...], str]]] = {
        1: [(fields[a], tuple(int(a == i) for i in range(k)), names[a]) for a in range(k)]
    }
    for d in range(2, max_degree + 1):
        pairs = []
        for d1 in range(1, d // 2 + 1):
            for a, b in product(by_degree[d1], by_degree[d - d1]):
                if d1 == d - d1 and a[2] > b[2]:
                    continue
                pairs.append((a, b))
        if not pairs:
            by_degree[d] = []
            continue
        values = symmetric_product(metric, np.array([a[0] for a, _ in pairs]),
                                   np.array([b[0] for _, b in pairs]))
        rounded = np.round(values, 10)
        out = []
        seen: set[tuple[Any, ...]] = set()
        for (a, b), v, r in zip(pairs, values, rounded, strict=True):
            counts = tuple(x + y for x, y in zip(a[1], b[1], strict=True))
            key = counts + tuple(r)
            if key in seen:
                continue
            seen.add(key)
            out.append((v, counts, f"<{a[2]} : {b[2]}>"))
        by_degree[d] = out
    return by_degree


def _second_order_definite(metric: Array, fields: list[Array], inputs: InputSet) -> bool:
    """Whether some λ ∈ ann(Y) makes u ↦ λ(⟨u : u⟩) positive definite on Y."""
    if not fields:
        return False
    n = inputs.annihilator  # W⊥; ann(Y) = G W⊥ in twist coordinates
    if n.shape[1] == 0:
        return False
    ys = np.column_stack(fields)
    m = ys.shape[1]
    forms = []
    for col in n.T:
        lam = metric @ col
        a = np.empty((m, m))
        for i, j in combinations_with_replacement(range(m), 2):
            a[i, j] = a[j, i] = 0.5 * lam @ symmetric_product(metric, ys[:, i], ys[:, j])
        forms.append(a)
    forms_arr = np.array(forms)
    scale = max(1e-300, float(np.abs(forms_arr).max()))
    if len(forms) == 1:                 # one form: definite iff A or −A is
        lam = np.linalg.eigvalsh(forms_arr[0])
        return bool(max(lam[0], -lam[-1]) / scale > 1e-9)
    # f(λ) = λ_min(Σ λ_k A_k) is concave and positively homogeneous: a definite member
    # exists iff max f over the unit sphere is > 0.  Evaluate it on a fixed set of
    # directions (one batched eigenvalue call), then climb from the best of them (a
    # concave function has no other local maximum); the work is fixed, not timed.
    rng = np.random.default_rng(0)
    dirs = rng.normal(size=(128 * len(forms), len(forms)))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    values = np.linalg.eigvalsh(np.tensordot(dirs, forms_arr, 1))[:, 0] / scale
    if float(values.max()) > 1e-9:
        return True

    def neg_min_eig(lam: Array) -> float:
        lam = lam / max(1e-300, float(np.linalg.norm(lam)))
        return -float(np.linalg.eigvalsh(np.tensordot(lam, forms_arr, 1))[0]) / scale

    from scipy.optimize import minimize  # only here: scipy.optimize is slow to import

    res = minimize(neg_min_eig, dirs[int(np.argmax(values))], method="Nelder-Mead",
                   options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 400 * len(forms)})
    return bool(float(res.fun) < -1e-9)


def controllability(metric: Array, inputs: InputSet, decoupling_spans: list[Array] | None = None
                    ) -> ControllabilityReport:
    """Controllability verdicts of the input set ``inputs`` for the metric G.

    Parameters
    ----------
    metric : ndarray (6, 6)
        Kinetic-energy metric G.
    inputs : InputSet
        The available inputs.
    decoupling_spans : list of ndarray (6, d), optional
        Spans of the decoupling components (``DecouplingResult.spans()`` of
        :func:`geoauv.analysis.decoupling.decoupling_fields`), for the kinematic
        controllability test of Proposition 4.1.

    Returns
    -------
    ControllabilityReport
        Accessibility, the STLCC sufficient and necessary conditions, and — when
        ``decoupling_spans`` is given — kinematic controllability.
    """
    fields, names = _input_basis(inputs, metric)
    acc = accessibility_closure(metric, fields) if fields else np.zeros((6, 0))
    accessible = acc.shape[1] == 6
    by_degree = _products(metric, fields, names, 4) if fields else {}
    bad: list[BadProduct] = []
    good_span: list[Array] = []
    for d in sorted(by_degree):
        basis = orthonormal_span(good_span) if good_span else np.zeros((6, 0))
        for v, counts, name in by_degree[d]:
            if d > 1 and all(c % 2 == 0 for c in counts):
                if np.linalg.norm(v) < 1e-12:
                    continue
                bad.append(BadProduct(name, d, span_contains(basis, v)))
        good_span += [v for v, counts, _ in by_degree[d] if not all(c % 2 == 0 for c in counts)]
    sufficient = accessible and all(b.neutralised for b in bad)
    definite = _second_order_definite(metric, fields, inputs)
    kin_ok = kin_rank = kin_missing = None
    if decoupling_spans is not None:
        from .closure import lie_closure

        vecs = [c[:, i] for c in decoupling_spans for i in range(c.shape[1])]
        closure = lie_closure(vecs) if vecs else np.zeros((6, 0))
        kin_rank = closure.shape[1]
        kin_ok = kin_rank == 6
        kin_missing = complement_text(closure, AXIS_NAMES)
    return ControllabilityReport(
        input_label=inputs.label,
        accessible=accessible,
        accessibility_rank=acc.shape[1],
        accessibility_missing=complement_text(acc, AXIS_NAMES),
        stlcc_sufficient=sufficient,
        bad_products=tuple(bad),
        second_order_definite=definite,
        kinematically_controllable=kin_ok,
        kinematic_rank=kin_rank,
        kinematic_missing=kin_missing,
    )
