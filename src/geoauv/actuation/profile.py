"""The time-scaling problem shared by the time-optimal solvers: results and profiles.

A velocity profile ṡ(s) of a path s ∈ [0, S] (:mod:`geoauv.actuation.path_dynamics`)
at nodes s_0 < … < s_m becomes a time scaling s(t) (:class:`NodeScaling`) by
:func:`assemble_profile`; :class:`TimeOptimalResult` is the outcome of both solvers —
the phase-plane method (:mod:`geoauv.actuation.timeopt`) and the dynamic-programming
reference (:mod:`geoauv.actuation.timeopt_reference`).  The checks written once here:
whether the working thrusters can follow the path at all (:func:`span_failure`), and
how far the profile's wrench A s̈ + r leaves the zonotope Z between the nodes
(:func:`sampled_violation`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .allocation import allocate
from .path_dynamics import PathDynamics
from .zonotope import Zonotope

__all__ = [
    "ACCELERATE",
    "BRAKE",
    "LIMIT",
    "SAMPLES_PER_INTERVAL",
    "NodeScaling",
    "ProfileInfeasible",
    "TimeOptimalResult",
    "assemble_profile",
    "check_problem",
    "infeasible_result",
    "linear_acceleration",
    "potential_shift",
    "sampled_violation",
    "span_failure",
    "static_part",
    "wrench_excess",
]

Array = NDArray[np.float64]

#: arc kinds: maximum acceleration, maximum deceleration, on the maximum-velocity curve
ACCELERATE = "accelerate"
BRAKE = "brake"
LIMIT = "limit"

#: wrench samples per node interval in the admissibility check of the profiles
SAMPLES_PER_INTERVAL = 8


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
        """T, s (the last node time)."""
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
        """Path position s(t), vectorised.

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        t, k, tau, v, a, j = self._locate(t)
        out = self.s_nodes[k] + tau * (v + tau * (0.5 * a + tau * j / 6.0))
        out = np.minimum(out, self.s_nodes[k + 1])
        out = np.where(t >= self.duration, self.s_nodes[-1], out)
        return np.asarray(np.where(t <= 0.0, self.s_nodes[0], out), dtype=np.float64)

    def ds(self, t: Any) -> Array:
        """ṡ(t), vectorised (≥ 0).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        t, k, tau, v, a, j = self._locate(t)
        out = np.maximum(v + tau * (a + 0.5 * j * tau), 0.0)
        return np.asarray(np.where((t <= 0.0) | (t >= self.duration), 0.0, out),
                          dtype=np.float64)

    def dds(self, t: Any) -> Array:
        """s̈(t), vectorised (piecewise linear).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        t, k, tau, v, a, j = self._locate(t)
        return np.asarray(np.where((t < 0.0) | (t > self.duration), 0.0, a + j * tau),
                          dtype=np.float64)


