"""Thrust allocation: thruster forces u (n,) that produce a body wrench w = B u.

The thruster matrix B (6, n) and the wrench ordering (force, moment about O_B) follow
docs/conventions.md.  Failed thrusters (not in ``working``) get zero force.

Allocation of one sample, in order:

1. **Minimum-norm** ``u = B_w⁺ w`` on the working columns (pseudo-inverse).  When it
   lies within every thruster's [min, max] it is the answer: it reproduces the wrench,
   or — a wrench outside the span, no weights — it is already step 3's answer (the
   unconstrained least-squares fit is attainable, and B_w⁺ w is its least-norm force).
2. Otherwise, when the wrench lies in the span of the working columns, the
   **minimum-norm solution within the bounds**: minimise ‖u‖² subject to B u = w and
   lo ≤ u ≤ hi.  With u = u_p + N z (u_p the pseudo-inverse solution, N an orthonormal
   null-space basis of B) this is the least-distance problem min ‖z‖ s.t.
   lo ≤ u_p + N z ≤ hi, solved exactly through its dual non-negative least squares
   (Lawson & Hanson, *Solving Least Squares Problems*, 1974, ch. 23) with
   ``scipy.optimize.nnls``.  Its infeasibility certifies that the wrench is not
   attainable.
3. Otherwise **bounded least squares** ``scipy.optimize.lsq_linear(method="bvls")``:
   the attainable wrench w_a closest to w (Euclidean norm of the (N, N·m) residual,
   optionally weighted), then the minimum-norm forces within the bounds that produce
   w_a (step 2 applied to w_a).  So the forces are always the smallest ones among
   those producing the best attainable wrench.

Every result of steps 2–3 is verified (bounds and equality); if the verification fails
the QP is re-solved with ``scipy.optimize.minimize(method="SLSQP")`` and, failing that,
the bounded least-squares forces are returned as they are.

The attainable wrench set is the zonotope B·[lo, hi]; :func:`max_wrench_along`
measures it along a direction with a linear program (``scipy.optimize.linprog``) and
:func:`is_attainable` tests membership.

Methods
-------
:func:`allocate` is the one allocator of the package (``geoauv run``, the time-optimal
and few-switch schedules, the tracking controller and the minimum-effort scaling all go
through it).  Its methods are the entries of :data:`ALLOCATION_METHODS`; each is one function

    method(solver, wrenches (n_t, 6), minimum_norm (n_t, n_w), tol) -> forces (n_t, n_w)

that receives the working columns (``solver.b`` (6, n_w), their bounds ``solver.lo``,
``solver.hi``, the pseudo-inverse ``solver.pinv`` and the bounded solvers above), the
requested wrenches and their minimum-norm forces, and returns the forces of the working
thrusters.  A new method is one such function and one entry in :data:`ALLOCATION_METHODS`.
:func:`allocation_matrix` returns the linear map of method "pinv" itself, for callers
that apply it many times (feedback control, quadrature).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog, lsq_linear, minimize, nnls

from .._validate import as_array, as_float, fail
from ..errors import InfeasibleError
from ..io import finite_json
from ..vehicle.model import Vehicle
from .zonotope import Zonotope

__all__ = [
    "ATTAINABLE_TOL",
    "Allocation",
    "ALLOCATION_METHODS",
    "Saturation",
    "allocate",
    "allocation_matrix",
    "is_attainable",
    "max_wrench_along",
    "minimum_norm_saturates",
]

Array = NDArray[np.float64]

#: Default relative tolerance of "attainable": ‖w − B u‖ ≤ tol · max(1, ‖w‖)
#: (Euclidean norm of the wrench residual in N and N·m).
ATTAINABLE_TOL = 1e-9

#: Relative tolerance (to the force scale) for "a force is at / beyond its bound".
_BOUND_TOL = 1e-12

#: Relative singular-value threshold for the rank of the working columns.
_RANK_TOL = 1e-10


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Saturation:
    """One contiguous interval in which a thruster's unconstrained request exceeds a limit.

    Consecutive samples in which the minimum-norm (pseudo-inverse) force of one
    thruster lies beyond the same bound are reported as one event rather than one row
    per sample.

    time : s, the sample with the largest excess (the peak).
    start, end : s, first and last sample of the interval (equal for one sample).
    thruster : 0-based index; name : its name.
    side : "max" or "min", the bound that is exceeded.
    requested : N, the unconstrained minimum-norm force at the peak.
    limit : N, the bound.
    excess : N, |requested − limit| at the peak (> 0).
    samples : number of samples in the interval.
    """

    time: float
    start: float
    end: float
    thruster: int
    name: str
    side: str
    requested: float
    limit: float
    excess: float
    samples: int

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict; ``number`` is the 1-based thruster number used in files.

        Returns
        -------
        dict
        """
        return {
            "number": self.thruster + 1,
            "name": self.name,
            "side": self.side,
            "start": self.start,
            "end": self.end,
            "time": self.time,
            "requested": self.requested,
            "limit": self.limit,
            "excess": self.excess,
            "samples": self.samples,
        }


