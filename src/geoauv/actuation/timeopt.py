"""Time-optimal scaling of a kinematic motion under thrust limits (phase-plane method).

Problem
-------
Along a path s ∈ [0, S] (a kinematic motion g(s) = g0 · exp(s V̂), see
:mod:`geoauv.actuation.path_dynamics`) the thrusters must give the wrench

.. math::

    w(s, \\dot s, \\ddot s) = A(s)\\,\\ddot s + r(s, \\dot s) \\in Z
    = \\{B_w u : lo \\le u \\le hi\\},

Z the zonotope of the working thrusters (:mod:`geoauv.actuation.zonotope`).  We want
the rest-to-rest s(t) of least duration T = ∫₀ˢ ds / ṡ.  For each (s, ṡ) the
admissible accelerations form an interval (closed form from the facets of Z),

.. math::

    \\alpha(s, \\dot s) \\le \\ddot s \\le \\beta(s, \\dot s),

empty above the maximum-velocity curve (MVC) ṡ_max(s).  r holds Coriolis and drag
(∝ ṡ², ṡ|ṡ|), linear damping (∝ ṡ) and the potential forces, so it is *not* of the
form b ṡ² + c that toppra assumes; nothing below needs that form.

Phase plane
-----------
With z = ṡ² the path acceleration is s̈ = ½ dz/ds, so every admissible profile obeys

.. math::

    2\\alpha(s, \\sqrt z) \\le \\frac{dz}{ds} \\le 2\\beta(s, \\sqrt z), \\qquad
    0 \\le z \\le z_{\\max}(s) = \\dot s_{\\max}(s)^2 ,

and T = ∫ ds/√z.  Since T decreases when z grows pointwise, the optimum is the
largest admissible profile (Bobrow–Dubowsky–Gibson 1985, Shin–McKay 1985,
Pfeiffer–Johanni 1987):

1. the *maximum-acceleration curve* F: dz/ds = 2β, integrated forward from (0, 0);
2. the *maximum-deceleration curve* L: dz/ds = 2α, integrated backward from (S, 0),
   kept under the MVC, L(s) = min(z_max(s), …).  Where L runs into the MVC it
   follows it backward as long as a trajectory leaving that MVC point forward stays
   below it, and leaves it along an α-curve at the first MVC point where the
   backward α-curve dips below — i.e. exactly at the classical tangency
   (dz_max/ds = 2α = 2β) or discontinuity switching points, so that L is the upper
   boundary of the set of states from which (S, 0) can still be reached;
3. the optimal profile follows F and, wherever F would cross L, follows L:
   z*(s_{i+1}) = min(F-step from z*(s_i), L(s_{i+1})).  Leaving L again (after a
   tangency point) is a return to maximum acceleration.

The curves are integrated in z on a grid s_0 < … < s_n with Heun's (trapezoidal
predictor–corrector) rule, second order, h_i = s_{i+1} − s_i,

.. math::

    \\tilde z = z_i + 2h_i\\beta_i(z_i), \\qquad
    z_{i+1} = z_i + h_i\\,[\\beta_i(z_i) + \\beta_{i+1}(\\tilde z)],

and similarly backward with α.  Inside the grid interval where F meets L the switch
point is found by solving F(θ) = L(θ) with partial Heun steps (F forward over θh_i,
L backward over (1 − θ)h_i) and inserted as a node.  Between nodes s̈ is linear in
time, starting from the active bound at the interval's start (β accelerating, α
braking) — the trapezoidal rule of the Heun step then ends it within O(h²) of the
bound at the next node.  With τ = t − t_k, jerk j_k and
Δṡ = ṡ_{k+1} − ṡ_k,

.. math::

    j_k \\Delta t_k^2 = 2(\\Delta\\dot s - \\ddot s_k \\Delta t_k), \\qquad
    \\tfrac16 \\ddot s_k \\Delta t_k^2 + (\\dot s_k + \\tfrac13 \\Delta\\dot s)\\,\\Delta t_k
    = \\Delta s_k ,

a quadratic for Δt_k (constant s̈, Δt_k = 2Δs_k/(ṡ_k + ṡ_{k+1}), where it has no
suitable root, e.g. on the velocity limit).  The grid is solved twice: on n/2 uniform
intervals, then on n intervals placed by equidistributing Δs/S + Δt/T + Δs̈/TV(s̈) of
the first profile (fine steps at the slow ends and where the bound changes fast).

Inside the limits between the nodes
-----------------------------------
The wrench A s̈ + r of the interpolated profile is then checked at both ends of every
node interval and at SAMPLES_PER_INTERVAL − 1 times inside it.  Where it is not at
least GUARD · size(Z) inside every facet of Z, the facets are moved inward at the grid
nodes around that interval by 1.25 × the excess (a per-node margin) and the profile
is solved again (at most MAX_MARGIN_ROUNDS times; two rounds in practice, margins of
a few mN).  So every control sampled from the scaling — at any time, not only at the
nodes — is attainable by the working thrusters within their limits; the price is the
margin (the duration is 2e-5 from the closed-form bang-bang heave at 300 intervals,
against 5e-6 with the wrench grazing the limits by up to 1 % between nodes).

The MVC is needed only below the two free curves (the optimum lies under both): it is
found per grid node by sampling feasibility up to min(F, L) and bisecting the first
infeasible sample.  α and β are evaluated exactly: when r is a quadratic polynomial
in ṡ ≥ 0 (fixed drag coefficients, no current — checked numerically before and
after), r = r₀(s) + r₁(s)ṡ + r₂(s)ṡ² is obtained from three calls of the model and
each facet bound is a quadratic in ṡ (a handful of vector operations per
evaluation); otherwise every evaluation calls the model itself (slower, same
results).

Reference and few switchings
----------------------------
:func:`brute_force_time_optimal` is an independent check: dynamic programming over
a fine (s, ṡ²) lattice (backward recursion of the controllable sets with the
admissibility tested at every lattice point, then the forward greedy sweep), first
order with constraints at the start of every step.  :func:`few_switch` builds a
piecewise-constant thrust schedule with at most k switchings (Chyba et al., Ocean
Engineering 35 (2008) 63–76) and tunes its switching times on the full simulator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares, minimize

from ..errors import InputError
from ..geometry.so3 import log_so3
from ..simulation import SimulationResult, simulate, thruster_input
from ..vehicle.model import Vehicle
from .path_dynamics import KinematicPath, PathDynamics
from .zonotope import DEFAULT_TOL, Zonotope, _interval_from

__all__ = [
    "NodeScaling",
    "TimeOptimalResult",
    "FewSwitchResult",
    "time_optimal",
    "brute_force_time_optimal",
    "few_switch",
]

Array = NDArray[np.float64]

ACCELERATE = "accelerate"
BRAKE = "brake"
LIMIT = "limit"

#: default number of grid intervals of :func:`time_optimal`
DEFAULT_GRID = 300

#: wrench samples per node interval in the admissibility check of :func:`time_optimal`
SAMPLES_PER_INTERVAL = 8

#: the profile's wrench is kept this far inside every facet of Z (relative to its size):
#: a band for the wrench between the checked samples (its change there is O(Δt²))
GUARD = 1e-6

#: largest number of margin rounds of :func:`time_optimal`
MAX_MARGIN_ROUNDS = 12


# =====================================================================================
# Results
# =====================================================================================
@dataclass(frozen=True)
class NodeScaling:
    """s(t) with piecewise-linear s̈ between profile nodes, t ∈ [0, duration].

    t_nodes, s_nodes, v_nodes : (m,) node times (s), positions and speeds ṡ.
    accelerations : (m − 1,) s̈ at the start of each node interval.
    jerks : (m − 1,) the constant d s̈/dt on each interval (None: all zero, s̈
        piecewise constant).  On interval k, with τ = t − t_k,
        s = s_k + ṡ_k τ + ½ a_k τ² + ⅙ j_k τ³.
    Outside [0, duration] the motion is at rest at s = 0 or s = S.
    """

    t_nodes: Array
    s_nodes: Array
    v_nodes: Array
    accelerations: Array
    jerks: Array | None = None

    @property
    def duration(self) -> float:
        return float(self.t_nodes[-1])

    def _locate(self, t: Any) -> tuple[Array, NDArray[np.intp], Array, Array, Array, Array]:
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t_nodes, tc, side="right") - 1, 0,
                    self.accelerations.size - 1)
        tau = tc - self.t_nodes[k]
        j = np.zeros_like(tau) if self.jerks is None else self.jerks[k]
        return t, k, tau, self.v_nodes[k], self.accelerations[k], j

    def s(self, t: Any) -> Array:
        """Path position s(t), vectorised."""
        t, k, tau, v, a, j = self._locate(t)
        out = self.s_nodes[k] + tau * (v + tau * (0.5 * a + tau * j / 6.0))
        out = np.minimum(out, self.s_nodes[k + 1])
        out = np.where(t >= self.duration, self.s_nodes[-1], out)
        return np.asarray(np.where(t <= 0.0, self.s_nodes[0], out), dtype=np.float64)

    def ds(self, t: Any) -> Array:
        """ṡ(t), vectorised (≥ 0)."""
        t, k, tau, v, a, j = self._locate(t)
        out = np.maximum(v + tau * (a + 0.5 * j * tau), 0.0)
        return np.asarray(np.where((t <= 0.0) | (t >= self.duration), 0.0, out),
                          dtype=np.float64)

    def dds(self, t: Any) -> Array:
        """s̈(t), vectorised (piecewise linear)."""
        t, k, tau, v, a, j = self._locate(t)
        return np.asarray(np.where((t < 0.0) | (t > self.duration), 0.0, a + j * tau),
                          dtype=np.float64)


@dataclass(frozen=True)
class TimeOptimalResult:
    """Outcome of :func:`time_optimal` or :func:`brute_force_time_optimal`.

    duration : T (s), inf when infeasible.
    status : "optimal" or "infeasible"; message says why.
    s_grid, sdot : (m,) the optimal velocity profile ṡ(s) at its nodes (switch points
        inserted).
    mvc : (m,) the maximum-velocity curve ṡ_max(s) where it matters (inf elsewhere).
    switches : [(s, "accelerate→brake"), …] where the kind of arc changes.
    arcs : [(s_start, s_end, kind)], kind "accelerate", "brake" or "limit" (riding
        the maximum-velocity curve).
    switch_times : times (s) of the switches.
    scaling : :class:`NodeScaling` (None when infeasible).
    method : which algorithm and evaluation mode produced it.
    unattainable_potential : largest norm (N, N·m) of the static wrench r(s, 0)
        outside span(B_w) (potential forces the working thrusters cannot balance).
    max_wrench_excess : largest excess (N, N·m) of the profile's wrench over Z, sampled
        at the nodes and inside every node interval (0 inside Z; :func:`time_optimal`
        keeps it 0 with its margin).
    error_estimate : Richardson estimate of the duration error (s), when requested.
    margin : how far (N, N·m) the facets of Z were moved inward so that the wrench
        stays inside Z between the nodes too (:func:`time_optimal`; 0 otherwise).
    """

    duration: float
    status: str
    message: str
    s_grid: Array
    sdot: Array
    mvc: Array
    switches: list[tuple[float, str]]
    arcs: list[tuple[float, float, str]]
    switch_times: list[float]
    scaling: NodeScaling | None
    method: str
    unattainable_potential: float = 0.0
    max_wrench_excess: float = 0.0
    error_estimate: float | None = None
    margin: float = 0.0
    path: PathDynamics | None = field(default=None, repr=False, compare=False)
    zonotope: Zonotope | None = field(default=None, repr=False, compare=False)
    drop_potential: bool = field(default=False, repr=False)

    @property
    def success(self) -> bool:
        return self.status == "optimal"

    def _need(self) -> tuple[NodeScaling, PathDynamics, Zonotope]:
        if self.scaling is None or self.path is None or self.zonotope is None:
            raise InputError(f"result: expected a feasible result, found status "
                             f"{self.status!r} ({self.message})")
        return self.scaling, self.path, self.zonotope

    def wrench_at(self, t: Any) -> Array:
        """The wrench (…, 6) A s̈ + r along the optimal scaling at times t."""
        sc, path, zon = self._need()
        s, v, a = sc.s(t), sc.ds(t), sc.dds(t)
        aa, r = path.affine(s, v)
        if self.drop_potential:
            _, r0 = path.affine(s, np.zeros_like(v))
            r = r - zon.out_of_span(r0)
        return np.asarray(aa * a[..., None] + r, dtype=np.float64)

    def thrusts_at(self, t: Any) -> Array:
        """Forces (…, n) of all thrusters (failed ones 0) realising :meth:`wrench_at`,
        by bounded least squares within the limits."""
        _, _, zon = self._need()
        u, _ = zon.allocate(self.wrench_at(t))
        return zon.full_forces(u)


@dataclass(frozen=True)
class FewSwitchResult:
    """A piecewise-constant thrust schedule with at most k switchings.

    duration : total time (s).  switch_times : (k,) arc boundaries (s) after 0.
    arc_durations : (k + 1,) s.  forces : (k + 1, n) constant thruster forces per arc.
    switchings : how many times the force vector actually changes (≤ k).
    final_position_error (m), final_attitude_error_deg, final_speed (m/s, linear),
    final_angular_speed (rad/s) : the simulated end state against the goal at rest.
    t_optimal : the time-optimal duration; gap_to_optimal = duration / t_optimal − 1.
    status : "converged" (final errors within the tolerances) or "approximate".
    simulation : the simulated run of the schedule.
    """

    duration: float
    switch_times: Array
    arc_durations: Array
    forces: Array
    switchings: int
    final_position_error: float
    final_attitude_error_deg: float
    final_speed: float
    final_angular_speed: float
    t_optimal: float
    gap_to_optimal: float
    status: str
    message: str
    simulation: SimulationResult | None = field(default=None, repr=False, compare=False)


# =====================================================================================
# Admissible-acceleration evaluators
# =====================================================================================
class _Bounds:
    """α_i(ṡ), β_i(ṡ) at the grid nodes, and vectorised feasibility."""

    mode = ""

    def beta(self, i: int, x: float) -> float:
        raise NotImplementedError

    def alpha(self, i: int, x: float) -> float:
        raise NotImplementedError

    def feasible(self, idx: NDArray[np.intp], x: Array) -> NDArray[np.bool_]:
        raise NotImplementedError


class _PolyBounds(_Bounds):
    """r = r0 + r1 ṡ + r2 ṡ² per node: each facet bound is a quadratic in ṡ."""

    mode = "polynomial"

    def __init__(self, a: Array, r0: Array, r1: Array, r2: Array, normals: Array,
                 offsets: Array) -> None:
        p = a @ normals.T
        q0 = offsets - r0 @ normals.T
        q1 = -(r1 @ normals.T)
        q2 = -(r2 @ normals.T)
        pscale = np.max(np.abs(p), axis=1, keepdims=True)
        zero = np.abs(p) <= 1e-12 * pscale
        upper = (p > 0) & ~zero
        lower = (p < 0) & ~zero
        if not (np.all(upper.any(axis=1)) and np.all(lower.any(axis=1))):
            raise InputError("path: expected a path whose acceleration needs a wrench "
                             "(A(s) ≠ 0 in reach of the thrusters), found none at some s")
        safe = np.where(zero, 1.0, p)

        def pick(mask: Array, fill: float) -> tuple[Array, Array, Array]:
            cols = mask.any(axis=0)
            m = mask[:, cols]
            c0 = np.where(m, (q0 / safe)[:, cols], fill)
            c1 = np.where(m, (q1 / safe)[:, cols], 0.0)
            c2 = np.where(m, (q2 / safe)[:, cols], 0.0)
            return np.ascontiguousarray(c0), np.ascontiguousarray(c1), np.ascontiguousarray(c2)

        self.u0, self.u1, self.u2 = pick(upper, np.inf)
        self.l0, self.l1, self.l2 = pick(lower, -np.inf)
        vcols = zero.any(axis=0)
        self.has_velocity = bool(vcols.any())
        vm = zero[:, vcols]
        self.v0 = np.where(vm, q0[:, vcols], np.inf)
        self.v1 = np.where(vm, q1[:, vcols], 0.0)
        self.v2 = np.where(vm, q2[:, vcols], 0.0)

    def beta(self, i: int, x: float) -> float:
        return float((self.u0[i] + x * (self.u1[i] + x * self.u2[i])).min())

    def alpha(self, i: int, x: float) -> float:
        return float((self.l0[i] + x * (self.l1[i] + x * self.l2[i])).max())

    def feasible(self, idx: NDArray[np.intp], x: Array) -> NDArray[np.bool_]:
        xe = x[..., None]
        b = np.min(self.u0[idx] + xe * (self.u1[idx] + xe * self.u2[idx]), axis=-1)
        a = np.max(self.l0[idx] + xe * (self.l1[idx] + xe * self.l2[idx]), axis=-1)
        ok = a <= b
        if self.has_velocity:
            v = np.min(self.v0[idx] + xe * (self.v1[idx] + xe * self.v2[idx]), axis=-1)
            ok &= v >= 0.0
        return np.asarray(ok)


class _DirectBounds(_Bounds):
    """Every evaluation calls the path model (any dependence of r on ṡ)."""

    mode = "direct"

    def __init__(self, path: PathDynamics, zon: Zonotope, s_nodes: Array, shift: Array,
                 tol: float, margin: Array | None = None) -> None:
        self.path, self.zon, self.s, self.shift, self.tol = path, zon, s_nodes, shift, tol
        self.margin = np.zeros(s_nodes.size) if margin is None else margin

    def _interval(self, idx: Any, x: Any) -> tuple[Array, Array]:
        a, r = self.path.affine(self.s[idx], x)
        return _shrunk_interval(self.zon, a, r - self.shift[idx], self.tol, self.margin[idx])

    def beta(self, i: int, x: float) -> float:
        return float(self._interval(i, x)[1])

    def alpha(self, i: int, x: float) -> float:
        return float(self._interval(i, x)[0])

    def feasible(self, idx: NDArray[np.intp], x: Array) -> NDArray[np.bool_]:
        lo, hi = self._interval(np.broadcast_to(idx, x.shape), x)
        return np.asarray(lo <= hi)


def _shrunk_halfspaces(zon: Zonotope, tol: float, margin: Array) -> tuple[Array, Array]:
    """Halfspaces of Z with its facets moved inward by ``margin`` (…,) per point:
    normals (F', 6), offsets (…, F') (the out-of-span slabs keep their width tol)."""
    normals, offsets = zon.halfspaces(tol)
    facet = np.zeros(offsets.size)
    facet[:zon.facets[0].shape[0]] = 1.0
    return normals, offsets - np.asarray(margin, dtype=float)[..., None] * facet


def _shrunk_interval(zon: Zonotope, a: Array, r: Array, tol: float, margin: Array
                     ) -> tuple[Array, Array]:
    """Admissible σ with a σ + r in Z shrunk by ``margin`` (…,) per point."""
    normals, offsets = _shrunk_halfspaces(zon, tol, margin)
    return _interval_from(np.asarray(a @ normals.T), np.asarray(offsets - r @ normals.T))


def _probe_polynomial(path: PathDynamics, zon: Zonotope, s_nodes: Array, shift: Array,
                      tol: float, margin: Array | None = None) -> _PolyBounds | None:
    """Fit r = r0 + r1 ṡ + r2 ṡ² from ṡ = 0, 1, 2 and check it at ṡ = 0.5, 3.

    Returns None when r is not such a polynomial (speed tables, current) or A depends
    on ṡ.
    """
    probe = np.array([0.0, 1.0, 2.0, 0.5, 3.0])
    ss = np.broadcast_to(s_nodes, (probe.size, s_nodes.size))
    xx = np.broadcast_to(probe[:, None], ss.shape)
    a, r = path.affine(ss, xx)
    a = np.asarray(a, dtype=float)
    r = np.asarray(r, dtype=float) - shift
    r0 = r[0]
    r2 = 0.5 * (r[2] - 2.0 * r[1] + r[0])
    r1 = r[1] - r[0] - r2
    model = r0 + probe[3:, None, None] * r1 + probe[3:, None, None] ** 2 * r2
    eps = 1e-8 * zon.scale
    if (np.max(np.abs(model - r[3:])) > eps or
            np.max(np.abs(a - a[0])) > 1e-10 * max(1.0, float(np.abs(a).max()))):
        return None
    normals, offsets = _shrunk_halfspaces(zon, tol, np.zeros(s_nodes.size) if margin is None
                                          else margin)
    return _PolyBounds(a[0], r0, r1, r2, normals, offsets)


# =====================================================================================
# Phase-plane integration
# =====================================================================================
class _Infeasible(Exception):
    pass


def _forward(b: _Bounds, hs: Array, cap: Array | None = None
             ) -> tuple[Array, Array, NDArray[np.bool_]]:
    """Maximum-acceleration curve from (0, 0) by Heun steps hs (n,), optionally capped.

    Returns z (n+1,), the uncapped candidate of each step (n,), capped flags (n,).
    """
    n = hs.size
    z = np.zeros(n + 1)
    cand = np.zeros(n)
    capped = np.zeros(n, dtype=bool)
    beta = b.beta
    sqrt = math.sqrt
    zi = 0.0
    for i in range(n):
        h = float(hs[i])
        b0 = beta(i, sqrt(zi))
        zt = zi + 2.0 * h * b0
        b1 = beta(i + 1, sqrt(zt) if zt > 0.0 else 0.0)
        c = zi + h * (b0 + b1)
        cand[i] = c
        if cap is not None and c > cap[i + 1]:
            c = cap[i + 1]
            capped[i] = True
        if c <= 0.0 and i + 1 < n:
            raise _Infeasible(
                f"the thrusters cannot keep the motion going: the speed drops to zero "
                f"near s = {float(np.sum(hs[:i + 1])):.6g} even at maximum acceleration")
        zi = max(c, 0.0)
        z[i + 1] = zi
    return z, cand, capped


def _backward(b: _Bounds, hs: Array, zmax: Array | None = None
              ) -> tuple[Array, NDArray[np.bool_]]:
    """Maximum-deceleration curve from (S, 0) backward by Heun steps, capped by the
    MVC (z_max) when given.  Returns L (n+1,) and flags "on the MVC" (n+1,)."""
    n = hs.size
    z = np.zeros(n + 1)
    on_mvc = np.zeros(n + 1, dtype=bool)
    alpha = b.alpha
    sqrt = math.sqrt
    zi = 0.0
    for i in range(n - 1, -1, -1):
        h = float(hs[i])
        a0 = alpha(i + 1, sqrt(zi))
        zt = zi - 2.0 * h * a0
        a1 = alpha(i, sqrt(zt) if zt > 0.0 else 0.0)
        c = zi - h * (a0 + a1)
        if zmax is not None and c > zmax[i]:
            c = zmax[i]
            on_mvc[i] = True
        if c < 0.0 or (c == 0.0 and i > 0):
            raise _Infeasible(
                f"the motion cannot be brought to rest at s = S: even the maximum "
                f"deceleration fails near s = {float(np.sum(hs[:i])):.6g}")
        zi = c
        z[i] = zi
    return z, on_mvc


def _mvc(b: _Bounds, zcap: Array, n_samples: int = 16) -> Array:
    """z_max at each node where the MVC lies below zcap (inf elsewhere, −1 where even
    rest is infeasible): feasibility sampled on [0, √zcap], first failure bisected."""
    m = zcap.size
    idx = np.arange(m)
    xcap = np.sqrt(np.maximum(zcap, 0.0)) * (1.0 + 1e-9) + 1e-12
    frac = np.linspace(0.0, 1.0, n_samples + 1)
    xs = xcap[:, None] * frac
    ok = b.feasible(idx[:, None], xs)
    out = np.full(m, np.inf)
    out[~ok[:, 0]] = -1.0
    bad = ok[:, 0] & ~ok.all(axis=1)
    if np.any(bad):
        rows = idx[bad]
        first = np.argmin(ok[bad], axis=1)
        lo = xs[rows, first - 1]
        hi = xs[rows, first]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            fm = b.feasible(rows, mid)
            lo = np.where(fm, mid, lo)
            hi = np.where(fm, hi, mid)
            if np.all(hi - lo <= 1e-12 * np.maximum(hi, 1e-300)):
                break
        out[rows] = lo * lo
    return out


def _profile(b: _Bounds, s_nodes: Array) -> tuple[Array, Array, list[str], Array]:
    """The optimal profile: nodes (s, z) with switch points inserted, the interval
    labels and the MVC (z) at the grid nodes."""
    n = s_nodes.size - 1
    hs = np.diff(s_nodes)
    zf, candf, _ = _forward(b, hs)
    zb, on_mvc = _backward(b, hs)
    zmax = _mvc(b, np.minimum(zf, zb))
    if np.any(zmax < 0.0):
        where = s_nodes[zmax < 0.0]
        raise _Infeasible(
            f"no admissible wrench even at rest (no s̈ with A s̈ + r ∈ Z at ṡ = 0) for s in "
            f"[{where.min():.6g}, {where.max():.6g}]")
    if np.all(np.isinf(zmax)):
        lim = zb
        z = np.minimum(zf, zb)
        capped = zf[1:] > zb[1:]
        cand = candf
    else:
        lim, on_mvc = _backward(b, hs, zmax)
        z, cand, capped = _forward(b, hs, lim)
    # labels and switch insertion
    s_out = [float(s_nodes[0])]
    z_out = [float(z[0])]
    labels: list[str] = []
    for i in range(n):
        kind = (LIMIT if on_mvc[i] and on_mvc[i + 1] else BRAKE) if capped[i] else ACCELERATE
        if capped[i] and z[i] < lim[i] * (1.0 - 1e-12) and not (i > 0 and capped[i - 1]):
            # F meets L inside this interval: locate and insert the switch point
            sw = _meet(b, i, float(hs[i]), float(z[i]), float(lim[i]), float(cand[i]),
                       float(lim[i + 1]), kind == BRAKE)
            if sw is not None:
                s_out.append(float(s_nodes[i] + sw[0] * hs[i]))
                z_out.append(sw[1])
                labels.append(ACCELERATE)
        s_out.append(float(s_nodes[i + 1]))
        z_out.append(float(z[i + 1]))
        labels.append(kind)
    zmax_out = np.interp(np.asarray(s_out), s_nodes, np.where(np.isinf(zmax), 1e300, zmax))
    zmax_out = np.where(zmax_out >= 1e299, np.inf, zmax_out)
    return np.asarray(s_out), np.asarray(z_out), labels, zmax_out


def _meet(b: _Bounds, i: int, h: float, z0: float, l0: float, c1: float, l1: float,
          braking: bool) -> tuple[float, float] | None:
    """Where the forward F-step from (s_i, z0) meets L inside [s_i, s_i + h].

    Starts from the intersection of the chords (F: z0 → c1, L: l0 → l1); on a braking
    arc it then solves F(θ) = L(θ) by regula falsi with partial Heun steps — F forward
    from z0 over θh, L backward from l1 over (1 − θ)h, the bounds at the interior point
    interpolated linearly between the nodes — so that both sub-intervals keep an
    accurate constant s̈.  Returns (θ, z) or None when the meeting is at a node.
    """
    gap0, gap1 = l0 - z0, c1 - l1
    if gap0 + gap1 <= 0.0:
        return None
    theta = gap0 / (gap0 + gap1)
    zc = z0 + theta * (c1 - z0)
    if not braking:
        return (theta, zc) if 1e-9 < theta < 1.0 - 1e-9 else None
    sqrt = math.sqrt
    b0 = b.beta(i, sqrt(z0))
    a1 = b.alpha(i + 1, sqrt(l1))

    def f(th: float) -> tuple[float, float, float]:
        h1, h2 = th * h, (1.0 - th) * h
        zt = z0 + 2.0 * h1 * b0
        xt = sqrt(zt) if zt > 0.0 else 0.0
        bt = (1.0 - th) * b.beta(i, xt) + th * b.beta(i + 1, xt)
        zf = z0 + h1 * (b0 + bt)
        zt = l1 - 2.0 * h2 * a1
        xt = sqrt(zt) if zt > 0.0 else 0.0
        at = (1.0 - th) * b.alpha(i, xt) + th * b.alpha(i + 1, xt)
        zl = l1 - h2 * (a1 + at)
        return zf - zl, zf, zl

    lo, hi = 0.0, 1.0
    flo, fhi = f(lo)[0], f(hi)[0]
    if not flo < 0.0 < fhi:
        return (theta, zc) if 1e-9 < theta < 1.0 - 1e-9 else None
    th, zf, zl = theta, zc, zc
    for _ in range(30):
        val, zf, zl = f(th)
        if abs(val) <= 1e-13 * max(1.0, abs(zf)):
            break
        if val < 0.0:
            lo, flo = th, val
        else:
            hi, fhi = th, val
        th = lo - flo * (hi - lo) / (fhi - flo)
        if hi - lo < 1e-12:
            break
    if not 1e-9 < th < 1.0 - 1e-9:
        return None
    return th, 0.5 * (zf + zl)


def _linear_acceleration(ds: Array, x: Array, a0: Array) -> tuple[Array, Array, Array]:
    """Per interval, (Δt, s̈ at the start, jerk) of the motion with s̈ linear in time
    that starts with s̈ = a0, covers Δs and changes the speed from x_k to x_{k+1}.

    With j Δt² = 2(Δẋ − a0 Δt) the distance condition is the quadratic
    (a0/6) Δt² + (x_k + Δẋ/3) Δt − Δs = 0; where it has no positive root that keeps
    the speed ≥ 0 (or a0 is not finite) the interval keeps constant s̈ (j = 0).
    """
    dv = np.diff(x)
    const_dt = 2.0 * ds / (x[:-1] + x[1:])
    const_a = dv / const_dt
    qa = a0 / 6.0
    qb = x[:-1] + dv / 3.0
    disc = qb * qb + 4.0 * qa * ds
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        # the root of qa Δt² + qb Δt − Δs nearest the constant-s̈ one, written stably
        dt = np.where(qb > 0.0, 2.0 * ds / (qb + root), (root - qb) / (2.0 * qa))
        jerk = 2.0 * (dv - a0 * dt) / (dt * dt)
    good = np.isfinite(a0) & (disc >= 0.0) & np.isfinite(dt) & (dt > 0.0) & np.isfinite(jerk)
    # the speed stays ≥ 0 inside the interval (a quadratic in τ: check its vertex)
    with np.errstate(invalid="ignore", divide="ignore"):
        tv = np.where(jerk != 0.0, -a0 / jerk, -1.0)
    inside = good & (tv > 0.0) & (tv < dt)
    vmin = x[:-1] + tv * (a0 + 0.5 * jerk * tv)
    good &= ~(inside & (vmin < 0.0))
    # and stays within a factor of the constant-s̈ interval (no far-off root)
    good &= np.abs(dt - const_dt) <= 0.5 * const_dt
    return (np.where(good, dt, const_dt), np.where(good, a0, const_a),
            np.where(good, jerk, 0.0))


def _assemble(s: Array, z: Array, labels: list[str], start_acc: Array | None = None
              ) -> tuple[NodeScaling, list[tuple[float, str]], list[tuple[float, float, str]],
                         list[float]]:
    """The node scaling of a profile (s, z = ṡ²) and its arcs.  With ``start_acc``
    (the active bound of each interval at its start node, nan for none) s̈ is linear
    in time on each interval, from that bound to about the bound at its end (the
    trapezoidal rule of the Heun steps); otherwise constant."""
    x = np.sqrt(np.maximum(z, 0.0))
    ds = np.diff(s)
    denom = x[:-1] + x[1:]
    if np.any(denom <= 0.0):
        raise _Infeasible("the profile stops inside the path (ṡ = 0 on a whole interval)")
    if start_acc is None:
        dt = 2.0 * ds / denom
        acc = (z[1:] - z[:-1]) / (2.0 * ds)
        jerk = None
    else:
        dt, acc, jerk = _linear_acceleration(ds, x, start_acc)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    scaling = NodeScaling(t, s.copy(), x, acc, jerk)
    arcs: list[tuple[float, float, str]] = []
    switches: list[tuple[float, str]] = []
    times: list[float] = []
    start = 0
    for k in range(1, len(labels) + 1):
        if k == len(labels) or labels[k] != labels[start]:
            arcs.append((float(s[start]), float(s[k]), labels[start]))
            if k < len(labels):
                switches.append((float(s[k]), f"{labels[start]}→{labels[k]}"))
                times.append(float(t[k]))
            start = k
    return scaling, switches, arcs, times


def _static_part(path: PathDynamics, zon: Zonotope, s_nodes: Array) -> tuple[Array, float,
                                                                              float]:
    """Out-of-span part (m, 6) of the static wrench r(s, 0), its largest norm, and the
    largest relative out-of-span part |P⊥A| / |A| of the inertial term."""
    a, r0 = path.affine(s_nodes, np.zeros_like(s_nodes))
    perp = zon.out_of_span(r0)
    na = np.linalg.norm(a, axis=-1)
    if np.any(na <= 0.0) or not np.all(np.isfinite(na)):
        raise InputError("path: expected A(s) ≠ 0 (accelerating along the path needs a "
                         "wrench), found A = 0 at some s")
    rel = float(np.max(np.linalg.norm(zon.out_of_span(a), axis=-1) / na))
    return perp, float(np.max(np.linalg.norm(perp, axis=-1))), rel


def _span_failure(zon: Zonotope, perp: Array, unattainable: float, rel_a: float,
                  tol_abs: float, drop: bool, s_nodes: Array) -> str:
    """Why the working thrusters cannot follow the path at all ('' if they may)."""
    if rel_a > 1e-6:
        return (f"the working thrusters cannot produce the wrench A = G V needed to "
                f"accelerate along the path ({100 * rel_a:.3g} % of it lies outside their "
                f"span): the path is not a decoupling direction for this input set")
    if unattainable > tol_abs and not drop:
        bad = s_nodes[np.linalg.norm(perp, axis=-1) > tol_abs]
        return (f"the potential (static) wrench has a part of up to {unattainable:.4g} N "
                f"(N·m) outside the span of the working thrusters for s in "
                f"[{bad.min():.6g}, {bad.max():.6g}]; pass drop_unattainable_potential=True "
                f"to ignore it")
    return ""


def _check_inputs(path: PathDynamics, zon: Zonotope) -> float:
    if not isinstance(zon, Zonotope):
        raise InputError(f"zonotope: expected a Zonotope, found {type(zon).__name__}")
    length = float(getattr(path, "length", float("nan")))
    if not (math.isfinite(length) and length > 0.0):
        raise InputError(f"path.length: expected a positive number, found {length}")
    return length


def _infeasible(message: str, method: str, unattainable: float, path: PathDynamics,
                zon: Zonotope) -> TimeOptimalResult:
    empty = np.zeros(0)
    return TimeOptimalResult(math.inf, "infeasible", message, empty, empty, empty, [], [],
                             [], None, method, unattainable, 0.0, None, 0.0, path, zon)


def _sampled_violation(path: PathDynamics, zon: Zonotope, scaling: NodeScaling,
                       shift_of: Callable[[Array], Array], per_interval: int = SAMPLES_PER_INTERVAL
                       ) -> Array:
    """Per node interval, the largest facet violation max_j(n_jᵀw − o_j) of the
    scaling's wrench over Z (negative: the distance inside), at both ends of the
    interval and at ``per_interval − 1`` times evenly spaced inside it."""
    t = scaling.t_nodes
    frac = np.linspace(0.0, 1.0, per_interval + 1)
    k = np.repeat(np.arange(t.size - 1), frac.size)
    tau = (np.diff(t)[:, None] * frac).ravel()
    # each interval with its own coefficients, both ends included (s̈ may jump at nodes)
    v0, a0 = scaling.v_nodes[k], scaling.accelerations[k]
    j0 = np.zeros_like(tau) if scaling.jerks is None else scaling.jerks[k]
    ss = np.minimum(scaling.s_nodes[k] + tau * (v0 + tau * (0.5 * a0 + tau * j0 / 6.0)),
                    scaling.s_nodes[k + 1])
    xx = np.maximum(v0 + tau * (a0 + 0.5 * j0 * tau), 0.0)
    acc = a0 + j0 * tau
    a, r = path.affine(ss, xx)
    w = a * acc[:, None] + r - shift_of(ss)
    worst = zon.facet_violation(w)
    # the part outside span(B) (zero for a decoupling path, up to round-off)
    off = np.linalg.norm(zon.out_of_span(w), axis=-1)
    worst = np.where(off <= 1e-9 * zon.scale, worst, np.maximum(worst, off))
    return np.asarray(np.max(worst.reshape(-1, frac.size), axis=1), dtype=np.float64)


def _wrench_excess(path: PathDynamics, zon: Zonotope, s: Array, z: Array, shift_of: Callable[
        [Array], Array]) -> float:
    """Largest excess of the profile's wrench over Z, sampled densely in every node
    interval (0 when inside)."""
    scaling = _assemble(s, z, ["x"] * (s.size - 1))[0]
    return max(0.0, float(np.max(_sampled_violation(path, zon, scaling, shift_of))))


def _shift_function(path: PathDynamics, zon: Zonotope, drop: bool) -> Callable[[Array], Array]:
    def shift(s: Array) -> Array:
        if not drop:
            return np.zeros(np.shape(s) + (6,))
        _, r0 = path.affine(s, np.zeros_like(s))
        return zon.out_of_span(r0)
    return shift


def time_optimal(
    path: PathDynamics,
    zonotope: Zonotope,
    *,
    n_grid: int = DEFAULT_GRID,
    tol: float = DEFAULT_TOL,
    drop_unattainable_potential: bool = False,
    estimate_error: bool = False,
    mode: str = "auto",
    refine: bool = True,
) -> TimeOptimalResult:
    """Fastest rest-to-rest scaling s(t) of ``path`` with the wrench in ``zonotope``.

    Parameters
    ----------
    path : a :class:`PathDynamics` (e.g. :class:`KinematicPath`).
    zonotope : the attainable wrenches of the working thrusters.
    n_grid : number of grid intervals in s (Heun steps; second order).
    refine : first solve on n_grid/2 uniform intervals, then on n_grid intervals
        placed by equidistributing Δs/S + Δt/T + Δs̈/TV(s̈) along that first profile
        (fine steps at the slow ends and where the optimal s̈ changes fast, e.g. short
        braking arcs), so that the piecewise-constant s̈ of the scaling stays close to
        the bounds.
    tol : feasibility tolerance relative to the size of Z (also the tolerance on the
        out-of-span part of the wrench).
    drop_unattainable_potential : the part of the static wrench r(s, 0) outside
        span(B_w) (potential forces the thrusters cannot balance) makes the motion
        infeasible unless this is True, in which case it is ignored (removed from r).
    estimate_error : also solve on n_grid/2 and report a Richardson error estimate.
    mode : "auto" (polynomial evaluation when r is quadratic in ṡ, checked),
        "direct" (call the model at every evaluation) or "polynomial".
    """
    length = _check_inputs(path, zonotope)
    if int(n_grid) < 4:
        raise InputError(f"n_grid: expected an integer >= 4, found {n_grid}")
    if mode not in ("auto", "direct", "polynomial"):
        raise InputError(f"mode: expected 'auto', 'direct' or 'polynomial', found {mode!r}")
    n = int(n_grid)
    s_nodes = np.linspace(0.0, length, n + 1)
    tol_abs = float(tol) * zonotope.scale
    perp, unattainable, rel_a = _static_part(path, zonotope, s_nodes)
    method = "phase-plane"
    why = _span_failure(zonotope, perp, unattainable, rel_a, tol_abs,
                        drop_unattainable_potential, s_nodes)
    if why:
        return _infeasible(why, method, unattainable, path, zonotope)
    shift_of = _shift_function(path, zonotope, drop_unattainable_potential)
    mode_used = [""]

    def solve(nodes: Array, margin: Array | None = None
              ) -> tuple[Array, Array, list[str], Array]:
        shift = shift_of(nodes)
        bounds: _Bounds | None = None
        if mode != "direct":
            bounds = _probe_polynomial(path, zonotope, nodes, shift, tol_abs, margin)
            if bounds is None and mode == "polynomial":
                raise InputError("mode: 'polynomial' requested but r is not a quadratic "
                                 "polynomial in ṡ (speed-dependent drag tables or a current)")
        if bounds is None:
            bounds = _DirectBounds(path, zonotope, nodes, shift, tol_abs, margin)
        mode_used[0] = bounds.mode
        out = _profile(bounds, nodes)
        if bounds.mode == "polynomial" and mode == "auto" and not _poly_matches(
                path, zonotope, out[0], np.sqrt(np.maximum(out[1], 0.0))):
            # the quadratic model does not hold at the speeds actually used
            bounds = _DirectBounds(path, zonotope, nodes, shift, tol_abs, margin)
            mode_used[0] = bounds.mode
            out = _profile(bounds, nodes)
        return out

    try:
        if refine:
            s, z, labels, _ = solve(np.linspace(0.0, length, max(4, n // 2) + 1))
            a1, r1 = path.affine(s, np.sqrt(np.maximum(z, 0.0)))
            lo1, hi1 = zonotope.interval(a1, r1 - shift_of(s), tol_abs)
            s_nodes = _adapted_grid(s, z, labels, n, lo1, hi1)
        # keep the wrench inside Z between the nodes too: move the facets inward, at
        # the grid nodes around every interval whose sampled wrench is not GUARD inside
        # every facet, by 1.25 × its excess, and solve again
        guard = GUARD * zonotope.scale
        margin = np.zeros(s_nodes.size)
        for _ in range(MAX_MARGIN_ROUNDS):
            s, z, labels, zmax = solve(s_nodes, margin)
            x = np.sqrt(np.maximum(z, 0.0))
            a_n, r_n = path.affine(s, x)
            lo_n, hi_n = _shrunk_interval(zonotope, a_n, r_n - shift_of(s), tol_abs,
                                          np.interp(s, s_nodes, margin))
            start = np.array([hi_n[k] if kind == ACCELERATE else lo_n[k] if kind == BRAKE
                              else np.nan for k, kind in enumerate(labels)])
            scaling, switches, arcs, times = _assemble(s, z, labels, start)
            per = _sampled_violation(path, zonotope, scaling, shift_of)
            worst = float(np.max(per))
            if worst <= -guard:
                break
            grow = np.zeros(s_nodes.size)
            for k in np.flatnonzero(per > -guard):
                i0 = max(int(np.searchsorted(s_nodes, s[k], side="right")) - 1, 0)
                i1 = min(int(np.searchsorted(s_nodes, s[k + 1], side="left")), s_nodes.size - 1)
                grow[i0:i1 + 1] = np.maximum(grow[i0:i1 + 1], 1.25 * (per[k] + guard))
            margin = margin + grow
    except _Infeasible as exc:
        return _infeasible(str(exc), f"{method} ({mode_used[0]})", unattainable, path,
                           zonotope)
    excess = max(0.0, worst)
    err = None
    if estimate_error:
        half = time_optimal(path, zonotope, n_grid=max(4, n // 2), tol=tol,
                            drop_unattainable_potential=drop_unattainable_potential,
                            mode=mode, refine=refine)
        if half.success:
            err = abs(scaling.duration - half.duration) / 3.0
    return TimeOptimalResult(
        scaling.duration, "optimal",
        f"time-optimal scaling on {n} intervals: {len(arcs)} arcs, T = "
        f"{scaling.duration:.6g} s", s, np.sqrt(np.maximum(z, 0.0)), np.sqrt(zmax),
        switches, arcs, times, scaling, f"{method} ({mode_used[0]})", unattainable, excess,
        err, float(np.max(margin)), path, zonotope, drop_unattainable_potential)


def _adapted_grid(s: Array, z: Array, labels: list[str], n: int, lo: Array,
                  hi: Array) -> Array:
    """n intervals equidistributing Δs/S + Δt/T + Δs̈/TV along a first profile.

    Δs̈ is the change of the active bound across each interval (β on accelerating,
    α on braking arcs, the profile's own s̈ on the velocity limit; lo, hi are α, β at
    the profile nodes) and TV its total: fine steps where the motion spends its time
    (the slow ends) and where the optimal s̈ changes fast (short braking arcs, starts
    against linear damping)."""
    ds = np.diff(s)
    acc = (z[1:] - z[:-1]) / (2.0 * ds)
    var = np.zeros(acc.size)
    for kk, kind in enumerate(labels):
        if kind == ACCELERATE:
            var[kk] = abs(hi[kk + 1] - hi[kk])
        elif kind == BRAKE:
            var[kk] = abs(lo[kk + 1] - lo[kk])
        else:
            var[kk] = 0.5 * (abs(acc[kk] - acc[kk - 1]) if kk > 0 else 0.0) + 0.5 * (
                abs(acc[kk + 1] - acc[kk]) if kk + 1 < acc.size else 0.0)
    var = np.where(np.isfinite(var), var, 0.0)
    tv = float(np.sum(var))
    length = float(s[-1] - s[0])
    x = np.sqrt(np.maximum(z, 0.0))
    dt = 2.0 * ds / np.maximum(x[:-1] + x[1:], 1e-300)
    seg = ds / length + 1.0 * dt / float(np.sum(dt)) + (var / tv if tv > 0.0 else 0.0)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, cum[-1], n + 1)
    k = np.clip(np.searchsorted(cum, target, side="right") - 1, 0, ds.size - 1)
    frac = np.clip((target - cum[k]) / np.maximum(seg[k], 1e-300), 0.0, 1.0)
    # inside an old interval, place the new nodes uniformly in time (s quadratic in t):
    # near the rest ends this gives nodes uniform in ṡ rather than in s
    tau = frac * dt[k]
    nodes = np.minimum(s[k] + x[k] * tau + 0.5 * acc[k] * tau * tau, s[k + 1])
    nodes = np.maximum.accumulate(nodes)
    nodes[0], nodes[-1] = s[0], s[-1]
    return np.asarray(nodes, dtype=np.float64)


def _poly_matches(path: PathDynamics, zon: Zonotope, s: Array, x: Array) -> bool:
    """Whether r(s, ṡ) at the profile equals the quadratic fitted at the grid nodes."""
    xs = np.stack([np.zeros_like(s), np.ones_like(s), 2.0 * np.ones_like(s), x])
    ss = np.broadcast_to(s, xs.shape)
    _, r = path.affine(ss, xs)
    r2 = 0.5 * (r[2] - 2.0 * r[1] + r[0])
    r1 = r[1] - r[0] - r2
    model = r[0] + x[:, None] * r1 + (x * x)[:, None] * r2
    return bool(np.max(np.abs(model - r[3])) <= 1e-8 * zon.scale)


# =====================================================================================
# Brute-force reference: dynamic programming on an (s, ṡ²) lattice
# =====================================================================================
def brute_force_time_optimal(
    path: PathDynamics,
    zonotope: Zonotope,
    n_s: int = 2000,
    n_v: int = 100,
    *,
    tol: float = DEFAULT_TOL,
    drop_unattainable_potential: bool = False,
    v_max: float | None = None,
    chunk: int = 4000,
) -> TimeOptimalResult:
    """Independent reference: dynamic programming over an (s, z = ṡ²) lattice.

    With n_s steps of length h and constant s̈ = u_i on each, z_{i+1} = z_i + 2h u_i
    and the admissibility α(s_i, ṡ_i) ≤ u_i ≤ β(s_i, ṡ_i) is checked at the start of
    each step (first order).  The Bellman recursion of the minimum-time problem with
    a 0/∞ terminal cost reduces to the controllable sets K_i = [0, L_i]:

    .. math::

        L_N = 0, \\qquad
        L_i = \\max\\{z \\in \\mathcal F_i : z + 2h\\,\\alpha_i(z) \\le L_{i+1}\\},

    with 𝓕_i the admissible z at s_i — evaluated on n_v + 1 lattice values of z at
    every node (the MVC refined by bisection), the root between lattice values by
    linear interpolation.  The forward sweep then takes the largest admissible step,
    z_{i+1} = min(z_i + 2h β_i(z_i), L_{i+1}), β evaluated exactly.  No polynomial
    model, no Heun steps, no switching-point logic: it uses only ``path.affine`` and
    ``Zonotope.interval``.  The lattice top is a speed the motion provably cannot
    reach (X² ≥ 2 S max β over ṡ ≤ X) unless ``v_max`` is given.
    """
    length = _check_inputs(path, zonotope)
    if n_s < 4 or n_v < 4:
        raise InputError(f"n_s, n_v: expected integers >= 4, found {n_s}, {n_v}")
    s_nodes = np.linspace(0.0, length, n_s + 1)
    h = length / n_s
    tol_abs = float(tol) * zonotope.scale
    method = "dynamic programming"
    perp, unattainable, rel_a = _static_part(path, zonotope, s_nodes)
    why = _span_failure(zonotope, perp, unattainable, rel_a, tol_abs,
                        drop_unattainable_potential, s_nodes)
    if why:
        return _infeasible(why, method, unattainable, path, zonotope)
    shift = perp if drop_unattainable_potential else np.zeros_like(perp)

    def interval(idx: Any, x: Any) -> tuple[Array, Array]:
        flat_i = np.asarray(idx).ravel()
        flat_x = np.asarray(x, dtype=float).ravel()
        lo = np.empty(flat_x.size)
        hi = np.empty(flat_x.size)
        for k in range(0, flat_x.size, chunk):
            sl = slice(k, k + chunk)
            a, r = path.affine(s_nodes[flat_i[sl]], flat_x[sl])
            lo[sl], hi[sl] = zonotope.interval(a, r - shift[flat_i[sl]], tol_abs)
        return lo.reshape(np.shape(x)), hi.reshape(np.shape(x))

    nodes = np.arange(n_s + 1)
    if v_max is None:
        geo = np.concatenate([[0.0], 1e-4 * 2.0 ** np.arange(44)])
        lo_g, hi_g = interval(np.broadcast_to(nodes[:, None], (nodes.size, geo.size)),
                              np.broadcast_to(geo, (nodes.size, geo.size)))
        beta_ok = np.where(lo_g <= hi_g, hi_g, -np.inf)
        running = np.maximum.accumulate(np.max(beta_ok, axis=0))
        good = geo * geo >= 2.0 * length * np.maximum(running, 0.0)
        good[0] = False
        if not np.any(good):
            return _infeasible("brute force: no speed bound found for the lattice "
                               "(pass v_max)", method, unattainable, path, zonotope)
        top = 1.1 * float(geo[np.argmax(good)])
    else:
        top = float(v_max)
    zlat = np.linspace(0.0, top * top, n_v + 1)
    xlat = np.sqrt(zlat)
    grid_i = np.broadcast_to(nodes[:, None], (nodes.size, zlat.size))
    lo_l, hi_l = interval(grid_i, np.broadcast_to(xlat, grid_i.shape))
    feas = lo_l <= hi_l
    if not np.all(feas[:, 0]):
        where = s_nodes[~feas[:, 0]]
        return _infeasible(f"no admissible wrench even at rest for s in [{where.min():.6g}, "
                           f"{where.max():.6g}]", method, unattainable, path, zonotope)
    first_bad = np.where(feas.all(axis=1), zlat.size, np.argmin(feas, axis=1))
    # refine the MVC between the last feasible and first infeasible lattice values
    ztop = np.full(nodes.size, zlat[-1])
    rows = nodes[first_bad < zlat.size]
    if rows.size:
        xl = xlat[first_bad[rows] - 1]
        xh = xlat[first_bad[rows]]
        for _ in range(50):
            mid = 0.5 * (xl + xh)
            lo_m, hi_m = interval(rows, mid)
            okm = lo_m <= hi_m
            xl = np.where(okm, mid, xl)
            xh = np.where(okm, xh, mid)
        ztop[rows] = xl * xl
    alpha_top, _ = interval(nodes, np.sqrt(ztop))

    lim = np.zeros(n_s + 1)
    on_mvc = np.zeros(n_s + 1, dtype=bool)
    for i in range(n_s - 1, -1, -1):
        m = int(first_bad[i])
        zz = np.concatenate([zlat[:m], [ztop[i]]]) if m < zlat.size else zlat
        aa = np.concatenate([lo_l[i, :m], [alpha_top[i]]]) if m < zlat.size else lo_l[i]
        g = zz + 2.0 * h * aa
        target = lim[i + 1]
        over = g > target
        if over[0]:
            return _infeasible(f"brute force: the motion cannot be stopped at s = S "
                               f"(from s = {s_nodes[i]:.6g})", method, unattainable, path,
                               zonotope)
        if not np.any(over):
            lim[i] = zz[-1]
            on_mvc[i] = m < zlat.size
            continue
        j = int(np.argmax(over))
        frac = (target - g[j - 1]) / (g[j] - g[j - 1])
        lim[i] = zz[j - 1] + frac * (zz[j] - zz[j - 1])
    z = np.zeros(n_s + 1)
    labels: list[str] = []
    for i in range(n_s):
        beta = float(interval(np.array([i]), np.array([math.sqrt(z[i])]))[1][0])
        cand = z[i] + 2.0 * h * beta
        if cand > lim[i + 1]:
            z[i + 1] = lim[i + 1]
            labels.append(LIMIT if on_mvc[i] and on_mvc[i + 1] else BRAKE)
        else:
            z[i + 1] = cand
            labels.append(ACCELERATE)
        if z[i + 1] <= 0.0 and i + 1 < n_s:
            return _infeasible(f"brute force: the speed drops to zero near s = "
                               f"{s_nodes[i + 1]:.6g}", method, unattainable, path, zonotope)
    try:
        scaling, switches, arcs, times = _assemble(s_nodes, z, labels)
    except _Infeasible as exc:
        return _infeasible(str(exc), method, unattainable, path, zonotope)
    shift_of = _shift_function(path, zonotope, drop_unattainable_potential)
    excess = _wrench_excess(path, zonotope, s_nodes, z, shift_of)
    zmax = np.where(first_bad < zlat.size, ztop, np.inf)
    return TimeOptimalResult(
        scaling.duration, "optimal",
        f"dynamic programming on {n_s} x {n_v} lattice: T = {scaling.duration:.6g} s",
        s_nodes, np.sqrt(z), np.sqrt(zmax), switches, arcs, times, scaling, method,
        unattainable, excess, None, 0.0, path, zonotope, drop_unattainable_potential)


# =====================================================================================
# Few switchings: a piecewise-constant thrust schedule tuned on the simulator
# =====================================================================================
def _split_arcs(result: TimeOptimalResult, count: int) -> list[tuple[float, float, str]]:
    """``count`` constant-thrust arcs (t_start, t_end, kind) following the optimal
    arcs: each optimal arc gets at least one (the shortest merged into a neighbour
    when count is smaller), the rest in proportion to duration."""
    sc = result.scaling
    assert sc is not None
    bounds = [0.0, *result.switch_times, sc.duration]
    phases = [(bounds[i], bounds[i + 1], result.arcs[i][2]) for i in range(len(bounds) - 1)]
    while len(phases) > count and len(phases) > 1:
        j = int(np.argmin([b - a for a, b, _ in phases]))
        if j == 0:
            phases[0:2] = [(phases[0][0], phases[1][1], phases[1][2])]
        else:
            phases[j - 1:j + 1] = [(phases[j - 1][0], phases[j][1], phases[j - 1][2])]
    per = [1] * len(phases)
    lengths = np.array([b - a for a, b, _ in phases])
    for _ in range(max(0, count - len(phases))):
        per[int(np.argmax(lengths / np.array(per)))] += 1
    out = []
    for (a, b, kind), m in zip(phases, per, strict=True):
        edges = np.linspace(a, b, m + 1)
        out += [(float(edges[j]), float(edges[j + 1]), kind) for j in range(m)]
    return out


def _arc_forces(result: TimeOptimalResult, arcs: list[tuple[float, float, str]]) -> Array:
    """Thruster forces (len(arcs), n) for each arc: the extreme attainable wrench of
    the arc's kind at its starting state — A β + r (accelerate), A α + r (brake), the
    optimal A s̈ + r (limit) — allocated within the limits."""
    sc, path, zon = result._need()
    t0 = np.array([a for a, _, _ in arcs])
    s0, x0 = sc.s(t0), sc.ds(t0)
    a, r = path.affine(s0, x0)
    if result.drop_potential:
        _, rs = path.affine(s0, np.zeros_like(s0))
        r = r - zon.out_of_span(rs)
    lo, hi = zon.interval(a, r)
    mid = np.array([sc.dds(min(ta + 1e-9 * max(tb - ta, 0.0), tb)) for ta, tb, _ in arcs])
    acc = np.where([k == ACCELERATE for _, _, k in arcs], hi,
                   np.where([k == BRAKE for _, _, k in arcs], lo, mid))
    acc = np.clip(acc, np.minimum(lo, hi), np.maximum(lo, hi))
    u, _ = zon.allocate(a * acc[:, None] + r)
    return np.clip(zon.full_forces(u), zon.full_forces(zon.lo), zon.full_forces(zon.hi))


def _final_errors(path: KinematicPath, run: SimulationResult) -> tuple[float, float, float,
                                                                       float, Array]:
    rg, bg = path.goal
    pos = run.positions[-1] - bg
    att = log_so3(rg.T @ run.rotations[-1])
    nu = run.twists[-1, :3]
    om = run.twists[-1, 3:]
    return (float(np.linalg.norm(pos)), float(np.degrees(np.linalg.norm(att))),
            float(np.linalg.norm(nu)), float(np.linalg.norm(om)),
            np.concatenate([pos, att, nu, om]))


def few_switch(
    path: KinematicPath,
    zonotope: Zonotope,
    vehicle: Vehicle,
    k: int,
    *,
    t_optimal: float | TimeOptimalResult | None = None,
    dt: float | None = None,
    position_tol: float = 1e-3,
    attitude_tol_deg: float = 0.1,
    speed_tol: float = 1e-3,
    max_nfev: int = 20,
) -> FewSwitchResult:
    """Piecewise-constant thruster forces with at most k switchings (k + 1 arcs).

    Method: the time-optimal solution is cut into k + 1 arcs in time (every optimal
    arc — accelerate, brake, limit — gets at least one, the others in proportion to
    their durations).  Each arc holds the thruster forces of the extreme wrench of
    its kind at the arc's starting state (A β + r accelerating, A α + r braking;
    bounded least-squares allocation, within [lo, hi]).  The arc durations τ_j ≥ 0
    are then tuned on the full simulator (geoauv.simulation.simulate from rest at g0
    with ``thruster_input(..., times=...)``), first by least squares on the weighted
    final-state error

    .. math::

        e(\\tau) = \\big(\\Delta b,\\; \\ell \\log(R_g^T R(T)),\\; \\bar t\\,\\nu(T),\\;
                   \\ell \\bar t\\,\\Omega(T)\\big), \\qquad \\ell = 1\\,\\mathrm m,\\;
                   \\bar t = T^*/4,

    then, when the k + 1 durations are more than the m directions of e they control
    (singular values of ∂e/∂τ), by SLSQP on

    .. math::

        \\min_{\\tau \\ge 0} \\sum_j \\tau_j \\quad \\text{s.t.} \\quad
        U_m^T e(\\tau) = U_m^T e(\\tau^{(1)}),

    i.e. the shortest schedule that keeps the first-stage final error.  With
    potential forces that change along the path, or Coriolis terms, constant forces
    cannot follow the path: the final errors are reported as they are and ``status``
    is "approximate" when they exceed the tolerances.

    vehicle : the vehicle that is simulated (normally the path's own; another one,
        e.g. with perturbed parameters, shows how the schedule degrades).
    t_optimal : the time-optimal result (or its duration) to compare with; computed
        when None.  dt : simulator step (default min(0.05, T*/100)).
    """
    if not isinstance(path, KinematicPath):
        raise InputError(f"path: expected a KinematicPath (few_switch simulates the "
                         f"vehicle), found {type(path).__name__}")
    if isinstance(k, bool) or int(k) != k or k < 0:
        raise InputError(f"k: expected a non-negative integer, found {k}")
    k = int(k)
    opt = t_optimal if isinstance(t_optimal, TimeOptimalResult) else time_optimal(
        path, zonotope)
    if not opt.success or opt.scaling is None:
        raise InputError(f"path: the time-optimal problem is infeasible ({opt.message})")
    t_star = opt.duration if t_optimal is None or isinstance(
        t_optimal, TimeOptimalResult) else float(t_optimal)
    arcs = _split_arcs(opt, k + 1)
    forces = _arc_forces(opt, arcs)
    bmat = vehicle.thruster_matrix
    if bmat.shape[1] != forces.shape[1]:
        raise InputError(f"vehicle: expected {forces.shape[1]} thrusters (as the "
                         f"zonotope), found {bmat.shape[1]}")
    step = min(0.05, opt.duration / 100.0) if dt is None else float(dt)
    tbar = max(opt.duration / 4.0, 1e-3)
    weights = np.concatenate([np.ones(6), np.full(6, tbar)])
    cache: dict[tuple[float, ...], SimulationResult] = {}

    def run(tau: Array) -> SimulationResult:
        tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
        key = tuple(np.round(tau, 13))
        hit = cache.get(key)
        if hit is not None:
            return hit
        total = max(float(np.sum(tau)), 1e-6)
        times = np.concatenate([[0.0], np.cumsum(tau)[:-1]])
        keep = np.concatenate([[True], np.diff(times) > 1e-12])
        ctl = thruster_input(bmat, forces[keep], times=times[keep])
        res = simulate(vehicle, total, ctl, initial_pose=(path.start_rotation,
                                                          path.start_position),
                       dt=min(step, total / 10.0), record_dt=total)
        cache[key] = res
        return res

    def residual(tau: Array) -> Array:
        return _final_errors(path, run(tau))[4] * weights

    tau0 = np.array([b - a for a, b, _ in arcs])
    scale = np.maximum(tau0, 0.05 * opt.duration)
    fit = least_squares(residual, tau0, bounds=(0.0, np.inf), x_scale=scale,
                        diff_step=1e-6, max_nfev=max_nfev, xtol=1e-9, ftol=1e-9,
                        gtol=1e-12)
    tau = np.maximum(fit.x, 0.0)
    jac = np.asarray(fit.jac)
    u_svd, sv, _ = np.linalg.svd(jac, full_matrices=False)
    rank = int(np.sum(sv > 1e-6 * sv[0])) if sv.size and sv[0] > 0 else 0
    if k + 1 > rank > 0:
        um = u_svd[:, :rank]
        target = um.T @ residual(tau)

        def cons(t: Array) -> Array:
            return np.asarray(um.T @ residual(t) - target, dtype=np.float64)

        sl = minimize(lambda t: float(np.sum(t)), tau, jac=lambda t: np.ones_like(t),
                      method="SLSQP", bounds=[(0.0, None)] * tau.size,
                      constraints=[{"type": "eq", "fun": cons}],
                      options={"maxiter": 30, "ftol": 1e-10, "eps": 1e-6})
        cand = np.maximum(sl.x, 0.0)
        if (np.sum(cand) < np.sum(tau) and float(np.sum(residual(cand) ** 2))
                <= float(np.sum(residual(tau) ** 2)) * (1.0 + 1e-3) + 1e-14):
            tau = cand
    final = run(tau)
    pos_err, att_err, speed, ang, _ = _final_errors(path, final)
    duration = float(np.sum(tau))
    edges = np.cumsum(tau)[:-1]
    fscale = max(1.0, float(np.abs(forces).max()))
    changes = sum(1 for j in range(k) if tau[j + 1] > 1e-12 and
                  np.linalg.norm(forces[j + 1] - forces[j]) > 1e-9 * fscale)
    ok = (pos_err <= position_tol and att_err <= attitude_tol_deg and speed <= speed_tol
          and ang <= speed_tol)
    gap = duration / t_star - 1.0
    msg = (f"{k + 1} arcs, {changes} switchings, T = {duration:.6g} s "
           f"({100 * gap:+.2f} % of the optimum); final error {pos_err:.3g} m, "
           f"{att_err:.3g} deg, {speed:.3g} m/s, {ang:.3g} rad/s")
    if not ok:
        msg += (" — constant thrusts cannot follow this path exactly (potential forces "
                "that vary along s, or Coriolis terms): the final errors are real")
    return FewSwitchResult(duration, edges, tau, forces, changes, pos_err, att_err, speed,
                           ang, t_star, gap, "converged" if ok else "approximate", msg,
                           final)
