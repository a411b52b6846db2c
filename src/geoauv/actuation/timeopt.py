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
The shared pieces (results, profile assembly, span checks) are in
:mod:`geoauv.actuation.profile`; the dynamic-programming reference solver is
:func:`geoauv.actuation.timeopt_reference.brute_force_time_optimal`, and the
simulator-driven few-switch schedules are :mod:`geoauv.mission.few_switch`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .path_dynamics import PathDynamics
from .profile import (
    ACCELERATE,
    BRAKE,
    LIMIT,
    NodeScaling,
    ProfileInfeasible,
    TimeOptimalResult,
    assemble_profile,
    check_problem,
    infeasible_result,
    potential_shift,
    sampled_violation,
    span_failure,
    static_part,
)
from .zonotope import DEFAULT_TOL, Zonotope, interval_from_halfspaces

__all__ = [
    "DEFAULT_GRID",
    "GUARD",
    "MAX_MARGIN_ROUNDS",
    "NodeScaling",
    "TimeOptimalResult",
    "time_optimal",
]

Array = NDArray[np.float64]

#: default number of grid intervals of :func:`time_optimal`
DEFAULT_GRID = 300

#: the profile's wrench is kept this far inside every facet of Z (relative to its size):
#: a band for the wrench between the checked samples (its change there is O(Δt²))
GUARD = 1e-6

#: largest number of margin rounds of :func:`time_optimal`
MAX_MARGIN_ROUNDS = 12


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
    return interval_from_halfspaces(np.asarray(a @ normals.T), np.asarray(offsets - r @ normals.T))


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
            raise ProfileInfeasible(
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
            raise ProfileInfeasible(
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
        raise ProfileInfeasible(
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

    Returns
    -------
    TimeOptimalResult
        ``status`` "optimal" with the scaling, its arcs and switch times, or
        "infeasible" with the reason in ``message``.
    """
    length = check_problem(path, zonotope)
    if int(n_grid) < 4:
        raise InputError(f"n_grid: expected an integer >= 4, found {n_grid}")
    if mode not in ("auto", "direct", "polynomial"):
        raise InputError(f"mode: expected 'auto', 'direct' or 'polynomial', found {mode!r}")
    n = int(n_grid)
    s_nodes = np.linspace(0.0, length, n + 1)
    tol_abs = float(tol) * zonotope.scale
    perp, unattainable, rel_a = static_part(path, zonotope, s_nodes)
    method = "phase-plane"
    why = span_failure(zonotope, perp, unattainable, rel_a, tol_abs,
                       drop_unattainable_potential, s_nodes)
    if why:
        return infeasible_result(why, method, unattainable, path, zonotope)
    shift_of = potential_shift(path, zonotope, drop_unattainable_potential)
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
            scaling, switches, arcs, times = assemble_profile(s, z, labels, start)
            per = sampled_violation(path, zonotope, scaling, shift_of)
            worst = float(np.max(per))
            if worst <= -guard:
                break
            grow = np.zeros(s_nodes.size)
            for k in np.flatnonzero(per > -guard):
                i0 = max(int(np.searchsorted(s_nodes, s[k], side="right")) - 1, 0)
                i1 = min(int(np.searchsorted(s_nodes, s[k + 1], side="left")), s_nodes.size - 1)
                grow[i0:i1 + 1] = np.maximum(grow[i0:i1 + 1], 1.25 * (per[k] + guard))
            margin = margin + grow
    except ProfileInfeasible as exc:
        return infeasible_result(str(exc), f"{method} ({mode_used[0]})", unattainable, path,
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
    def jump(a: float, b: float) -> float:
        """|b − a|, 0 where a bound is infinite (no constraint active there)."""
        return abs(b - a) if np.isfinite(a) and np.isfinite(b) else 0.0

    for kk, kind in enumerate(labels):
        if kind == ACCELERATE:
            var[kk] = jump(hi[kk], hi[kk + 1])
        elif kind == BRAKE:
            var[kk] = jump(lo[kk], lo[kk + 1])
        else:
            var[kk] = 0.5 * (jump(acc[kk - 1], acc[kk]) if kk > 0 else 0.0) + 0.5 * (
                jump(acc[kk], acc[kk + 1]) if kk + 1 < acc.size else 0.0)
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