@dataclass(frozen=True)
class Allocation:
    """Thruster forces for a wrench or a time series of wrenches.

    Shapes use n_t samples (1 for a single wrench) and n thrusters (all of them; failed
    ones carry zeros).

    t : (n_t,) s, sample times (the ``times`` given, else 0, 1, 2, …).
    wrench : (n_t, 6) requested body wrenches (N, N·m).
    forces : (n_t, n) N, the allocated forces, within [lower, upper] (method "auto").
    unconstrained : (n_t, n) N, the minimum-norm forces ignoring the bounds.
    achieved : (n_t, 6) B · forces.
    residual : (n_t, 6) wrench − achieved.
    attainable : (n_t,) bool, ‖residual‖ ≤ tolerance · max(1, ‖wrench‖).
    saturated : (n_t, n) bool, the unconstrained force of that thruster violates a bound.
    saturations : contiguous saturation intervals (:class:`Saturation`), by thruster
        then time.
    working : 0-based indices of the usable thrusters.  names : all thruster names.
    lower, upper : (n,) N, the bounds used.
    tolerance : relative tolerance of ``attainable``.  method : the method used.
    """

    t: Array
    wrench: Array
    forces: Array
    unconstrained: Array
    achieved: Array
    residual: Array
    attainable: NDArray[np.bool_]
    saturated: NDArray[np.bool_]
    saturations: tuple[Saturation, ...]
    working: tuple[int, ...]
    names: tuple[str, ...]
    lower: Array
    upper: Array
    tolerance: float
    method: str

    @property
    def max_residual(self) -> float:
        """Largest Euclidean norm of the wrench residual over the samples (N, N·m)."""
        if self.residual.shape[0] == 0:
            return 0.0
        return float(np.max(np.linalg.norm(self.residual, axis=1)))

    @property
    def status(self) -> str:
        """"unattainable" if some sample cannot be produced, else "saturated" if the
        minimum-norm forces violate a bound somewhere (the bounded solution still
        reproduces the wrench), else "ok"."""
        if not bool(np.all(self.attainable)):
            return "unattainable"
        if self.saturations:
            return "saturated"
        return "ok"

    @property
    def sample_status(self) -> NDArray[np.str_]:
        """(n_t,) per-sample status with the meanings of :attr:`status`."""
        out = np.where(self.saturated.any(axis=1), "saturated", "ok")
        return np.where(self.attainable, out, "unattainable")

    def to_json(self, arrays: bool = True) -> dict[str, Any]:
        """JSON-ready dict.  Thrusters are named and numbered from 1 (file convention).

        Parameters
        ----------
        arrays : include the per-sample arrays (t, forces, achieved, residual,
            attainable); otherwise only the summary and the saturation events.

        Returns
        -------
        dict
        """
        out: dict[str, Any] = {
            "status": self.status,
            "method": self.method,
            "samples": int(self.t.size),
            "tolerance": self.tolerance,
            "max_residual": self.max_residual,
            "unattainable_samples": int(np.sum(~self.attainable)),
            "thrusters": [
                {"number": k + 1, "name": n, "min": float(lo), "max": float(hi),
                 "working": k in self.working}
                for k, (n, lo, hi) in enumerate(zip(self.names, self.lower, self.upper,
                                                    strict=True))
            ],
            "saturations": [s.to_json() for s in self.saturations],
        }
        if arrays:
            out.update({
                "t": self.t.tolist(),
                "wrench": self.wrench.tolist(),
                "forces": self.forces.tolist(),
                "achieved": self.achieved.tolist(),
                "residual": self.residual.tolist(),
                "attainable": [bool(a) for a in self.attainable],
            })
        return finite_json(out)


