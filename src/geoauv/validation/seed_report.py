"""Compare the computed decoupling fields with the seed's claims, case by case.

For each of the 63 coordinate input sets S the complete set of decoupling fields is
computed with :func:`geoauv.analysis.decoupling.decoupling_fields` (ideal fluid:
Theorem 5.3 says coordinate drag changes nothing) and compared with the seed's claim
(:mod:`geoauv.validation.seed_claims`) by two independent sampling tests:

(a) *seed claims too much*: random points of each claimed coordinate subspace (random
    coefficients on its support) are tested with :meth:`DecouplingResult.is_decoupling`,
    a direct evaluation of the decoupling condition that does not use the enumerated
    components; one failure refutes the claimed family;
(b) *seed misses solutions*: random points of each computed component are tested for
    membership in the union of the claimed subspaces (a twist lies in the coordinate
    subspace with support F iff its coordinates outside F vanish); one point outside
    means the seed missed decoupling fields.

:func:`independent_check` confirms a disagreement without the decoupling code at all:
the wrench that holds a constant body twist V is computed by the dynamics model
(:func:`geoauv.dynamics.inverse_dynamics`) and its part outside the input span is
reported; then the vehicle is simulated (:func:`geoauv.simulation.simulate`) under the
in-span part of the rest-to-rest wrench for g0·exp(s(t)V) and the pose error reported.

``python -m geoauv.validation.seed_report`` (or ``scripts/seed_report.py``) writes
docs/seed-comparison.md.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..analysis.decoupling import DecouplingComponent, DecouplingResult, decoupling_fields
from ..dynamics import inverse_dynamics
from ..errors import InputError
from ..geometry import se3
from ..geometry.connection import connection_table, modified_covariant_derivative
from ..geometry.pose import Pose
from ..io import write_text
from ..simulation import simulate
from ..vehicle import load_vehicle
from ..vehicle.model import QuadraticDamping, Vehicle
from .seed_claims import (
    ALL_INPUT_SETS,
    DRAG_SIGN_EQ_2_85,
    SEED_CLAIMS,
    SEED_CLAIMS_SYMMETRIC,
    TABLE_4_ENTRIES,
    SeedClaim,
    eq_5_45_heave_control,
)

__all__ = [
    "ComponentSummary",
    "FamilyFailure",
    "MissedComponent",
    "CaseComparison",
    "IndependentCheck",
    "compare_with_seed",
    "claims_for_metric",
    "independent_check",
    "vehicle_with_metric",
    "notation_checks",
    "render_markdown",
    "REPORT_METRICS",
    "main",
]

Array = NDArray[np.float64]

#: Relative size below which a twist coordinate counts as zero (membership test (b)).
ZERO_TOL = 1e-9


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ComponentSummary:
    """A computed component, for display: name, kind, dimension, equations in v1..v6,
    and its support when it is a coordinate subspace (else None)."""

    name: str
    kind: str
    dimension: int
    equations: tuple[str, ...]
    coordinate_support: tuple[int, ...] | None


@dataclass(frozen=True)
class FamilyFailure:
    """A claimed coordinate subspace that is not decoupling: ``failures`` of ``samples``
    random points failed the direct check; ``example`` is one (unit) failing twist and
    ``residual`` its residuals (:meth:`DecouplingResult.residual`)."""

    family: tuple[int, ...]
    failures: int
    samples: int
    example: Array
    residual: dict[str, float]


@dataclass(frozen=True)
class MissedComponent:
    """A computed component not covered by the claim: ``outside`` of ``samples`` random
    points of it lie in none of the claimed subspaces; ``example`` is one of them."""

    name: str
    equations: tuple[str, ...]
    outside: int
    samples: int
    example: Array


@dataclass(frozen=True)
class CaseComparison:
    """The comparison for one input set S (1-based axes).

    computed : the computed components.  claimed : the seed's claim.
    agrees : no claimed family fails and no computed component is missed.
    seed_too_much / seed_missing : the evidence, see (a) and (b) in the module docstring.
    note : remarks (Theorem 5.2's differing version and how it fares, consistency).
    theorem_agrees : the same verdict for ``claimed.theorem_families`` (None if absent).
    seconds : time of the exact classification; exact : whether it was exact.
    certificate : the status of its exact certificate ("certified" or "not certified",
        :mod:`geoauv.analysis.certify`), None when not certified on request.
    """

    inputs: tuple[int, ...]
    computed: list[ComponentSummary]
    claimed: SeedClaim
    agrees: bool
    seed_too_much: list[FamilyFailure]
    seed_missing: list[MissedComponent]
    note: str
    theorem_agrees: bool | None = None
    theorem_too_much: list[FamilyFailure] = field(default_factory=list)
    theorem_missing: list[MissedComponent] = field(default_factory=list)
    seconds: float = 0.0
    exact: bool = False
    certificate: str | None = None


@dataclass(frozen=True)
class IndependentCheck:
    """Dynamics- and simulation-based check of one twist V for one input set.

    wrench : (6,) w = inverse_dynamics(R, V, 0) = −ad_Vᵀ G V, the wrench holding ξ ≡ V.
    wrench_out_of_span : (6,) its part outside the input span W.
    momentum_out_of_span : (6,) the part of G V outside W (nonzero: V ∉ Y, no input can
        accelerate along V).
    relative_out_of_span : max(|w_⊥| / |G V|·|V|, |(G V)_⊥| / |G V|) — dimensionless.
    decoupling : relative_out_of_span ≤ tol (both conditions of Corollary 4.1 hold).
    position_error, rotation_error : final pose error (m, rad) of the simulation driven
        by the in-span part of the rest-to-rest wrench, against g0·exp(s(T) V).
    max_position_error, max_rotation_error : the largest errors along the run.
    max_applied_wrench : largest |wrench| applied during the simulation.
    status : the simulation's status.
    """

    inputs: tuple[int, ...]
    twist: Array
    wrench: Array
    wrench_out_of_span: Array
    momentum_out_of_span: Array
    relative_out_of_span: float
    decoupling: bool
    position_error: float
    rotation_error: float
    max_position_error: float
    max_rotation_error: float
    max_applied_wrench: float
    duration: float
    distance: float
    status: str

    @property
    def out_of_span_norm(self) -> float:
        """|w_⊥| in mixed units (N, N·m)."""
        return float(np.linalg.norm(self.wrench_out_of_span))

    def summary(self) -> str:
        """One line of text with the check's numbers.

        Returns
        -------
        str
            Inputs, twist, out-of-span wrench and momentum, simulated pose errors.
        """
        v = ", ".join(f"{x:.6g}" for x in self.twist)
        return (f"S = {self.inputs}, V = ({v}): |w_out| = {self.out_of_span_norm:.6g} "
                f"(|w| = {np.linalg.norm(self.wrench):.6g}, relative "
                f"{self.relative_out_of_span:.3g}); |(GV)_out| = "
                f"{np.linalg.norm(self.momentum_out_of_span):.3g}; simulated final error "
                f"{self.position_error:.3g} m, {math.degrees(self.rotation_error):.3g}° (max "
                f"along the run {self.max_position_error:.3g} m, "
                f"{math.degrees(self.max_rotation_error):.3g}°)")


# ---------------------------------------------------------------------------------------
# the comparison
# ---------------------------------------------------------------------------------------
def claims_for_metric(metric: ArrayLike, rtol: float = 1e-12) -> dict[tuple[int, ...],
                                                                       SeedClaim]:
    """The seed's claims that apply to a metric: :data:`SEED_CLAIMS` for a kinetically
    unique diagonal metric (six distinct entries), :data:`SEED_CLAIMS_SYMMETRIC` for
    diag(m, m, m, j, j, j).

    Parameters
    ----------
    metric : array_like (6, 6)
        A diagonal metric.
    rtol : float
        Relative tolerance deciding which diagonal entries are equal.

    Returns
    -------
    dict of tuple of int to SeedClaim
        The claims per input set (axes 1..6 as the seed numbers them).

    Raises
    ------
    InputError
        For other metrics: the seed states nothing complete about them.
    """
    g = np.asarray(metric, dtype=float)
    if g.shape != (6, 6):
        raise InputError(f"metric: expected a (6, 6) matrix, found shape {g.shape}")
    d = np.diag(g)
    scale = float(np.abs(d).max())
    if np.abs(g - np.diag(d)).max() > rtol * scale:
        raise InputError("metric: the seed's claims are for a diagonal metric, found "
                         "off-diagonal entries")
    close = np.abs(d[:, None] - d[None, :]) <= rtol * scale
    if close.sum() == 6:
        return SEED_CLAIMS
    if close[:3, :3].all() and close[3:, 3:].all():
        return SEED_CLAIMS_SYMMETRIC
    raise InputError("metric: the seed's case-by-case claims cover kinetically unique "
                     "metrics (six distinct entries) and, through its remarks, "
                     "diag(m, m, m, j, j, j); found a partially symmetric metric "
                     f"{d.tolist()}")


def _summary(c: DecouplingComponent) -> ComponentSummary:
    span = c.span
    supp = tuple(int(i) + 1 for i in range(6) if np.abs(span[i, :]).max() > 1e-10)
    aligned = c.kind == "linear" and len(supp) == span.shape[1]
    return ComponentSummary(c.name, c.kind, c.dimension, tuple(c.equations),
                            supp if aligned else None)


def _in_union(v: Array, families: Sequence[tuple[int, ...]]) -> bool:
    scale = max(1e-300, float(np.abs(v).max()))
    for fam in families:
        outside = [i for i in range(6) if i + 1 not in fam]
        if not outside or np.abs(v[outside]).max() <= ZERO_TOL * scale:
            return True
    return False


def _test_families(result: DecouplingResult, families: Sequence[tuple[int, ...]],
                   rng: np.random.Generator, n: int) -> list[FamilyFailure]:
    out = []
    for fam in families:
        idx = [a - 1 for a in fam]
        fails, example = 0, None
        for _ in range(n):
            v = np.zeros(6)
            v[idx] = rng.normal(size=len(idx))
            v /= np.linalg.norm(v)
            if not result.is_decoupling(v):
                fails += 1
                if example is None:
                    example = v
        if fails:
            assert example is not None
            out.append(FamilyFailure(tuple(fam), fails, n, example, result.residual(example)))
    return out


def _test_components(result: DecouplingResult, families: Sequence[tuple[int, ...]],
                     samples: Sequence[Sequence[Array]]) -> list[MissedComponent]:
    out = []
    for comp, pts in zip(result.components, samples, strict=True):
        outside = [v for v in pts if not _in_union(v, families)]
        if outside:
            out.append(MissedComponent(comp.name, tuple(comp.equations), len(outside),
                                       len(pts), outside[0]))
    return out


def compare_with_seed(
    metric: ArrayLike,
    *,
    rng: np.random.Generator,
    n_samples: int = 200,
    claims: Mapping[tuple[int, ...], SeedClaim] | None = None,
    input_sets: Sequence[tuple[int, ...]] | None = None,
    certify: bool = False,
) -> list[CaseComparison]:
    """Compare the computed decoupling fields with the seed's claims for every input set.

    Parameters
    ----------
    metric : (6, 6) diagonal kinetic-energy metric.
    rng : random generator for the sampling tests.
    n_samples : random points per claimed family and per computed component.
    claims : the claims to test (default :func:`claims_for_metric`).
    input_sets : the sets to compare (default all 63).
    certify : also certify each classification exactly (needs sympy); its time is not
        in ``seconds``.

    Returns
    -------
    list of :class:`CaseComparison`, one per input set.
    """
    g = np.asarray(metric, dtype=float)
    table = claims_for_metric(g) if claims is None else claims
    sets = ALL_INPUT_SETS if input_sets is None else [tuple(sorted(s)) for s in input_sets]
    out = []
    for s in sets:
        claim = table[s]
        t0 = time.perf_counter()
        result = decoupling_fields(g, s, drag=np.zeros(6))
        seconds = time.perf_counter() - t0
        status = None
        if certify:
            from ..analysis.certify import certify as make_certificate

            status = make_certificate(result).status
        samples = [[c.sample(rng) for _ in range(n_samples)] for c in result.components]
        notes = []
        bad = sum(not result.is_decoupling(v) for pts in samples for v in pts)
        if bad:
            notes.append(f"{bad} sample(s) of the computed components fail the direct check "
                         "(enumeration inconsistent)")
        too_much = _test_families(result, claim.families, rng, n_samples)
        missing = _test_components(result, claim.families, samples)
        th_agrees: bool | None = None
        th_much: list[FamilyFailure] = []
        th_miss: list[MissedComponent] = []
        if claim.theorem_families is not None:
            th_much = _test_families(result, claim.theorem_families, rng, n_samples)
            th_miss = _test_components(result, claim.theorem_families, samples)
            th_agrees = not th_much and not th_miss
            verdict = "agrees" if th_agrees else "; ".join(
                [f"claims too much ({_fams(tuple(f.family for f in th_much))})"] * bool(th_much)
                + [f"misses {', '.join(m.name for m in th_miss)}"] * bool(th_miss))
            notes.append(f"second version {_fams(claim.theorem_families)}: {verdict}")
        out.append(CaseComparison(
            inputs=s, computed=[_summary(c) for c in result.components], claimed=claim,
            agrees=not too_much and not missing, seed_too_much=too_much,
            seed_missing=missing, note="; ".join(notes), theorem_agrees=th_agrees,
            theorem_too_much=th_much, theorem_missing=th_miss, seconds=seconds,
            exact=result.exact, certificate=status))
    return out


# ---------------------------------------------------------------------------------------
# independent check: dynamics and simulation only
# ---------------------------------------------------------------------------------------
def vehicle_with_metric(metric: ArrayLike, drag: ArrayLike | None = None,
                        name: str = "metric") -> Vehicle:
    """A vehicle whose kinetic-energy metric is ``metric``: CG = CB = O_B, W = B, no
    linear damping, quadratic drag ``drag`` (default none), no thrusters.  The rigid
    body takes half the smallest eigenvalue as mass and as principal inertias, the rest
    is added mass (so M_RB + M_A = G exactly).

    Parameters
    ----------
    metric : array_like (6, 6)
        Symmetric positive-definite kinetic-energy metric G.
    drag : array_like (6,), optional
        Quadratic drag coefficients.
    name : str
        The vehicle's name.

    Returns
    -------
    Vehicle
    """
    g = np.asarray(metric, dtype=float)
    if g.shape != (6, 6) or not np.allclose(g, g.T) or np.linalg.eigvalsh(g)[0] <= 0:
        raise InputError("metric: expected a symmetric positive-definite (6, 6) matrix")
    lam = 0.5 * float(np.linalg.eigvalsh(g)[0])
    rigid = np.diag([lam] * 6)
    d_q = np.zeros(6) if drag is None else np.asarray(drag, dtype=float)
    gravity = 9.81
    return Vehicle(
        name=name, mass=lam, inertia=lam * np.eye(3), cg=np.zeros(3), cb=np.zeros(3),
        density=1000.0, gravity=gravity, weight=lam * gravity, buoyancy=lam * gravity,
        added_mass=g - rigid, linear_damping=np.zeros((6, 6)),
        quadratic_damping=QuadraticDamping(d_q, {}), thrusters=())


def _quintic(t: float, duration: float, distance: float) -> tuple[float, float, float]:
    """Rest-to-rest s(t) = L (10τ³ − 15τ⁴ + 6τ⁵), τ = t/T, and its derivatives."""
    tau = min(max(t / duration, 0.0), 1.0)
    s = distance * (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5)
    ds = distance * (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / duration
    dds = distance * (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / duration ** 2
    return s, ds, dds


def independent_check(
    metric: ArrayLike,
    twist: ArrayLike,
    inputs: Sequence[int],
    *,
    duration: float = 10.0,
    distance: float = 1.0,
    dt: float = 0.01,
    tol: float = 1e-9,
) -> IndependentCheck:
    """Check whether the constant body twist V = ``twist`` is decoupling for the
    coordinate inputs ``inputs`` (1-based axes) without the decoupling code.

    1. The wrench that keeps ξ ≡ V (no drag, W = B, CG = CB) is
       w = inverse_dynamics(R, V, 0) = −ad_Vᵀ G V; its part outside the input span, and
       that of G V, are reported (both zero ⇔ V is decoupling, Corollary 4.1).
    2. The vehicle is simulated from rest at the identity for ``duration`` s under the
       in-span part of w(t) = inverse_dynamics(R(t), V ṡ, V s̈) for the rest-to-rest
       s(t) from 0 to ``distance`` (quintic), R(t) the planned attitude; the final and
       largest pose errors against exp(s V) are reported (tiny iff V is decoupling).

    Parameters
    ----------
    metric : array_like (6, 6)
        Kinetic-energy metric G.
    twist : array_like (6,)
        The body twist V (not zero).
    inputs : sequence of int
        Coordinate inputs, axes numbered 1..6 as in the seed.
    duration : float
        Simulated time (s).
    distance : float
        Length of the rest-to-rest motion along V (s from 0 to ``distance``).
    dt : float
        Integrator step (s).
    tol : float
        Relative out-of-span size below which V counts as decoupling.

    Returns
    -------
    IndependentCheck
    """
    g = np.asarray(metric, dtype=float)
    v = np.asarray(twist, dtype=float)
    if v.shape != (6,) or not np.all(np.isfinite(v)) or not np.any(v):
        raise InputError(f"twist: expected 6 finite numbers, not all zero, found {v!r}")
    axes = sorted({int(a) for a in inputs})
    if not axes or any(not 1 <= a <= 6 for a in axes):
        raise InputError(f"inputs: expected 1-based axes in 1..6, found {list(inputs)}")
    vehicle = vehicle_with_metric(g)
    proj = np.zeros((6, 6))
    for a in axes:
        proj[a - 1, a - 1] = 1.0
    w = np.asarray(inverse_dynamics(vehicle, np.eye(3), v, np.zeros(6)), dtype=float)
    w_out = w - proj @ w
    gv = g @ v
    gv_out = gv - proj @ gv
    scale = max(1e-300, float(np.linalg.norm(gv)))
    rel = max(float(np.linalg.norm(w_out)) / (scale * float(np.linalg.norm(v))),
              float(np.linalg.norm(gv_out)) / scale)

    def planned(t: float) -> tuple[Array, Array]:
        s, _, _ = _quintic(t, duration, distance)
        r, b = se3.exp(s * v)
        return np.asarray(r), np.asarray(b)

    def control(t: float) -> Array:
        _, ds, dds = _quintic(t, duration, distance)
        r, _ = planned(t)
        return proj @ np.asarray(inverse_dynamics(vehicle, r, v * ds, v * dds), dtype=float)

    sim = simulate(vehicle, duration, control, dt=dt, record_dt=duration / 100)
    pos_err, rot_err = [], []
    for t, r, b in zip(sim.t, sim.rotations, sim.positions, strict=True):
        ref, reached = Pose(*planned(float(t))), Pose(r, b)
        pos_err.append(ref.position_error(reached))
        rot_err.append(ref.attitude_error(reached))
    return IndependentCheck(
        inputs=tuple(axes), twist=v, wrench=w, wrench_out_of_span=w_out,
        momentum_out_of_span=gv_out, relative_out_of_span=rel, decoupling=rel <= tol,
        position_error=pos_err[-1], rotation_error=rot_err[-1],
        max_position_error=max(pos_err), max_rotation_error=max(rot_err),
        max_applied_wrench=float(np.abs(sim.wrenches).max()), duration=duration,
        distance=distance, status=sim.status)


def notation_checks(metric: ArrayLike, heave_drag: float = 115.0, t: float = 2.0
                    ) -> dict[str, Any]:
    """Numbers for the two notational errata (docs/thesis-errata.md).

    Drag sign (Eq. 2.85 / Proposition 5.1 vs Table 4 / Eq. 5.45): the heave entry of
    :func:`connection_table` with drag D3 = ``heave_drag``; the heave wrench of
    :func:`inverse_dynamics` along Mission 1 (τ′, τ″ of Eq. 5.45 at time ``t``) against
    Eq. 5.45 with +D3 and with −D3; and a simulation of the 8 s heave driven by Eq.
    5.45 with either sign (final depth, the plan is 2.5 m at rest).

    Table 4's label: for a few entries, the printed value, ∇_{X_i}X_j and
    ∇_{I_i⁻¹}I_j⁻¹ with I_a⁻¹ = G⁻¹e_a (component on the entry's axis).

    Parameters
    ----------
    metric : array_like (6, 6)
        Kinetic-energy metric G (diagonal).
    heave_drag : float
        Heave drag coefficient D3.
    t : float
        Time (s) of the Eq. 5.45 comparison.

    Returns
    -------
    dict
        The numbers quoted in docs/thesis-errata.md (connection coefficient, Eq. 5.45
        with ±D3, simulated final depths, the ``table_4`` rows).
    """
    import sympy

    g = np.asarray(metric, dtype=float)
    d = np.diag(g)
    drag = np.zeros(6)
    drag[2] = heave_drag
    table = connection_table(g, drag=drag)
    vehicle = vehicle_with_metric(g, drag=drag)
    tau1 = 15.0 * t * (8.0 - t) / 512.0
    tau2 = 15.0 * (4.0 - t) / 256.0
    e3 = np.eye(6)[2]
    sigma = np.asarray(inverse_dynamics(vehicle, np.eye(3), e3 * tau1, e3 * tau2), dtype=float)
    out: dict[str, Any] = {
        "connection_heave_coefficient": float(table[2][2][2]),
        "D3_over_m3": float(heave_drag / d[2]),
        "eq_2_85_sign": DRAG_SIGN_EQ_2_85,
        "t": t, "tau1": tau1, "tau2": tau2,
        "inverse_dynamics_heave": float(sigma[2]),
        "eq_5_45_plus": eq_5_45_heave_control(t, heave_drag, float(d[2])),
        "eq_5_45_minus": eq_5_45_heave_control(t, -heave_drag, float(d[2])),
    }
    for sign, key in ((1.0, "plus"), (-1.0, "minus")):
        def ctl(tt: float, sign: float = sign) -> Array:
            w = np.zeros(6)
            w[2] = eq_5_45_heave_control(tt, sign * heave_drag, float(d[2]))
            return w

        sim = simulate(vehicle, 8.0, ctl, dt=0.005, record_dt=0.5)
        out[f"final_depth_{key}"] = float(sim.positions[-1, 2])
        out[f"final_heave_speed_{key}"] = float(sim.twists[-1, 2])
    syms = sympy.symbols("m1 m2 m3 j1 j2 j3")
    dsyms = sympy.symbols("D1:7")
    values = dict(zip(syms, d, strict=True)) | dict(zip(dsyms, drag, strict=True))
    rows = []
    for (i, j), (expr, k) in TABLE_4_ENTRIES.items():
        printed = float(sympy.sympify(expr, locals={str(x): x for x in (*syms, *dsyms)}
                                      ).subs(values))
        xi, xj = np.eye(6)[i - 1], np.eye(6)[j - 1]
        unit = float(table[i - 1][j - 1][k - 1])
        scaled = float(modified_covariant_derivative(
            g, drag, np.linalg.solve(g, xi), np.linalg.solve(g, xj))[k - 1])
        rows.append({"entry": (i, j), "axis": k, "printed": printed, "unit_basis": unit,
                     "input_fields": scaled, "printed_expression": expr})
    out["table_4"] = rows
    return out


# ---------------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------------
def _set(s: Sequence[int]) -> str:
    return "{" + ",".join(str(a) for a in s) + "}"


def _fams(families: Sequence[tuple[int, ...]]) -> str:
    return " ∪ ".join(_set(f) for f in families)


def _claim_text(s: tuple[int, ...], families: Sequence[tuple[int, ...]]) -> str:
    if tuple(families) == (s,):
        return "every field"
    return _fams(families)


def _computed_text(c: CaseComparison) -> str:
    parts = []
    for comp in c.computed:
        if comp.coordinate_support is not None:
            if comp.coordinate_support == c.inputs and len(c.inputs) > 0:
                parts.append("every field")
            else:
                parts.append(_set(comp.coordinate_support))
        else:
            eqs = [e for e in comp.equations
                   if not any(e == f"v{i} = 0" for i in range(1, 7) if i not in c.inputs)]
            parts.append(f"{comp.kind} dim {comp.dimension}: " + ", ".join(
                e.replace("*", "·") for e in eqs))
    return " ∪ ".join(parts) if parts else "none"


def _verdict(c: CaseComparison) -> str:
    if c.agrees:
        return "agrees"
    out = []
    if c.seed_too_much:
        out.append("**claims too much**: " + ", ".join(
            f"{_set(f.family)} ({f.failures}/{f.samples} fail)" for f in c.seed_too_much))
    if c.seed_missing:
        out.append("**misses**: " + ", ".join(
            f"{m.name} ({m.outside}/{m.samples} outside)" for m in c.seed_missing))
    return "; ".join(out)


def _theorem_text(c: CaseComparison) -> str:
    fams = c.claimed.theorem_families
    if fams is None:
        return ""
    if c.theorem_agrees:
        return f"{_claim_text(c.inputs, fams)} (agrees)"
    why = []
    if c.theorem_too_much:
        why.append("too much: " + ", ".join(_set(f.family) for f in c.theorem_too_much))
    if c.theorem_missing:
        why.append("misses " + ", ".join(m.name.split(" in ")[0] for m in c.theorem_missing))
    return f"{_claim_text(c.inputs, fams)} ({'; '.join(why)})"


def _md_metric(g: ArrayLike) -> str:
    d = np.diag(np.asarray(g, dtype=float))
    return (f"m = ({', '.join(f'{x:g}' for x in d[:3])}) kg, "
            f"j = ({', '.join(f'{x:g}' for x in d[3:])}) kg·m²")


def render_markdown(
    comparisons_unique: Sequence[Sequence[CaseComparison]],
    comparisons_odin: Sequence[CaseComparison],
    metrics: Sequence[tuple[str, ArrayLike]],
    *,
    intro: str = "",
) -> str:
    """A side-by-side Markdown report.

    Parameters
    ----------
    comparisons_unique : sequence of sequences of CaseComparison
        One list of 63 comparisons per kinetically unique metric.
    comparisons_odin : sequence of CaseComparison
        The 63 comparisons for the ODIN preset's (symmetric) metric.
    metrics : sequence of (str, array_like)
        (label, metric) for each list of ``comparisons_unique``, then ODIN's.
    intro : str
        Text placed after the title.

    Returns
    -------
    str
        The Markdown text of docs/seed-comparison.md.
    """
    if len(metrics) != len(comparisons_unique) + 1:
        raise InputError("metrics: expected one (label, metric) per list of "
                         "comparisons_unique plus one for ODIN")
    lines = ["# Decoupling vector fields: the computation against the seed", ""]
    if intro:
        lines += [intro.strip(), ""]
    lines += ["## Metrics", ""]
    for (label, g), comps in zip(metrics, [*comparisons_unique, comparisons_odin],
                                 strict=True):
        total = sum(c.seconds for c in comps)
        slowest = max(comps, key=lambda c: c.seconds)
        exact = all(c.exact for c in comps)
        n_dis = sum(not c.agrees for c in comps)
        n_th = sum(c.theorem_agrees is False for c in comps)
        n_second = sum(c.theorem_agrees is not None for c in comps)
        certified = [c for c in comps if c.certificate == "certified"]
        cert_text = ""
        if any(c.certificate is not None for c in comps):
            missing = [_set(c.inputs) for c in comps if c.certificate != "certified"]
            cert_text = (f" Certified sound and complete: {len(certified)} of {len(comps)}"
                         + (f" (not certified: {', '.join(missing)})" if missing else "")
                         + ".")
        lines.append(f"- **{label}**: {_md_metric(g)}. {len(comps)} classifications "
                     f"({'all exact' if exact else 'not all exact'}) in {total:.2f} s "
                     f"(slowest {_set(slowest.inputs)}: {slowest.seconds:.3f} s); "
                     f"{n_dis} case(s) disagree with the seed's main claim; the second "
                     f"version recorded in {n_second} case(s) fails in {n_th}.{cert_text}")
    lines += ["", "## Kinetically unique metrics (Theorem 5.2, Appendix C)", "",
              "Seed claim: Appendix C's per-case conclusion (union of coordinate subspaces, "
              "by support; 'every field' = the whole input distribution).  Thm 5.2 column: "
              "Theorem 5.2's version where it differs from Appendix C, and whether it "
              "holds.", ""]
    labels = [lab for lab, _ in metrics[:-1]]
    head = ["S", "seed claim (App. C)", "Thm 5.2 if different"]
    for lab in labels:
        head += [f"computed {lab}", f"verdict {lab}"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for rows in zip(*comparisons_unique, strict=True):
        c0 = rows[0]
        cells = [_set(c0.inputs), _claim_text(c0.inputs, c0.claimed.families),
                 _theorem_text(c0)]
        if any(_theorem_text(c) != cells[2] for c in rows):
            cells[2] = " / ".join(_theorem_text(c) for c in rows)
        for c in rows:
            cells += [_computed_text(c), _verdict(c)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"## {metrics[-1][0]}: kinetically non-unique", "",
              "Seed claim: the seed's statements for equal masses and equal inertias "
              "(Corollary 5.2, Remarks C.2–C.7, the symmetry sentences of Theorem 5.2); "
              "rows marked * have no specific statement and use the kinetically unique "
              "claim plus the two-input subsets made fully decoupling by Corollary 5.2.", "",
              "| S | seed claim | second version | computed | verdict |", "|---|---|---|---|---|"]
    for c in comparisons_odin:
        star = "" if c.claimed.explicit else " *"
        lines.append(f"| {_set(c.inputs)}{star} | {_claim_text(c.inputs, c.claimed.families)}"
                     f" | {_theorem_text(c)} | {_computed_text(c)} | {_verdict(c)} |")
    lines += ["", "## Notes per case", ""]
    for comps, (label, _) in zip([*comparisons_unique, comparisons_odin], metrics,
                                 strict=True):
        for c in comps:
            if c.agrees and not c.note:
                continue
            lines.append(f"- {label}, {_set(c.inputs)} ({c.claimed.source}): "
                         f"{_verdict(c)}" + (f"; {c.note}" if c.note else ""))
    lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------
#: The metrics of docs/seed-comparison.md: (label, diagonal).  (i) and (ii) have
#: ODIN-like magnitudes; (ii)'s inertias are 9.5 − (i)'s, so every difference j_a − j_b
#: changes sign while the masses keep their order.
REPORT_METRICS: tuple[tuple[str, tuple[float, ...]], ...] = (
    ("(i)", (190.0, 196.0, 202.0, 5.0, 4.5, 4.75)),
    ("(ii)", (190.0, 196.0, 202.0, 4.5, 5.0, 4.75)),
)

_INTRO = """\
Generated by `python -m geoauv.validation.seed_report` (also `scripts/seed_report.py`);
the seed's statements are transcribed in `geoauv.validation.seed_claims`, the
computation is `geoauv.analysis.decoupling.decoupling_fields` (ideal fluid; the seed's
Theorem 5.3 says coordinate drag changes nothing).  A case *agrees* when (a) {n}
random points of every claimed coordinate subspace pass the direct check
`DecouplingResult.is_decoupling` and (b) {n} random points of every computed component
lie in the union of the claimed subspaces.  Timings are wall-clock times of the exact
(sympy) classifications alone, after a warm-up call.  Each computed answer is also
certified exactly (`geoauv.analysis.certify`, as `geoauv analyze … --certify`): every
listed field is decoupling and every decoupling field is listed, proved with Gröbner
bases over the rationals; the *computed* columns below are certified answers unless a
metric's line says otherwise.  The disagreements are explained, and
confirmed with the dynamics model and the simulator, in docs/thesis-errata.md.

Choice of the kinetically unique metrics.  For the four-input sets with two principal
axes repeated, S = {{a, b, a+3, b+3}}, the conditions are
m_a v_a v_{{b+3}} − m_b v_b v_{{a+3}} = 0 and
(m_a − m_b) v_a v_b + (j_a − j_b) v_{{a+3}} v_{{b+3}} = 0, whose solutions besides the
axial fields are two extra planes exactly when
(j_a − j_b)/(m_b − m_a) > 0.  With masses and inertias in the same order (e.g.
m = (190, 196, 202), j = (4.5, 4.75, 5.0)) the ratio is negative for every pair and no
extra plane appears.  Metric (i) orders the inertias so that the ratio is positive for
the pairs (1, 2) and (1, 3) and negative for (2, 3); metric (ii) uses j' = 9.5 − j,
which reverses every difference j_a − j_b: the extra planes move from {{1,2,4,5}} and
{{1,3,4,6}} to {{2,3,5,6}}."""


def main(argv: Sequence[str] | None = None, default_output: str | Path | None = None
         ) -> int:
    """Write the comparison report (default docs/seed-comparison.md).

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (``--output``, ``--samples``, ``--seed``).
    default_output : str or Path, optional
        Output file when ``--output`` is not given.

    Returns
    -------
    int
        The exit code (0).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else "")
    parser.add_argument("--output", "-o", type=Path,
                        default=Path(default_output or "docs/seed-comparison.md"))
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=2008)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    decoupling_fields(np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), [1])  # warm-up (imports)
    metrics: list[tuple[str, Any]] = [(label, np.diag(d)) for label, d in REPORT_METRICS]
    try:
        import sympy  # noqa: F401
        certify = True
    except ImportError:  # pragma: no cover - the report is written with the exact extra
        certify = False
    unique = [compare_with_seed(g, rng=rng, n_samples=args.samples, certify=certify)
              for _, g in metrics]
    odin_g = np.asarray(load_vehicle("odin").metric, dtype=float)
    odin = compare_with_seed(odin_g, rng=rng, n_samples=args.samples, certify=certify)
    metrics.append(("ODIN preset", odin_g))
    text = render_markdown(unique, odin, metrics, intro=_INTRO.format(n=args.samples))
    write_text(args.output, text)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