@dataclass(frozen=True)
class TimeOptimalResult:
    """Outcome of :func:`time_optimal` or :func:`brute_force_time_optimal`.

    duration : T (s), inf when infeasible.
    status : "optimal" or "infeasible" (the solvers' own pair, docs/conventions.md);
        ``ok`` (older name ``success``) is ``status == "optimal"``; message says why.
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
    def ok(self) -> bool:
        """Whether ``status`` is "optimal" (a scaling was found)."""
        return self.status == "optimal"

    @property
    def success(self) -> bool:
        """Older name of :attr:`ok`."""
        return self.ok

    def _need(self) -> tuple[NodeScaling, PathDynamics, Zonotope]:
        if self.scaling is None or self.path is None or self.zonotope is None:
            raise InputError(f"result: expected a feasible result, found status "
                             f"{self.status!r} ({self.message})")
        return self.scaling, self.path, self.zonotope

    def wrench_at(self, t: Any) -> Array:
        """The wrench A s̈ + r along the optimal scaling.

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…, 6) array
            N, N·m.
        """
        sc, path, zon = self._need()
        s, v, a = sc.s(t), sc.ds(t), sc.dds(t)
        aa, r = path.affine(s, v)
        if self.drop_potential:
            _, r0 = path.affine(s, np.zeros_like(v))
            r = r - zon.dropped_part(r0)
        return np.asarray(aa * a[..., None] + r, dtype=np.float64)

    def thrusts_at(self, t: Any) -> Array:
        """Forces (…, n) of all thrusters (failed ones 0) realising :meth:`wrench_at`:
        the allocation ``geoauv run`` flies (:func:`geoauv.actuation.allocate`,
        method "auto", within the limits).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…, n) array
            N.
        """
        _, _, zon = self._need()
        w = self.wrench_at(t)
        forces = allocate(zon, w.reshape(-1, 6)).forces
        return np.asarray(forces.reshape(w.shape[:-1] + (forces.shape[1],)), dtype=np.float64)


class ProfileInfeasible(Exception):
    """Raised inside the solvers when no admissible profile exists (the message says
    why); the public solvers turn it into a result with status "infeasible"."""


def linear_acceleration(ds: Array, x: Array, a0: Array) -> tuple[Array, Array, Array]:
    """Per interval, (Δt, s̈ at the start, jerk) of the motion with s̈ linear in time
    that starts with s̈ = a0, covers Δs and changes the speed from x_k to x_{k+1}.

    With j Δt² = 2(Δẋ − a0 Δt) the distance condition is the quadratic
    (a0/6) Δt² + (x_k + Δẋ/3) Δt − Δs = 0; where it has no positive root that keeps
    the speed ≥ 0 (or a0 is not finite) the interval keeps constant s̈ (j = 0).

    Parameters
    ----------
    ds : (m,) interval lengths Δs.
    x : (m + 1,) speeds ṡ at the nodes.
    a0 : (m,) s̈ at the start of each interval (nan: none).

    Returns
    -------
    dt : (m,) s, interval durations.
    acceleration : (m,) s̈ at each interval's start.
    jerk : (m,) d s̈/dt on each interval (0 where s̈ stays constant).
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


def assemble_profile(s: Array, z: Array, labels: list[str], start_acc: Array | None = None
                     ) -> tuple[NodeScaling, list[tuple[float, str]],
                                list[tuple[float, float, str]], list[float]]:
    """The node scaling of a profile (s, z = ṡ²) and its arcs.

    With ``start_acc`` (the active bound of each interval at its start node, nan for
    none) s̈ is linear in time on each interval, from that bound to about the bound at
    its end (the trapezoidal rule of the Heun steps); otherwise constant.

    Parameters
    ----------
    s : (m + 1,) profile nodes.
    z : (m + 1,) ṡ² at the nodes.
    labels : m arc kinds (:data:`ACCELERATE`, :data:`BRAKE`, :data:`LIMIT`).
    start_acc : optional (m,) s̈ at each interval's start.

    Returns
    -------
    scaling : NodeScaling
    switches : [(s, "kind→kind")] where the arc kind changes.
    arcs : [(s_start, s_end, kind)].
    times : switch times, s.

    Raises
    ------
    ProfileInfeasible
        When ṡ = 0 on a whole interval.
    """
    x = np.sqrt(np.maximum(z, 0.0))
    ds = np.diff(s)
    denom = x[:-1] + x[1:]
    if np.any(denom <= 0.0):
        raise ProfileInfeasible("the profile stops inside the path (ṡ = 0 on a whole interval)")
    if start_acc is None:
        dt = 2.0 * ds / denom
        acc = (z[1:] - z[:-1]) / (2.0 * ds)
        jerk = None
    else:
        dt, acc, jerk = linear_acceleration(ds, x, start_acc)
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


def static_part(path: PathDynamics, zon: Zonotope, s_nodes: Array
                ) -> tuple[Array, float, float]:
    """The parts of the path's wrench the working thrusters cannot give.

    Parameters
    ----------
    path : the path's dynamics.
    zon : the working thrusters.
    s_nodes : (m,) path positions.

    Returns
    -------
    perp : (m, 6) out-of-span part of the static wrench r(s, 0), N and N·m.
    unattainable : its largest norm.
    relative : the largest relative out-of-span part |P⊥A| / |A| of the inertial term.
    """
    a, r0 = path.affine(s_nodes, np.zeros_like(s_nodes))
    perp = zon.out_of_span(r0)
    na = np.linalg.norm(a, axis=-1)
    if np.any(na <= 0.0) or not np.all(np.isfinite(na)):
        raise InputError("path: expected A(s) ≠ 0 (accelerating along the path needs a "
                         "wrench), found A = 0 at some s")
    rel = float(np.max(np.linalg.norm(zon.out_of_span(a), axis=-1) / na))
    return perp, float(np.max(np.linalg.norm(perp, axis=-1))), rel