# ---------------------------------------------------------------------------
# set-up shared by every entry point
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Setup:
    matrix: Array          # (6, n)
    lower: Array           # (n,)
    upper: Array           # (n,)
    names: tuple[str, ...]
    working: tuple[int, ...]


def _setup(vehicle_or_matrix: Any, working: Any, limits: Any) -> _Setup:
    if isinstance(vehicle_or_matrix, Zonotope):
        return _zonotope_setup(vehicle_or_matrix, working, limits)
    if isinstance(vehicle_or_matrix, Vehicle):
        b = np.asarray(vehicle_or_matrix.thruster_matrix, dtype=float)
        names = tuple(t.name for t in vehicle_or_matrix.thrusters)
        lo, hi = vehicle_or_matrix.thrust_limits
    else:
        b = as_array(vehicle_or_matrix, "thruster_matrix", (6, None))
        names = tuple(f"T{k + 1}" for k in range(b.shape[1]))
        lo = np.full(b.shape[1], -np.inf)
        hi = np.full(b.shape[1], np.inf)
    n = b.shape[1]
    if limits is not None:
        if not isinstance(limits, Sequence | tuple) or len(limits) != 2:
            fail("limits", "a pair (min (n,), max (n,)) in N", limits)
        lo = np.broadcast_to(as_array(limits[0], "limits.min", finite=False), (n,)).astype(float)
        hi = np.broadcast_to(as_array(limits[1], "limits.max", finite=False), (n,)).astype(float)
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            fail("limits", "numbers (±inf allowed)", "NaN")
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    if np.any(lo > hi):
        k = int(np.flatnonzero(lo > hi)[0])
        fail("limits", "min <= max for every thruster", f"{names[k]}: min {lo[k]:g} N > "
             f"max {hi[k]:g} N")
    return _Setup(b, lo, hi, names, _working(working, n))


def _zonotope_setup(zon: Zonotope, working: Any, limits: Any) -> _Setup:
    """The zonotope's working thrusters inside all ``n_total`` of the vehicle (the
    others fixed at zero force), so that the forces come out for every thruster."""
    if working is not None or limits is not None:
        fail("working, limits", "neither with a Zonotope (it holds its thrusters and "
             "limits)", f"working={working!r}, limits={limits!r}")
    k = zon.generators.shape[1]
    idx = np.arange(k) if zon.thrusters is None else np.asarray(zon.thrusters)
    n = int(zon.n_total or k)
    b = np.zeros((6, n))
    lo = np.zeros(n)
    hi = np.zeros(n)
    b[:, idx] = zon.generators
    lo[idx] = zon.lo
    hi[idx] = zon.hi
    names = tuple(f"T{j + 1}" for j in range(n))
    return _Setup(b, lo, hi, names, tuple(int(j) for j in idx))


def _working(working: Any, n: int) -> tuple[int, ...]:
    if working is None:
        return tuple(range(n))
    if hasattr(working, "thrusters") and not isinstance(working, Sequence | np.ndarray):
        working = working.thrusters  # an InputSet built from thrusters
        if working is None:
            fail("working", "an InputSet built from thrusters", "a coordinate input set")
    try:
        items = list(working)
    except TypeError:
        fail("working", "0-based thruster indices", working)
        raise AssertionError from None
    out = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, int | np.integer):
            fail("working", f"0-based thruster indices in 0..{n - 1}", item)
        if not 0 <= int(item) < n:
            fail("working", f"0-based thruster indices in 0..{n - 1}", int(item))
        out.append(int(item))
    if len(set(out)) != len(out):
        fail("working", "distinct thruster indices", items)
    return tuple(sorted(out))


