"""Decoupling vector fields of any vehicle and any input set (seed §4.3.1, Ch. 5).

A left-invariant field V (a constant body twist) is decoupling for the input
distribution Y = G⁻¹W (W the span of the available wrenches) when every
reparametrised integral curve of V is a trajectory (Definition 4.3).  Along
γ(t) = g0·exp(s(t)V) the wrench needed is (seed Eqs. 4.10, 5.44)

    σ = G V s̈ + (G ∇_V V + D_Q(V)) ṡ² + D_L V ṡ     (ṡ ≥ 0),

so V is decoupling iff (Corollary 4.1 with the modified connection ∇̃, Eq. 2.85)

    G V ∈ W,    G ∇_V V + D∘V∘|V| ∈ W,    D_L V ∈ W,

where G ∇_V V = −ad_Vᵀ G V.  With V = Y h, the middle condition is a system of
homogeneous quadratic equations hᵀ A_k h = 0, one per direction n_k of W⊥ — the
"system of homogeneous quadratic polynomials" of seed §4.3.2 — and drag adds, in each
orthant of the twist's signs s, the quadratic Σ_j n_kj D_j s_j v_j².  The complete
real solution set is computed by :func:`geoauv.analysis.quadrics.real_cone_components`
(exact with sympy when the data are exact decimals, numeric otherwise) and returned
as a union of components: linear subspaces, quadric cones and, rarely, intersections
of quadrics.  With drag, a piece counts for a sign pattern where the drag-relevant
coordinates have its signs (decided by construction:
:func:`geoauv.analysis.quadrics.regions.sign_region`).  An exact classification can be
certified sound and complete (``certify=True``, :mod:`geoauv.analysis.certify`).
Nothing here transcribes Theorem 5.2; the theorem is compared against the computation
in :mod:`geoauv.validation.seed_report`.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from .._display import DIRECTION_RESOLUTION, direction, fmt
from .._optional import require
from ..errors import InputError, NumericalError
from ..geometry.arithmetic import exact_matrix, exact_representable
from ..geometry.connection import steady_motion_wrench
from ..vehicle.model import AXIS_NAMES, Vehicle
from .inputs import InputSet, input_set
from .quadrics import ConeComponent, real_cone_components
from .quadrics.regions import CAUSES, SignRegion, has_interior, sign_region

__all__ = ["DecouplingComponent", "DecouplingResult", "decoupling_fields", "TWIST_NAMES"]

Array = NDArray[np.float64]

#: Names of the twist coordinates in the basis X_1..X_6: V = Σ v_i X_i.
TWIST_NAMES = ("v1", "v2", "v3", "v4", "v5", "v6")
_SEED_NAMES = ("X1", "X2", "X3", "X4", "X5", "X6")


@dataclass(frozen=True)
class DecouplingComponent:
    """One component of the set of decoupling fields.

    kind : "linear" (a subspace: every V in it is decoupling), "quadric" (a quadric cone
        inside a subspace) or "variety" (an intersection of quadrics).
    dimension : real dimension of the cone (of twists; a single field direction is 1).
    name : readable description (pure / axial / coordinate fields, Defs. 5.2–5.4).
    span : (6, d) orthonormal basis of the linear span of the component.
    equations : defining equations in the twist coordinates v1..v6 (V = Σ v_i X_i).
    parametrization : readable parametrisation.
    signs : None, or the allowed sign patterns of the drag-relevant twist coordinates
        (a dict axis index → ±1/0 for each allowed pattern): with drag outside the input
        span, a field may be decoupling while its reverse is not.
    """

    kind: str
    dimension: int
    name: str
    span: Array
    equations: tuple[str, ...]
    parametrization: str
    signs: tuple[dict[int, int], ...] | None = None
    _cone: ConeComponent | None = field(default=None, repr=False, compare=False)
    _to_twist: Array | None = field(default=None, repr=False, compare=False)
    _regions: tuple[SignRegion, ...] = field(default=(), repr=False, compare=False)
    _to_twist_exact: Any = field(default=None, repr=False, compare=False)

    @property
    def cone(self) -> ConeComponent:
        """The component in the coordinates of the input fields (a quadric-solver piece)."""
        assert self._cone is not None
        return self._cone

    @property
    def to_twist(self) -> Array:
        """(6, m) map from those coordinates to twists: V = to_twist @ h."""
        assert self._to_twist is not None
        return self._to_twist

    @property
    def one_sided(self) -> bool:
        """True when some V is decoupling but −V is not (drag outside the inputs)."""
        if self.signs is None:
            return False
        pats = {tuple(sorted(p.items())) for p in self.signs}
        return any(tuple(sorted((k, -v) for k, v in p)) not in pats for p in pats)

    def _twist_of(self, z: Array) -> Array:
        assert self._cone is not None and self._to_twist is not None
        v = self._to_twist @ (self._cone.orthonormal_basis @ z)
        return np.asarray(v / np.linalg.norm(v), dtype=float)

    @property
    def witness(self) -> Array:
        """A unit twist of the component (with an allowed sign pattern), found by a
        deterministic construction (:mod:`geoauv.analysis.quadrics.regions`)."""
        z = self._regions[0].witness
        assert z is not None
        return self._twist_of(z)

    def sample(self, rng: np.random.Generator) -> Array:
        """A random unit twist of the component.

        Points are drawn by construction, never by rejection: a random point of the
        sign region (hit-and-run) joined to a stored point of the opposite sign of the
        quadric, and the root of the quadric on that segment
        (:class:`geoauv.analysis.quadrics.regions.SignRegion`).  A pattern is chosen at
        random among the allowed ones.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of randomness.

        Returns
        -------
        ndarray (6,)
            A unit twist on the component (respecting its sign patterns).
        """
        region = self._regions[int(rng.integers(len(self._regions)))]
        v = self._twist_of(region.sample(rng))
        return v if self.signs is not None or rng.random() < 0.5 else -v

    def contains(self, twist: Array, tol: float = 1e-8) -> bool:
        """Whether a twist lies on the component.

        Parameters
        ----------
        twist : array_like (6,)
            The body twist.
        tol : float
            Relative tolerance.

        Returns
        -------
        bool
        """
        assert self._cone is not None and self._to_twist is not None
        v = np.asarray(twist, dtype=float)
        nv = np.linalg.norm(v)
        if nv == 0:
            return True
        h, *_ = np.linalg.lstsq(self._to_twist, v, rcond=None)
        if np.linalg.norm(self._to_twist @ h - v) > tol * nv:
            return False
        if self.signs is not None and not _pattern_allowed(v, self.signs):
            return False
        return bool(self._cone.contains(h, tol=tol))

    def to_json(self, rng: np.random.Generator | None = None, n_samples: int = 3
                ) -> dict[str, Any]:
        """The component as a JSON-ready dict.

        Parameters
        ----------
        rng : numpy.random.Generator, optional
            Source of the samples (default seeded 0).
        n_samples : int
            Number of sample twists to include.

        Returns
        -------
        dict
            ``kind``, ``dimension``, ``name``, ``equations``, ``parametrization``,
            ``samples`` and, for one-sided pieces, ``sign_patterns``.
        """
        rng = rng or np.random.default_rng(0)
        out: dict[str, Any] = {
            "kind": self.kind,
            "dimension": self.dimension,
            "name": self.name,
            "equations": list(self.equations),
            "parametrization": self.parametrization,
            "samples": [[float(x) for x in self.sample(rng)] for _ in range(n_samples)],
        }
        if self.signs is not None:
            out["sign_patterns"] = [{AXIS_NAMES[k]: s for k, s in p.items()}
                                    for p in self.signs]
        return out


def _pattern_allowed(v: Array, patterns: Sequence[dict[int, int]], tol: float = 1e-12) -> bool:
    scale = max(1e-300, float(np.abs(v).max()))
    for p in patterns:
        if all((int(np.sign(v[k])) if abs(v[k]) > tol * scale else 0) == s
               for k, s in p.items()):
            return True
    return False


@dataclass(frozen=True)
class DecouplingResult:
    """The complete set of decoupling fields of one input set.

    components : the components (see :class:`DecouplingComponent`).
    exact : whether the classification was computed in exact arithmetic.
    tolerance : the numeric tolerance used for rank and zero decisions.
    drag_relevant : twist axes (0-based) whose drag is outside the input span; empty
        for the seed's coordinate inputs (Theorem 5.3).
    certificate : with ``certify=True``, the exact certificate that the components are
        sound and complete (:class:`geoauv.analysis.certify.Certificate`; its
        ``status`` is "certified" or "not certified"); else None.
    """

    inputs: InputSet
    metric: Array
    drag: Array
    linear_damping: Array
    components: tuple[DecouplingComponent, ...]
    exact: bool
    tolerance: float
    drag_relevant: tuple[int, ...]
    notes: tuple[str, ...] = ()
    certificate: Any = None
    _exact_data: Any = field(default=None, repr=False, compare=False)

    @property
    def exact_data(self) -> dict[str, Any] | None:
        """The exact (sympy) data of an exact classification: "metric", "drag",
        "linear damping" and "input wrench directions" (column-scaled), else None."""
        return self._exact_data  # type: ignore[no-any-return]

    @property
    def every_field_decoupling(self) -> bool:
        """True when every field of the input distribution is decoupling."""
        m = self.inputs.rank
        return any(c.kind == "linear" and c.dimension == m and c.signs is None
                   for c in self.components)

    def residual(self, twist: Any) -> dict[str, float]:
        """Relative sizes of the three parts of the decoupling condition at a twist.

        Parameters
        ----------
        twist : array_like (6,)
            The body twist V.

        Returns
        -------
        dict of str to float
            ``input`` (G V ∉ W), ``quadratic`` (the steady-motion wrench
            G∇_V V + D∘V∘|V| ∉ W) and ``linear`` (D_L V ∉ W), each relative.
        """
        v = np.asarray(twist, dtype=float)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise InputError(f"twist: expected 6 finite numbers, found {v!r}")
        g = self.metric
        gv = g @ v
        scale = max(1e-300, float(np.linalg.norm(gv)))
        quad = steady_motion_wrench(g, v, drag=self.drag)
        n = self.inputs.annihilator
        return {
            "input": float(np.linalg.norm(n.T @ gv) / scale),
            "quadratic": float(np.linalg.norm(n.T @ quad)
                               / max(1e-300, scale * float(np.linalg.norm(v)))),
            "linear": float(np.linalg.norm(n.T @ (self.linear_damping @ v)) / scale),
        }

    def is_decoupling(self, twist: Any, tol: float = 1e-8) -> bool:
        """Check the decoupling condition at a twist directly (independent of the
        enumeration of components).

        Parameters
        ----------
        twist : array_like (6,)
            The body twist V.
        tol : float
            Largest relative residual accepted (see :meth:`residual`).

        Returns
        -------
        bool
        """
        return all(x <= tol for x in self.residual(twist).values())

    def families(self) -> list[tuple[str, int, int]]:
        """The components grouped by name: with drag outside the inputs one family (e.g.
        "quadric cone of dimension 3 in {X1, …, X6}") comes in one piece per sign
        pattern of the drag-relevant speeds.

        Returns
        -------
        list of tuple
            (name, dimension, number of pieces), in the order the names first appear.
        """
        out: dict[str, list[int]] = {}
        for c in self.components:
            if c.name in out:
                out[c.name][1] += 1
            else:
                out[c.name] = [c.dimension, 1]
        return [(name, dim, n) for name, (dim, n) in out.items()]

    def spans(self) -> list[Array]:
        """Spans of the components (for Proposition 4.1).

        Returns
        -------
        list of ndarray (6, d)
            One orthonormal basis per component.
        """
        return [c.span for c in self.components]

    def to_json(self, n_samples: int = 3) -> dict[str, Any]:
        """The result as a JSON-ready dict.

        Parameters
        ----------
        n_samples : int
            Sample twists per component.

        Returns
        -------
        dict
            ``inputs``, ``rank``, ``exact``, ``tolerance``, ``every_field_decoupling``,
            ``drag_relevant_axes``, ``components``, ``notes`` and, when certified,
            ``certificate`` (:meth:`geoauv.analysis.certify.Certificate.to_json`).
        """
        rng = np.random.default_rng(0)
        out = {
            "inputs": self.inputs.label,
            "rank": self.inputs.rank,
            "exact": self.exact,
            "tolerance": self.tolerance,
            "every_field_decoupling": self.every_field_decoupling,
            "drag_relevant_axes": [AXIS_NAMES[k] for k in self.drag_relevant],
            "components": [c.to_json(rng, n_samples) for c in self.components],
            "notes": list(self.notes),
        }
        if self.certificate is not None:
            out["certificate"] = self.certificate.to_json()
        return out


# ---------------------------------------------------------------------------
# the setup's linear algebra in either arithmetic (chosen once, by _choose_setup)
# ---------------------------------------------------------------------------
def _normalise_columns(d: Array) -> Array:
    d = np.asarray(d, dtype=float)
    scale = np.abs(d).max(axis=0)
    scale[scale == 0] = 1.0
    return d / scale


class _SetupAlgebra(Protocol):
    """Linear algebra for the setup of the decoupling equations, numeric or exact.

    Matrices are numpy arrays (:class:`_NumericSetup`) or sympy Matrices
    (:class:`_ExactSetup`); :func:`_classify` is written once against this protocol.
    """

    exact: bool

    def matrix(self, values: Array) -> Any:
        """The float data ``values`` (1-D or 2-D) as a matrix of this arithmetic."""

    def inverse(self, a: Any) -> Any:
        """a⁻¹ of a square matrix."""

    def product(self, *factors: Any) -> Any:
        """The matrix product of the factors, left to right."""

    def transpose(self, a: Any) -> Any:
        """aᵀ."""

    def span_and_annihilator(self, directions: Any) -> tuple[Any, Any]:
        """Bases of the column span W of ``directions`` and of W⊥."""

    def echelon(self, t: Any) -> tuple[Any, list[int]]:
        """Basis y_i of span(t) with y_i[p_j] = δ_ij for pivot rows p."""

    def null(self, c: Any) -> Any:
        """Basis of the null space of c (identity when c is zero)."""

    def rows(self, a: Any, rows: list[int]) -> Any:
        """The sub-matrix of the given rows."""

    def is_zero(self, form: Any, threshold: float) -> bool:
        """Whether a form vanishes (exactly, or up to ``threshold``)."""

    def to_float(self, a: Any) -> Array:
        """The matrix as a float array."""


class _NumericSetup:
    """Floating-point linear algebra for the setup of the equations."""

    exact = False

    def __init__(self, tol: float) -> None:
        self.tol = tol

    def matrix(self, values: Array) -> Array:
        return np.asarray(values, dtype=float)

    def inverse(self, a: Array) -> Array:
        return np.asarray(np.linalg.inv(a), dtype=np.float64)

    def product(self, *factors: Array) -> Array:
        return functools.reduce(np.matmul, factors)

    def transpose(self, a: Array) -> Array:
        return a.T

    def span_and_annihilator(self, directions: Array) -> tuple[Array, Array]:
        u, s, _ = np.linalg.svd(directions, full_matrices=True)
        r = int(np.sum(s > 1e-9 * max(1.0, s[0]))) if s.size else 0
        return u[:, :r], u[:, r:]

    def echelon(self, t: Array) -> tuple[Array, list[int]]:
        from scipy.linalg import qr

        if t.shape[1] == 0:
            return t, []
        _, _, piv = qr(t.T, pivoting=True)
        p = sorted(int(i) for i in piv[: t.shape[1]])
        return t @ np.linalg.inv(t[p, :]), p

    def null(self, c: Array) -> Array:
        if c.size == 0 or np.abs(c).max() <= self.tol:
            return np.eye(c.shape[1])
        _, s, vt = np.linalg.svd(c)
        r = int(np.sum(s > self.tol * max(1.0, s[0])))
        return vt[r:].T

    def rows(self, a: Array, rows: list[int]) -> Array:
        return a[rows, :]

    def is_zero(self, form: Array, threshold: float) -> bool:
        return not float(np.abs(form).max()) > threshold

    def to_float(self, a: Any) -> Array:
        return np.asarray(a, dtype=float)


def _field_dm(a: Any) -> Any:
    """A sympy Matrix as a DomainMatrix over the field of its entries (QQ or QQ<α>)."""
    return a.to_DM(extension=True).to_field()


class _ExactSetup:
    """Exact linear algebra (sympy) for the setup of the equations.

    Float data are read as the simple exact numbers they are the rounding of
    (:func:`~geoauv.geometry.arithmetic.exact_matrix`: short decimals, and for a forced
    exact mode also fractions and multiples of √2, √3, √6).  Bases are chosen by largest
    pivot (the pivots of a column-pivoted QR of the float matrix), so that their float
    versions are as well conditioned as the numeric setup's.
    """

    exact = True

    def __init__(self, kinds: str = "decimal") -> None:
        self.kinds = kinds
        self.data: dict[str, Any] | None = None

    def matrix(self, values: Array, name: str = "data",
               labels: Sequence[str] | None = None) -> Any:
        return exact_matrix(values, name, self.kinds, labels)

    def inverse(self, a: Any) -> Any:
        return a.inv()

    def product(self, *factors: Any) -> Any:
        return functools.reduce(lambda a, b: a * b, factors)

    def transpose(self, a: Any) -> Any:
        return a.T

    def span_and_annihilator(self, directions: Any) -> tuple[Any, Any]:
        import sympy

        if directions.shape[1] == 0 or directions.is_zero_matrix:
            return sympy.zeros(6, 0), sympy.eye(6)
        dm = _field_dm(directions)
        _, piv = dm.rref()
        span = dm.extract(list(range(dm.shape[0])), list(piv)).to_Matrix()
        return span, self.null(directions.T)

    def echelon(self, t: Any) -> tuple[Any, list[int]]:
        from scipy.linalg import qr

        if t.shape[1] == 0:
            return t, []
        _, _, piv = qr(self.to_float(t).T, pivoting=True)
        p = sorted(int(i) for i in piv[: t.shape[1]])
        dm = _field_dm(t)
        cols = list(range(t.shape[1]))
        square = dm.extract(p, cols)
        if square.rank() < t.shape[1]:  # float pivots failed on an exact tie: in order
            p = list(dm.transpose().rref()[1])
            square = dm.extract(p, cols)
        return (dm * square.inv()).to_Matrix(), p

    def null(self, c: Any) -> Any:
        """Null-space basis N with N[free, :] = I, the pivot columns chosen by size."""
        import sympy
        from scipy.linalg import qr

        n = c.shape[1]
        if c.shape[0] == 0 or c.is_zero_matrix:
            return sympy.eye(n)
        reduced, piv = _field_dm(c).rref()
        r = len(piv)
        if r == n:
            return sympy.zeros(n, 0)
        rows = reduced.extract(list(range(r)), list(range(n)))  # independent rows of c
        _, _, order = qr(np.array(rows.to_Matrix().tolist(), dtype=float), pivoting=True)
        pivots = sorted(int(i) for i in order[:r])
        if rows.extract(list(range(r)), pivots).rank() < r:
            pivots = list(piv)
        free = [j for j in range(n) if j not in pivots]
        solved = (-rows.extract(list(range(r)), pivots).inv()
                  * rows.extract(list(range(r)), free)).to_Matrix()
        out = sympy.zeros(n, len(free))
        for k, j in enumerate(free):
            out[j, k] = 1
        for i, j in enumerate(pivots):
            for k in range(len(free)):
                out[j, k] = solved[i, k]
        return out

    def rows(self, a: Any, rows: list[int]) -> Any:
        return a[rows, :]

    def is_zero(self, form: Any, threshold: float) -> bool:
        return bool(form.is_zero_matrix)

    def to_float(self, a: Any) -> Array:
        if not a.shape[1]:
            return np.zeros((a.shape[0], 0))
        return np.array(a.tolist(), dtype=float)


# ---------------------------------------------------------------------------
def decoupling_fields(
    vehicle: Vehicle | Array,
    inputs: InputSet | Sequence[int] | Array,
    *,
    drag: Any = None,
    linear_damping: Any = None,
    exact: bool | str = "auto",
    tol: float = 1e-9,
    certify: bool = False,
) -> DecouplingResult:
    """The complete set of decoupling vector fields of an input set.

    Parameters
    ----------
    vehicle : a Vehicle (its metric, zero-speed quadratic drag and linear damping are
        used) or a (6, 6) metric G (then no damping unless given).
    inputs : an InputSet, a list of 1-based body axes (the seed's coordinate inputs,
        e.g. [3, 4, 5]) or a (6, m) array of wrench directions.
    drag : (6,) quadratic drag coefficients D_i, overriding the vehicle's.
    linear_damping : (6, 6) D_L, overriding the vehicle's.
    exact : True (sympy: every float is read as the simple number it is the rounding
        of — a short decimal, a fraction with denominator ≤ 10⁴ or such a multiple of
        √2, √3, √6 (:func:`~geoauv.geometry.arithmetic.exact_number`) — and InputError
        when a number is none of these or the exact structure (rank and annihilator of
        the input directions, the fields kept by linear damping) differs from the
        numeric one: exact arithmetic would solve a different problem), False
        (floating point with tolerance ``tol``) or "auto" (exact when sympy is
        installed and every number is, or is the rounding of, a short decimal, as in
        the presets' coordinate cases).
    tol : numeric tolerance (relative) for rank and zero decisions.
    certify : also certify the answer exactly (:func:`geoauv.analysis.certify.certify`,
        needs sympy): the classification then runs in exact arithmetic ("auto" is
        read as True: InputError when the data are not exact) and
        ``result.certificate`` says whether the components are sound and complete.

    Returns
    -------
    DecouplingResult

    Raises
    ------
    InputError
        Malformed data; exact arithmetic (``exact=True`` or ``certify``) on data that are
        not exact.
    MissingDependencyError
        ``exact=True`` or ``certify`` without sympy (the ``exact`` extra).
    """
    if certify:
        require("sympy", "the certificate of a decoupling analysis (certify)", "exact")
        if exact is False:
            raise InputError("certify: expected exact arithmetic (exact True or 'auto'), "
                             "found exact=False")
        exact = True
    if isinstance(vehicle, Vehicle):
        metric = np.array(vehicle.metric, dtype=float)
        d_q = (np.array(vehicle.quadratic_damping.at_zero_speed(), dtype=float)
               if drag is None else np.asarray(drag, dtype=float))
        d_l = (np.array(vehicle.linear_damping, dtype=float) if linear_damping is None
               else np.asarray(linear_damping, dtype=float))
    else:
        metric = np.asarray(vehicle, dtype=float)
        if metric.shape != (6, 6) or not np.all(np.isfinite(metric)):
            raise InputError(f"metric: expected a finite (6, 6) matrix, found {metric.shape}")
        if not np.allclose(metric, metric.T) or np.linalg.eigvalsh(metric)[0] <= 0:
            raise InputError("metric: expected a symmetric positive-definite matrix, "
                             "found one that is not")
        d_q = np.zeros(6) if drag is None else np.asarray(drag, dtype=float)
        d_l = np.zeros((6, 6)) if linear_damping is None else np.asarray(linear_damping,
                                                                          dtype=float)
    if isinstance(inputs, InputSet):
        iset = inputs
    elif isinstance(inputs, np.ndarray) and inputs.ndim == 2:
        iset = input_set(directions=inputs)
    else:
        iset = input_set(axes=list(inputs))  # type: ignore[arg-type]
    if d_q.shape != (6,) or np.any(d_q < 0):
        raise InputError(f"drag: expected 6 non-negative numbers, found {d_q}")
    directions = _normalise_columns(iset.directions)
    labels = None
    if iset.thrusters is not None:
        names = ([t.name for t in vehicle.thrusters] if isinstance(vehicle, Vehicle)
                 else [f"T{k + 1}" for k in range(max(iset.thrusters) + 1)])
        labels = [f"the wrench of {names[k]}" for k in iset.thrusters]
    algebra = _choose_setup(exact, {"metric": metric, "drag": d_q, "linear damping": d_l,
                                    "input wrench directions": directions}, labels, tol,
                            "certify" if certify else "exact")
    use_exact = algebra.exact
    notes: list[str] = []
    try:
        comps, relevant, empty = _classify(algebra, metric, d_q, d_l, directions, tol)
    except OverflowError as exc:  # sympy's number theory on huge exact numbers
        raise NumericalError(f"exact arithmetic overflowed ({exc}); use floating point "
                             "(exact=False, --exact no)") from None
    if empty:
        notes.append(f"of the 3^{len(relevant)} sign patterns of the drag-relevant speeds, "
                     f"{sum(empty.values())} (or pieces of them) hold no decoupling field "
                     "beyond 0 and are left out: " + "; ".join(
                         f"{n} where {CAUSES[cause]}" for cause, n in sorted(empty.items())))
    if relevant:
        notes.append("drag acts outside the input span on "
                      + ", ".join(AXIS_NAMES[k] for k in relevant)
                      + ": components carry sign restrictions (a field may be decoupling "
                        "while its reverse is not)")
    result = DecouplingResult(iset, metric, d_q, d_l, tuple(comps), use_exact, tol,
                              tuple(relevant), tuple(notes),
                              _exact_data=getattr(algebra, "data", None))
    if certify:
        from .certify import certify as make_certificate

        result = dataclasses.replace(result, certificate=make_certificate(result))
    return result


def _choose_setup(exact: bool | str, data: dict[str, Array], labels: list[str] | None,
                  tol: float, purpose: str = "exact") -> _SetupAlgebra:
    """The arithmetic of the setup: exact only on exact data.

    "auto" is exact when sympy is installed and every number is (the rounding of) a
    short decimal (then the decimals are the data); True reads the floats as the
    simple numbers they are the rounding of (:func:`exact_matrix`) and refuses
    (InputError) data that are not, or whose exact structure differs from the numeric
    one (:func:`_structure_mismatch`); False is floating point.  ``purpose`` names
    the request in the error ("exact" or "certify").
    """
    numeric = _NumericSetup(tol)
    if isinstance(exact, str) and exact == "auto":
        if not exact_representable(*data.values()):
            return numeric
        forced = False
    elif isinstance(exact, bool | np.bool_):
        if not exact:
            return numeric
        forced = True
        require("sympy", "exact decoupling analysis", "exact")
    else:
        raise InputError(f"exact: expected True, False or 'auto', found {exact!r}")
    la = _ExactSetup("algebraic" if forced else "decimal")
    advice = ("exact arithmetic on the decimals would solve a different problem (use "
              "floating point)" if purpose == "exact" else
              "the certificate needs exact data (e.g. a layout of short decimals)")
    try:
        exact_data = {name: la.matrix(values, name,
                                      labels if name == "input wrench directions" else None)
                      for name, values in data.items()}
    except InputError as exc:
        if forced:
            raise InputError(f"{purpose}: {exc}; {advice}") from None
        return numeric
    # short decimals are the data themselves: their exact structure is the truth; a
    # forced reading of other floats must reproduce the numeric decisions
    problem = _structure_mismatch(la, exact_data, numeric, data) if forced else None
    if problem is not None:
        raise InputError(f"{purpose}: {problem}; {advice}")
    la.data = exact_data
    return la


def _structure_mismatch(la: _ExactSetup, exact_data: dict[str, Any], numeric: _NumericSetup,
                        data: dict[str, Array]) -> str | None:
    """How the exact data's structure differs from the numeric decisions, or None.

    Compares the rank and the annihilator W⊥ of the input wrench directions, and the
    number of input fields D_L keeps inside W, between the two arithmetics.
    """
    dirs_f = data["input wrench directions"]
    _, ann_f = numeric.span_and_annihilator(dirs_f)
    _, ann_e = la.span_and_annihilator(exact_data["input wrench directions"])
    if ann_e.shape[1] != ann_f.shape[1]:
        return (f"the input wrench directions have rank {6 - ann_e.shape[1]} exactly but "
                f"{6 - ann_f.shape[1]} numerically")
    if ann_f.shape[1]:
        q, _ = np.linalg.qr(la.to_float(ann_e))
        gap = float(np.linalg.norm(q - ann_f @ (ann_f.T @ q), 2))
        if gap > 1e-6:
            return (f"the exact annihilator of the input wrench directions is {gap:.1e} "
                    "away from the numeric one")
    dims = []
    for alg, values in ((numeric, data), (la, exact_data)):
        g = alg.matrix(values["metric"]) if alg is numeric else values["metric"]
        dl = alg.matrix(values["linear damping"]) if alg is numeric else values["linear damping"]
        dirs = values["input wrench directions"]
        w_span, ann = alg.span_and_annihilator(dirs)
        y, _ = alg.echelon(alg.product(alg.inverse(g), w_span))
        dims.append(alg.null(alg.product(alg.transpose(ann), dl, y)).shape[1])
    if dims[0] != dims[1]:
        return (f"linear damping keeps {dims[1]} input fields in the input span exactly but "
                f"{dims[0]} numerically")
    return None


def _classify(la: _SetupAlgebra, metric: Array, d_q: Array, d_l: Array, directions: Array,
              tol: float) -> tuple[list[DecouplingComponent], list[int], dict[str, int]]:
    g, dl, dirs = la.matrix(metric), la.matrix(d_l), la.matrix(directions)
    dq = la.matrix(d_q[None, :])
    dq_list = [dq[0, j] for j in range(6)]
    g_inv = la.inverse(g)
    w_span, ann = la.span_and_annihilator(dirs)
    y, _pivots = la.echelon(la.product(g_inv, w_span))
    ann_f = la.to_float(ann)
    # linear damping must map the fields into W: restrict to that subspace
    yk = la.product(y, la.null(la.product(la.transpose(ann), dl, y)))
    yk_f = la.to_float(yk)
    m = yk_f.shape[1]
    if m == 0:
        return [], [], {}
    n_dirs = ann.shape[1]
    # quadratic forms of the ideal-fluid part: A_k(u, v) = n_k · σ(u, v), σ the
    # steady-motion wrench polarised (G∇_V V = −ad_Vᵀ G V on the diagonal)
    cols = [yk[:, a] for a in range(m)]
    base_forms = [_form_matrix(la, g, ann[:, kk], cols) for kk in range(n_dirs)]
    relevant = [j for j in range(6)
                if n_dirs and float(d_q[j]) != 0.0 and np.abs(ann_f[j, :]).max() > tol
                and np.abs(yk_f[j, :]).max() > tol]
    # absolute scale of the forms: the quadratic solver only sees relative sizes, so
    # forms that vanish up to rounding must be removed here (a field like pure yaw
    # would otherwise be lost to a 1e-17 "definite" form)
    scale = (float(np.abs(metric).max()) + float(np.abs(d_q).max())) * max(
        1e-300, float(np.abs(yk_f).max()) ** 2)

    def clean(forms: list[Any]) -> list[Any]:
        return [f for f in forms if not la.is_zero(f, tol * scale)]

    if not relevant:
        cones = real_cone_components(clean(base_forms), exact=la.exact, tol=tol, m=m)
        return [_component(cone, yk_f, yk if la.exact else None, None, m)
                for cone in cones], [], {}
    # drag outside the input span: one system per sign pattern of the relevant axes;
    # a piece with no point of its pattern's strict signs is dropped, its reason counted
    pieces: dict[Any, tuple[ConeComponent, Any, list[dict[int, int]],
                            list[SignRegion]]] = {}
    empty: dict[str, int] = {}
    for pattern in itertools.product((-1, 0, 1), repeat=len(relevant)):
        zero_rows = [j for j, s in zip(relevant, pattern, strict=True) if s == 0]
        kz = la.null(la.rows(yk, zero_rows)) if zero_rows else None
        sub = yk if kz is None else la.product(yk, kz)
        sub_f = la.to_float(sub)
        if sub_f.shape[1] == 0:
            continue
        strict = [(j, s) for j, s in zip(relevant, pattern, strict=True) if s != 0]
        if strict and not has_interior(np.array([s * sub_f[j, :] for j, s in strict])):
            empty["no-signs"] = empty.get("no-signs", 0) + 1
            continue                  # no twist of this subspace has the strict signs
        forms = []
        for kk in range(n_dirs):
            nk = ann[:, kk]
            a_k = (base_forms[kk] if kz is None
                   else la.product(la.transpose(kz), base_forms[kk], kz))
            dd = [nk[j] * dq_list[j] * s for j, s in zip(relevant, pattern, strict=True)
                  if s != 0]
            rows = [j for j, s in zip(relevant, pattern, strict=True) if s != 0]
            if rows:
                a_k = a_k + _diag_form(la, sub, rows, dd)
            forms.append(a_k)
        cones = real_cone_components(clean(forms), exact=la.exact, tol=tol,
                                     m=sub_f.shape[1])
        pat = dict(zip(relevant, pattern, strict=True))
        for cone in cones:
            comp_tw = sub_f @ cone.basis
            region = _sign_region(cone, sub_f, pat)
            if region.empty:
                empty[region.cause] = empty.get(region.cause, 0) + 1
                continue
            key = _span_key(comp_tw, cone, sub_f)
            if key in pieces:
                pieces[key][2].append(pat)
                pieces[key][3].append(region)
            else:
                pieces[key] = (cone, sub, [pat], [region])
    out = []
    for cone, sub, pats, regions in pieces.values():
        sub_f = la.to_float(sub)
        out.append(_component(cone, sub_f, sub if la.exact else None, pats, m,
                              tuple(regions)))
    return out, relevant, empty


def _form_matrix(la: _SetupAlgebra, g: Any, nk: Any, cols: list[Any]) -> Any:
    """Symmetric matrix of the quadratic form h ↦ n_k · σ(V), V = Σ h_a y_a, σ the
    ideal-fluid steady-motion wrench G∇_V V (:func:`steady_motion_wrench`)."""
    m = len(cols)
    entries: dict[tuple[int, int], Any] = {}
    for i in range(m):
        for j in range(i, m):
            w = steady_motion_wrench(g, cols[i], None if i == j else cols[j])
            entries[i, j] = (nk.T * w)[0] if la.exact else float(nk @ w)
    if la.exact:
        import sympy

        return sympy.Matrix(m, m, lambda i, j: entries[min(i, j), max(i, j)])
    return np.array([[entries[min(i, j), max(i, j)] for j in range(m)] for i in range(m)])


def _diag_form(la: _SetupAlgebra, sub: Any, rows: list[int], coeffs: list[Any]) -> Any:
    """Σ_j c_j v_j² on V = sub · z as a symmetric matrix in z."""
    out = la.matrix(np.zeros((sub.shape[1], sub.shape[1])))
    for j, cj in zip(rows, coeffs, strict=True):
        r = la.rows(sub, [j])
        out = out + (cj if la.exact else float(cj)) * la.product(la.transpose(r), r)
    return out


def _sign_region(cone: ConeComponent, sub_f: Array, pattern: dict[int, int] | None
                 ) -> SignRegion:
    """The cone's points with the pattern's strict signs, decided and prepared without
    sampling (:func:`geoauv.analysis.quadrics.regions.sign_region`)."""
    strict = {} if pattern is None else {j: s for j, s in pattern.items() if s != 0}
    tw = sub_f @ cone.orthonormal_basis
    rows = np.array([strict[j] * tw[j, :] for j in strict]).reshape(len(strict),
                                                                    tw.shape[1])
    return sign_region(cone.kind, cone.orthonormal_forms, rows, dimension=cone.dimension)


def _span_key(comp_tw: Array, cone: ConeComponent, sub_f: Array) -> Any:
    q, _ = np.linalg.qr(comp_tw) if comp_tw.shape[1] else (comp_tw, None)
    proj = np.round(q @ q.T, 8) if comp_tw.shape[1] else np.zeros((6, 6))
    forms = tuple(np.round(f / max(1e-300, np.abs(f).max()), 8).tobytes() for f in cone.forms)
    return (cone.kind, proj.tobytes(), forms)


def _component(cone: ConeComponent, sub_f: Array, sub_exact: Any,
               patterns: list[dict[int, int]] | None, m_total: int,
               regions: tuple[SignRegion, ...] = ()) -> DecouplingComponent:
    tw = sub_f @ cone.basis
    q, _ = np.linalg.qr(tw)
    span = q[:, : tw.shape[1]]
    if patterns is not None and all(all(v == 0 for v in p.values()) for p in patterns):
        patterns = None  # the component lies where the drag-relevant speeds vanish
        regions = ()
    if not regions:
        regions = (_sign_region(cone, sub_f, None),)
    eqs, param = _readable(cone, sub_f, sub_exact)
    name = _name(cone, tw, m_total)
    return DecouplingComponent(
        kind=cone.kind, dimension=cone.dimension, name=name, span=span,
        equations=tuple(eqs), parametrization=param,
        signs=None if patterns is None else tuple(patterns), _cone=cone, _to_twist=sub_f,
        _regions=regions,
        _to_twist_exact=sub_exact)


def _support(tw: Array) -> list[int]:
    return [i for i in range(6) if np.abs(tw[i, :]).max() > 1e-10]


def _name(cone: ConeComponent, tw: Array, m_total: int) -> str:
    supp = _support(tw)
    coordinate_aligned = np.linalg.matrix_rank(tw[supp, :]) == len(supp) == tw.shape[1]
    fields = "{" + ", ".join(_SEED_NAMES[i] for i in supp) + "}"
    if cone.kind == "linear":
        if tw.shape[1] == m_total and m_total > 1:
            prefix = "every field of the input distribution"
            return prefix + (f" {fields}" if coordinate_aligned else "")
        if coordinate_aligned:
            if len(supp) == 1:
                return f"pure {AXIS_NAMES[supp[0]]} ({_SEED_NAMES[supp[0]]})"
            if len(supp) == 2 and supp[1] == supp[0] + 3:
                return f"axial {AXIS_NAMES[supp[0]]} + {AXIS_NAMES[supp[1]]} {fields}"
            if len(supp) == 3 and sorted(i % 3 for i in supp) == [0, 1, 2]:
                return f"coordinate {fields}"
            return f"span {fields}"
        return f"linear subspace of dimension {tw.shape[1]} in {fields}"
    if cone.kind == "quadric":
        return f"quadric cone of dimension {cone.dimension} in {fields}"
    return f"intersection of quadrics, dimension {cone.dimension}, in {fields}"


def _readable(cone: ConeComponent, sub_f: Array, sub_exact: Any) -> tuple[list[str], str]:
    """Equations and parametrisation in the twist coordinates v1..v6."""
    if sub_exact is not None and cone.basis_exact is not None:
        return _readable_exact(cone, sub_exact)
    tw = sub_f @ cone.basis
    eqs = []
    # linear part: the annihilator of the span in twist space, in echelon form
    u, s, vt = np.linalg.svd(tw.T)
    r = int(np.sum(s > 1e-10 * max(1.0, s[0]))) if s.size else 0
    ann = vt[r:]
    if ann.size:
        from scipy.linalg import qr

        _, _, piv = qr(ann, pivoting=True)
        p = sorted(int(i) for i in piv[: ann.shape[0]])
        ech = np.linalg.solve(ann[:, p], ann)
        for row in ech:
            eqs.append(_linear_text(row) + " = 0")
    # quadratic part, in pivot twist coordinates of the span
    if cone.forms:
        from scipy.linalg import qr

        _, _, piv = qr(tw.T, pivoting=True)
        q = sorted(int(i) for i in piv[: tw.shape[1]])
        minv = np.linalg.inv(tw[q, :])
        for f in cone.forms:
            fq = minv.T @ f @ minv
            fq = fq / np.abs(fq).max()
            eqs.append(_quadratic_text(fq, [TWIST_NAMES[i] for i in q]) + " = 0")
    # each direction scaled to its largest component 1, round-off components shown as 0
    dirs = [direction(tw[:, k] / np.abs(tw[:, k]).max()) for k in range(tw.shape[1])]
    params = "V = " + " + ".join(
        f"{chr(97 + k)}·({', '.join(fmt(x) for x in d)})" for k, d in enumerate(dirs))
    if cone.forms:
        params += " with the quadratic equation(s) above"
    return eqs, params


def _readable_exact(cone: ConeComponent, sub_exact: Any) -> tuple[list[str], str]:
    import sympy

    v = sympy.symbols(" ".join(TWIST_NAMES))
    # in the number field of the entries (sympy DomainMatrix): fast, and every entry
    # comes out in the canonical form a + b·√k rather than as nested fractions
    left, right = sub_exact.to_DM(extension=True).unify(cone.basis_exact.to_DM(extension=True))
    tw_dm = (left * right).to_field()
    tw = tw_dm.to_Matrix()
    eqs = []
    ann = tw_dm.transpose().nullspace()
    if ann.shape[0]:
        a = ann.rref()[0].to_Matrix()
        for row in range(a.rows):
            if any(x != 0 for x in a[row, :]):
                expr = sum(a[row, i] * v[i] for i in range(6))
                eqs.append(f"{sympy.sstr(sympy.expand(expr))} = 0")
    if cone.forms_exact:
        _, pivots = tw_dm.transpose().rref()
        q = list(pivots)
        minv = tw_dm.extract(q, list(range(tw.cols))).inv()
        y = sympy.Matrix([v[i] for i in q])
        for f in cone.forms_exact:
            f_dm, m_dm = f.to_DM(extension=True).unify(minv)
            reduced = (m_dm.transpose() * f_dm * m_dm).to_Matrix()
            expr = sympy.expand((y.T * reduced * y)[0])
            expr = sympy.factor_terms(expr)
            eqs.append(f"{sympy.sstr(_primitive(expr))} = 0")
    params = "V = " + " + ".join(
        f"{chr(97 + k)}·({', '.join(sympy.sstr(x) for x in tw[:, k])})" for k in range(tw.cols))
    if cone.forms_exact:
        params += " with the quadratic equation(s) above"
    return eqs, params


def _primitive(expr: Any) -> Any:
    import sympy

    try:
        poly = sympy.Poly(expr)
        _, prim = poly.primitive()
        return prim.as_expr()
    except sympy.PolynomialError:
        return expr


def _linear_text(row: Array) -> str:
    terms = []
    for i, c in enumerate(direction(row)):     # round-off coefficients are no terms
        if c:
            terms.append(f"{c:+.6g}*{TWIST_NAMES[i]}")
    text = " ".join(terms).lstrip("+")
    return text.replace("1*", "") if text.startswith("1*") else text


def _quadratic_text(f: Array, names: list[str]) -> str:
    terms = []
    d = f.shape[0]
    top = max(1e-300, float(np.max(np.abs(f)))) if f.size else 1.0
    for i in range(d):
        for j in range(i, d):
            c = f[i, i] if i == j else 2 * f[i, j]
            if abs(c) > DIRECTION_RESOLUTION * top:   # round-off is no term
                mon = f"{names[i]}^2" if i == j else f"{names[i]}*{names[j]}"
                terms.append(f"{c:+.6g}*{mon}")
    return " ".join(terms).lstrip("+") or "0"