def span_failure(zon: Zonotope, perp: Array, unattainable: float, rel_a: float,
                 tol_abs: float, drop: bool, s_nodes: Array) -> str:
    """Why the working thrusters cannot follow the path at all.

    Parameters
    ----------
    zon : the working thrusters.
    perp, unattainable, rel_a : the outputs of :func:`static_part`.
    tol_abs : N (N·m), the tolerance on the out-of-span parts.
    drop : whether the out-of-span potential wrench is ignored.
    s_nodes : (m,) the path positions of ``perp``.

    Returns
    -------
    str
        The reason, or "" when they may follow it.
    """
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


def check_problem(path: PathDynamics, zon: Zonotope) -> float:
    """Check the solvers' inputs at their boundary.

    Parameters
    ----------
    path : a path with a positive ``length``.
    zon : a :class:`Zonotope`.

    Returns
    -------
    float
        The path length S.

    Raises
    ------
    InputError
        Naming the field that is wrong.
    """
    if not isinstance(zon, Zonotope):
        raise InputError(f"zonotope: expected a Zonotope, found {type(zon).__name__}")
    length = float(getattr(path, "length", float("nan")))
    if not (math.isfinite(length) and length > 0.0):
        raise InputError(f"path.length: expected a positive number, found {length}")
    return length


def infeasible_result(message: str, method: str, unattainable: float, path: PathDynamics,
                      zon: Zonotope) -> TimeOptimalResult:
    """The result with status "infeasible".

    Parameters
    ----------
    message : why.
    method : the solver.
    unattainable : N (N·m), the largest out-of-span static wrench.
    path, zon : the problem.

    Returns
    -------
    TimeOptimalResult
    """
    empty = np.zeros(0)
    return TimeOptimalResult(math.inf, "infeasible", message, empty, empty, empty, [], [],
                             [], None, method, unattainable, 0.0, None, 0.0, path, zon)


def sampled_violation(path: PathDynamics, zon: Zonotope, scaling: NodeScaling,
                      shift_of: Callable[[Array], Array],
                      per_interval: int = SAMPLES_PER_INTERVAL) -> Array:
    """Per node interval, the largest facet violation max_j(n_jᵀw − o_j) of the
    scaling's wrench over Z (negative: the distance inside), at both ends of the
    interval and at ``per_interval − 1`` times evenly spaced inside it.

    Parameters
    ----------
    path : the path's dynamics.
    zon : the working thrusters.
    scaling : the node scaling.
    shift_of : s ↦ (…, 6) wrench removed from r (see :func:`potential_shift`).
    per_interval : samples per node interval.

    Returns
    -------
    (m,) array
        N (N·m), one value per node interval.
    """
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


def wrench_excess(path: PathDynamics, zon: Zonotope, s: Array, z: Array,
                  shift_of: Callable[[Array], Array]) -> float:
    """Largest excess of the profile's wrench over Z, sampled densely in every node
    interval.

    Parameters
    ----------
    path, zon : the problem.
    s, z : (m + 1,) the profile's nodes and ṡ² there (constant s̈ between them).
    shift_of : as in :func:`sampled_violation`.

    Returns
    -------
    float
        N (N·m), 0 when the wrench stays inside Z.
    """
    scaling = assemble_profile(s, z, ["x"] * (s.size - 1))[0]
    return max(0.0, float(np.max(sampled_violation(path, zon, scaling, shift_of))))


def potential_shift(path: PathDynamics, zon: Zonotope, drop: bool) -> Callable[[Array], Array]:
    """The wrench removed from r(s, ṡ): the out-of-span part of the static wrench when
    it is dropped, else zero.

    Parameters
    ----------
    path, zon : the problem.
    drop : whether the out-of-span potential wrench is ignored.

    Returns
    -------
    callable
        s (…,) ↦ (…, 6) N, N·m.
    """
    def shift(s: Array) -> Array:
        if not drop:
            return np.zeros(np.shape(s) + (6,))
        _, r0 = path.affine(s, np.zeros_like(s))
        return zon.dropped_part(r0)
    return shift