# ---------------------------------------------------------------------------
# the per-working-set solver
# ---------------------------------------------------------------------------
class _Solver:
    """Pseudo-inverse, null space and box of the working columns."""

    def __init__(self, b: Array, lo: Array, hi: Array, weights: Array | None) -> None:
        self.b, self.lo, self.hi = b, lo, hi
        self.n = b.shape[1]
        self.weights = weights
        if self.n == 0:
            self.pinv = np.zeros((0, 6))
            self.null = np.zeros((0, 0))
            self.rank = 0
        else:
            u, s, vt = np.linalg.svd(b, full_matrices=True)
            rank = int(np.sum(s > _RANK_TOL * max(float(s[0]), 1e-300)))
            self.rank = rank
            self.pinv = (vt[:rank].T / s[:rank]) @ u[:, :rank].T
            self.null = vt[rank:].T.copy()
        finite = np.concatenate([np.abs(lo[np.isfinite(lo)]), np.abs(hi[np.isfinite(hi)])])
        self.force_scale = max(1.0, float(finite.max()) if finite.size else 1.0)
        # rows of the least-distance problem G z >= h (finite bounds only)
        self._g_lo = np.isfinite(lo)
        self._g_hi = np.isfinite(hi)
        self._g = np.vstack([self.null[self._g_lo], -self.null[self._g_hi]])
        self.free = lo < hi

    # -- minimum norm within the bounds (least-distance programming) ---------------
    def min_norm_in_box(self, w: Array, relax: float) -> Array | None:
        """Smallest u with B u = w and lo − ε ≤ u ≤ hi + ε (clipped into the box), or
        None when there is none.  ``w`` must be in the span of B."""
        up = self.pinv @ w
        scale = max(self.force_scale, float(np.max(np.abs(up))) if up.size else 1.0)
        eps = relax * scale
        k = self.null.shape[1]
        h = np.concatenate([(self.lo - up)[self._g_lo] - eps, (up - self.hi)[self._g_hi] - eps])
        h = h / scale
        if k == 0:
            if np.all(h <= 0.0):
                return np.clip(up, self.lo, self.hi)
            return None
        if h.size == 0 or np.all(h <= 0.0):
            return np.clip(up, self.lo, self.hi)  # z = 0 is feasible and optimal
        z = _least_distance(self._g, h)
        if z is None:
            return None
        return self._polish(np.clip(up + self.null @ (z * scale), self.lo, self.hi), w)

    def _polish(self, u: Array, w: Array) -> Array:
        """Remove the rounding-level residual left by the relaxation and the clipping,
        moving only forces strictly inside their bounds (one least-squares step)."""
        r = w - self.b @ u
        inside = (u > self.lo) & (u < self.hi)
        if not inside.any() or not np.any(r):
            return u
        step = np.linalg.lstsq(self.b[:, inside], r, rcond=None)[0]
        v = u.copy()
        v[inside] += step
        v = np.clip(v, self.lo, self.hi)
        return v if np.linalg.norm(w - self.b @ v) < np.linalg.norm(r) else u

    # -- bounded least squares ----------------------------------------------------
    def bounded_lsq(self, w: Array) -> Array:
        """u in the box minimising ‖W (B u − w)‖ (bvls), fixed thrusters (min = max)
        held at their value."""
        u = np.where(self.free, 0.0, self.lo)
        f = np.flatnonzero(self.free)
        if f.size == 0:
            return u
        target = w - self.b[:, ~self.free] @ self.lo[~self.free]
        a = self.b[:, f]
        if self.weights is not None:
            a = a * self.weights[:, None]
            target = target * self.weights
        res = lsq_linear(a, target, bounds=(self.lo[f], self.hi[f]), method="bvls",
                         tol=1e-14)
        u[f] = np.clip(res.x, self.lo[f], self.hi[f])
        return u

    # -- SLSQP fallback -----------------------------------------------------------
    def slsqp(self, w: Array, start: Array) -> Array:
        bounds = [(None if not np.isfinite(a) else a, None if not np.isfinite(b) else b)
                  for a, b in zip(self.lo, self.hi, strict=True)]
        res = minimize(
            lambda u: 0.5 * float(u @ u), start, jac=lambda u: u, method="SLSQP",
            bounds=bounds,
            constraints=[{"type": "eq", "fun": lambda u: self.b @ u - w,
                          "jac": lambda u: self.b}],
            options={"ftol": 1e-16, "maxiter": 500},
        )
        return np.clip(np.asarray(res.x, dtype=float), self.lo, self.hi)

    def reproduces(self, u: Array, w: Array, tol: float) -> bool:
        return bool(np.linalg.norm(self.b @ u - w) <= tol * max(1.0, float(np.linalg.norm(w))))

    # -- one sample of method "auto" ------------------------------------------------
    def solve(self, w: Array, tol: float) -> Array:
        in_span = self.reproduces(self.pinv @ w, w, tol)
        if in_span:
            for relax in (_BOUND_TOL, 1e3 * _BOUND_TOL):
                u = self.min_norm_in_box(w, relax)
                if u is not None and self.reproduces(u, w, tol):
                    return u
        u_ls = self.bounded_lsq(w)
        target = self.b @ u_ls
        if self.reproduces(u_ls, w, tol):
            target = w
        for relax in (_BOUND_TOL, 1e3 * _BOUND_TOL):
            u = self.min_norm_in_box(target, relax)
            if u is not None and self.reproduces(u, target, tol):
                return u
        u = self.slsqp(target, u_ls)
        if self.reproduces(u, target, tol) and float(u @ u) <= float(u_ls @ u_ls):
            return u
        return u_ls


def _least_distance(g: Array, h: Array) -> Array | None:
    """min ‖z‖ subject to g z ≥ h, or None if infeasible (Lawson & Hanson's LDP via NNLS).

    With E = [gᵀ; hᵀ] and f = (0, …, 0, 1), the NNLS residual r = E y − f gives
    z = −r[:k] / r[k]; a zero residual means the constraints are inconsistent.
    """
    k = g.shape[1]
    e = np.vstack([g.T, h[None, :]])
    f = np.zeros(k + 1)
    f[-1] = 1.0
    try:
        y, _ = nnls(e, f, maxiter=50 * e.shape[1])
    except RuntimeError:  # iteration limit
        return None
    r = e @ y - f
    if not -r[-1] > 1e-10:
        return None
    return np.asarray(-r[:k] / r[-1], dtype=float)


# ---------------------------------------------------------------------------
# the methods (contract in the module docstring)
# ---------------------------------------------------------------------------
AllocationMethod = Callable[["_Solver", Array, Array, float], Array]


def _method_auto(solver: _Solver, wrenches: Array, minimum_norm: Array, tol: float) -> Array:
    """The minimum-norm forces where they are within the bounds and reproduce the
    wrench; elsewhere the bounded solutions (module docstring, steps 2 and 3)."""
    eps = _BOUND_TOL * solver.force_scale
    outside = ((minimum_norm > solver.hi + eps) | (minimum_norm < solver.lo - eps)).any(axis=1)
    forces = np.clip(minimum_norm, solver.lo, solver.hi)
    res0 = wrenches - forces @ solver.b.T if solver.n else wrenches.copy()
    scale = np.maximum(1.0, np.linalg.norm(wrenches, axis=1))
    ok = np.linalg.norm(res0, axis=1) <= tol * scale
    # outside the span but within the bounds, B_w⁺ w is already the least-norm force of
    # the best (unweighted) fit: only a weighted fit or a bound needs the solver
    redo = outside if solver.weights is None else (~ok | outside)
    for i in np.flatnonzero(redo):
        forces[i] = solver.solve(wrenches[i], tol)
    return forces


def _method_pinv(solver: _Solver, wrenches: Array, minimum_norm: Array, tol: float) -> Array:
    """The minimum-norm forces B_w⁺ w, ignoring the bounds."""
    return minimum_norm


def _method_clip(solver: _Solver, wrenches: Array, minimum_norm: Array, tol: float) -> Array:
    """The minimum-norm forces clipped to the bounds (what a naive controller does)."""
    return np.clip(minimum_norm, solver.lo, solver.hi)


#: The allocation methods of :func:`allocate`, by name (contract: module docstring).
ALLOCATION_METHODS: dict[str, AllocationMethod] = {
    "auto": _method_auto,
    "pinv": _method_pinv,
    "clip": _method_clip,
}


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------
def allocate(
    vehicle_or_matrix: Vehicle | Any,
    wrench: Any,
    *,
    working: Any = None,
    limits: tuple[Any, Any] | None = None,
    method: str = "auto",
    times: Any = None,
    tol: float = ATTAINABLE_TOL,
    weights: Any = None,
) -> Allocation:
    """Thruster forces producing a body wrench (or a time series of wrenches).

    Parameters
    ----------
    vehicle_or_matrix : Vehicle, a thruster matrix B (6, n) (column k = (d_k,
        p_k × d_k), docs/conventions.md), or a
        :class:`~geoauv.actuation.zonotope.Zonotope` (its working thrusters and
        limits; the forces come out for all ``n_total`` thrusters).  A bare matrix has
        no limits unless ``limits`` is given.
    wrench : (6,) or (n_t, 6) body wrench(es): force (N), moment about O_B (N·m).
    working : 0-based indices of the usable thrusters (an InputSet built from
        thrusters is accepted too); the others get zero force.  Default: all.
    limits : (min (n,), max (n,)) N; default the vehicle's thrust limits.  ±inf allowed.
    method : a key of :data:`ALLOCATION_METHODS`: "auto" (minimum norm, then the bounded
        solutions described in the module docstring), "pinv" (minimum norm ignoring
        the bounds: forces may exceed them), or "clip" (minimum norm clipped to the
        bounds, as a naive controller would).
    times : (n_t,) s, strictly increasing, used for reporting saturation intervals;
        default the sample indices 0, 1, ….
    tol : relative tolerance of ``attainable`` (default 1e-9).
    weights : optional (6,) positive weights of the residual components in the
        bounded least-squares step (e.g. to trade N against N·m); default 1.

    Returns
    -------
    Allocation
        ``forces`` (n_t, n) N, ``achieved``/``residual`` (n_t, 6), ``attainable``
        (n_t,), ``saturations`` (contiguous intervals), ``status``, ``to_json()``.

    Notes
    -----
    The minimum-norm forces are computed for all samples at once; only samples whose
    minimum-norm forces violate a bound or do not reproduce the wrench go through the
    bounded solvers (a few hundred µs each).
    """
    setup = _setup(vehicle_or_matrix, working, limits)
    if method not in ALLOCATION_METHODS:
        fail("method", "one of " + ", ".join(repr(m) for m in ALLOCATION_METHODS), method)
    tol = as_float(tol, "tol", minimum=0.0, strict_minimum=True)
    w_all = _wrench_rows(wrench)
    n_t = w_all.shape[0]
    t = _times(times, n_t)
    wts = None
    if weights is not None:
        wts = as_array(weights, "weights", (6,))
        if np.any(wts <= 0):
            fail("weights", "positive numbers", wts)

    b, lo, hi = setup.matrix, setup.lower, setup.upper
    n = b.shape[1]
    idx = np.array(setup.working, dtype=int)
    solver, u0_w, beyond, eps = _minimum_norm(setup, w_all, wts)
    unconstrained = np.zeros((n_t, n))
    unconstrained[:, idx] = u0_w
    saturated = np.zeros((n_t, n), dtype=bool)
    saturated[:, idx] = beyond

    forces = np.zeros((n_t, n))
    forces[:, idx] = ALLOCATION_METHODS[method](solver, w_all, u0_w, tol)

    achieved = forces @ b.T
    residual = w_all - achieved
    attainable = np.linalg.norm(residual, axis=1) <= tol * np.maximum(
        1.0, np.linalg.norm(w_all, axis=1))
    events = _saturation_events(t, unconstrained, lo, hi, saturated, setup.names, eps)
    return Allocation(
        t=t, wrench=w_all.copy(), forces=forces, unconstrained=unconstrained,
        achieved=achieved, residual=residual, attainable=attainable, saturated=saturated,
        saturations=events, working=setup.working, names=setup.names, lower=lo, upper=hi,
        tolerance=tol, method=method,
    )


def _wrench_rows(wrench: Any) -> Array:
    """The checked wrench argument of :func:`allocate` as rows (n_t, 6)."""
    w_in = as_array(wrench, "wrench")
    if w_in.ndim == 1 and w_in.shape == (6,):
        return w_in[None, :]
    if w_in.ndim == 2 and w_in.shape[1] == 6:
        return w_in
    fail("wrench", "an array of shape (6,) or (n_t, 6)", f"shape {w_in.shape}")
    raise AssertionError  # unreachable


def _minimum_norm(setup: _Setup, w_all: Array, weights: Array | None
                  ) -> tuple[_Solver, Array, NDArray[np.bool_], float]:
    """The working thrusters' solver, the minimum-norm forces B_w⁺ w of every sample
    (n_t, n_w), where they exceed a bound beyond the bound tolerance, and that tolerance
    (N): what :func:`allocate` reports as saturations."""
    idx = np.array(setup.working, dtype=int)
    lo, hi = setup.lower[idx], setup.upper[idx]
    solver = _Solver(setup.matrix[:, idx], lo, hi, weights)
    u0_w = w_all @ solver.pinv.T
    eps = _BOUND_TOL * solver.force_scale
    return solver, u0_w, (u0_w > hi + eps) | (u0_w < lo - eps), eps


def minimum_norm_saturates(
    vehicle_or_matrix: Vehicle | Any,
    wrench: Any,
    *,
    working: Any = None,
    limits: tuple[Any, Any] | None = None,
) -> bool:
    """Whether the minimum-norm forces B_w⁺ w of any of the wrenches exceed a thrust
    limit: exactly when :func:`allocate` (any method) reports a saturation, at the cost
    of one matrix product (none of the bounded solves).

    Parameters
    ----------
    vehicle_or_matrix, working, limits : as in :func:`allocate`.
    wrench : (6,) or (n_t, 6) body wrench(es), N and N·m.

    Returns
    -------
    bool
        ``bool(allocate(vehicle_or_matrix, wrench, working=working, limits=limits)
        .saturations)``.
    """
    setup = _setup(vehicle_or_matrix, working, limits)
    return bool(_minimum_norm(setup, _wrench_rows(wrench), None)[2].any())


def allocation_matrix(
    vehicle_or_matrix: Vehicle | Any,
    *,
    working: Any = None,
) -> Array:
    """The linear map w ↦ u of method "pinv": the pseudo-inverse of the working columns.

    ``allocate(v, w, working=..., method="pinv").forces[0] == allocation_matrix(v,
    working=...) @ w`` for every wrench w; for callers that apply the minimum-norm
    allocation many times (a feedback law, a quadrature).

    Parameters
    ----------
    vehicle_or_matrix, working : as in :func:`allocate`.

    Returns
    -------
    (n, 6) array
        N per N (N·m) of wrench; zero rows for the thrusters that do not work.
    """
    setup = _setup(vehicle_or_matrix, working, None)
    idx = np.array(setup.working, dtype=int)
    out = np.zeros((setup.matrix.shape[1], 6))
    out[idx] = _Solver(setup.matrix[:, idx], setup.lower[idx], setup.upper[idx], None).pinv
    return out


def _times(times: Any, n_t: int) -> Array:
    if times is None:
        return np.arange(n_t, dtype=float)
    t = as_array(np.atleast_1d(np.asarray(times, dtype=float)) if np.ndim(times) == 0
                 else times, "times", (n_t,))
    if np.any(np.diff(t) <= 0):
        fail("times", "strictly increasing times", t)
    return t


def _saturation_events(t: Array, unconstrained: Array, lo: Array, hi: Array,
                       saturated: NDArray[np.bool_], names: tuple[str, ...], eps: float
                       ) -> tuple[Saturation, ...]:
    events: list[Saturation] = []
    for k in np.flatnonzero(saturated.any(axis=0)):
        for side, mask, limit in (("max", unconstrained[:, k] > hi[k] + eps, hi[k]),
                                  ("min", unconstrained[:, k] < lo[k] - eps, lo[k])):
            if not mask.any():
                continue
            edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
            starts = np.flatnonzero(edges == 1)
            stops = np.flatnonzero(edges == -1)          # exclusive
            for a, z in zip(starts, stops, strict=True):
                excess = np.abs(unconstrained[a:z, k] - limit)
                j = a + int(np.argmax(excess))
                events.append(Saturation(
                    time=float(t[j]), start=float(t[a]), end=float(t[z - 1]),
                    thruster=int(k), name=names[k], side=side,
                    requested=float(unconstrained[j, k]), limit=float(limit),
                    excess=float(excess.max()), samples=int(z - a)))
    events.sort(key=lambda e: (e.thruster, e.start))
    return tuple(events)


def is_attainable(
    vehicle_or_matrix: Vehicle | Any,
    wrench: Any,
    *,
    working: Any = None,
    limits: tuple[Any, Any] | None = None,
    tol: float = ATTAINABLE_TOL,
) -> bool:
    """Whether a body wrench lies in the attainable set B_w·[lo, hi] (a zonotope).

    Parameters
    ----------
    vehicle_or_matrix, working, limits : as in :func:`allocate`.
    wrench : (6,) body wrench, N and N·m.
    tol : relative tolerance: attainable when the best bounded allocation leaves a
        residual ‖w − B u‖ ≤ tol · max(1, ‖w‖).

    Returns
    -------
    bool
    """
    w = as_array(wrench, "wrench", (6,))
    return bool(allocate(vehicle_or_matrix, w, working=working, limits=limits,
                         tol=tol).attainable[0])


def max_wrench_along(
    vehicle_or_matrix: Vehicle | Any,
    direction: Any,
    working: Any = None,
    limits: tuple[Any, Any] | None = None,
    *,
    offset: Any = None,
) -> tuple[float, Array]:
    """Largest t ≥ 0 such that t·direction + offset is attainable, and the forces for it.

    A linear program over (u, t): maximise t subject to B_w u = t d + w0 and
    lo ≤ u ≤ hi (``scipy.optimize.linprog``, HiGHS).  The returned forces are the
    minimum-norm forces within the bounds for the extreme wrench t d + w0.

    Parameters
    ----------
    vehicle_or_matrix, working, limits : as in :func:`allocate`.
    direction : (6,) body wrench direction d (N, N·m), not normalised: t is measured
        in multiples of ``direction`` (for a unit force direction, t is in N).
    offset : (6,) wrench w0 that must be produced in addition (e.g. compensation of the
        restoring wrench); default zero.

    Returns
    -------
    scale : float, t (inf when the thrusters are unbounded along d).
    forces : (n,) N, forces for t d + w0 (zeros for failed thrusters; NaN when t is
        infinite).

    Raises
    ------
    InfeasibleError
        When the offset alone is not attainable (no t ≥ 0 exists).
    """
    setup = _setup(vehicle_or_matrix, working, limits)
    d = as_array(direction, "direction", (6,))
    if not np.any(d != 0.0):
        fail("direction", "a nonzero wrench direction", d)
    w0 = np.zeros(6) if offset is None else as_array(offset, "offset", (6,))
    b, lo, hi = setup.matrix, setup.lower, setup.upper
    n = b.shape[1]
    idx = np.array(setup.working, dtype=int)
    bw = b[:, idx]
    nw = idx.size
    cost = np.zeros(nw + 1)
    cost[-1] = -1.0
    a_eq = np.hstack([bw, -d[:, None]])
    bounds = [(None if not np.isfinite(a) else float(a), None if not np.isfinite(c) else float(c))
              for a, c in zip(lo[idx], hi[idx], strict=True)] + [(0.0, None)]
    res = linprog(cost, A_eq=a_eq, b_eq=w0, bounds=bounds, method="highs")
    forces = np.zeros(n)
    if res.status == 3:  # unbounded
        forces[:] = np.nan
        return float("inf"), forces
    if res.status == 2:
        raise InfeasibleError(
            "offset: expected a wrench the working thrusters can produce, found one "
            f"outside the attainable set (offset {np.array2string(w0, precision=4)})")
    if res.status != 0:
        raise InfeasibleError(f"max_wrench_along: the linear program failed ({res.message})")
    x = np.asarray(res.x, dtype=float)
    scale = max(0.0, float(x[-1]))
    target = scale * d + w0
    solver = _Solver(bw, lo[idx], hi[idx], None)
    u_lp = np.clip(x[:-1], lo[idx], hi[idx])
    u: Array | None = None
    for relax in (_BOUND_TOL, 1e3 * _BOUND_TOL, 1e6 * _BOUND_TOL):
        u = solver.min_norm_in_box(target, relax)
        if u is not None:
            break
    forces[idx] = u_lp if u is None else u
    return scale, forces

