"""Automatic motion planning by concatenated kinematic motions (seed §4.4, §5.5).

Given a start g0, a goal g_f and an input set, find a chain

    g0 · exp(ξ_1) · exp(ξ_2) ⋯ exp(ξ_k) = g_f,   each ξ_i on a decoupling component,

so that every segment, run with a rest-to-rest time scaling, is a trajectory of the
under-actuated vehicle (Definition 4.3).  The search grows the chain length k; for
each sequence of components it solves the 6 equations log(g_f⁻¹ · g(p)) = 0 for the
components' free coefficients p by damped Gauss–Newton (Levenberg–Marquardt) from
several seeds, with the exact Jacobian of the product of exponentials

    ∂r/∂p_i = J_r⁻¹(r) · Ad(S_i⁻¹) · J_r(ξ_i) · ∂ξ_i/∂p_i,   S_i = exp(ξ_{i+1})⋯exp(ξ_k),

and accepts a chain when ‖r‖ < tol (1e-9 by default) in the planner's own model.
Sequences are pruned when their components generate a subalgebra that cannot contain
log(g0⁻¹ g_f).  Solutions are ranked by total duration under the chosen scaling and
limits (or by control effort); the best and a few alternatives are returned.  When the
decoupling fields cannot reach the goal, the reason names the directions their Lie
closure misses (Proposition 4.1).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.closure import complement_text, lie_closure, orthonormal_span
from ..analysis.decoupling import DecouplingComponent, DecouplingResult
from ..errors import InputError
from ..geometry.se3 import (
    Ad,
    compose,
    inverse,
    log_error,
    right_jacobian_inv_se3,
    right_jacobian_se3,
)
from ..geometry.se3 import exp as se3_exp
from ..geometry.se3 import log as se3_log
from ..vehicle.model import AXIS_NAMES
from .motion import Segment, Trajectory
from .scaling import TimeScaling, scaling_for

__all__ = ["PlanOptions", "PlanResult", "solve_chain", "search_chains", "Parametrised",
           "component_parametrisations", "segment_duration"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PlanOptions:
    """Options of the automatic planner.

    scaling : "cubic" or "quintic" (rest-to-rest polynomial), or a callable
        (field, displacement) → TimeScaling (e.g. a time-optimal scaling).
    max_speed, max_angular_speed : peak speed limits (m/s, rad/s) that set each
        segment's duration for the polynomial scalings.
    max_segments : longest chain searched.  n_seeds : starts per sequence.
    n_solutions : solutions collected before stopping (best + alternatives).
    time_budget : s of search before giving up.  tol : accepted ‖log(g_f⁻¹ g)‖.
    rank_by : "time" or "effort" (∫‖σ‖² dt of the dynamic controls; needs a cost
        callback, see :func:`search_chains`).
    fit_to_limits : lengthen segments until the working thrusters can give the wrench
        (see :mod:`geoauv.planning.limits`); potential_check is the compensation policy
        used for that check.
    max_families : at most this many decoupling families enter the search (the
        richest); an input set with drag outside its span can have dozens of one-sided
        pieces.
    """

    scaling: str | Callable[[Array, float], TimeScaling] = "cubic"
    max_speed: float = 0.3
    max_angular_speed: float = 0.2
    max_segments: int = 8
    n_seeds: int = 6
    n_solutions: int = 3
    time_budget: float = 5.0
    tol: float = 1e-9
    rank_by: str = "time"
    seed: int = 0
    max_families: int = 12
    fit_to_limits: bool = True
    potential_check: str = "in-span"

    def __post_init__(self) -> None:
        if not isinstance(self.scaling, str | type(None)) and not callable(self.scaling):
            raise InputError(f"scaling: expected a name or a callable, found {self.scaling!r}")
        if isinstance(self.scaling, str) and self.scaling not in ("cubic", "quintic",
                                                                   "time-optimal"):
            raise InputError("scaling: expected 'cubic', 'quintic' or 'time-optimal', "
                             f"found {self.scaling!r}")
        for name in ("max_speed", "max_angular_speed", "time_budget"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0 and np.isfinite(v)):
                raise InputError(f"{name}: expected a positive number, found {v!r}")
        if not (isinstance(self.max_segments, int) and 1 <= self.max_segments <= 20):
            raise InputError(f"max_segments: expected an integer in 1..20, "
                             f"found {self.max_segments!r}")
        if self.rank_by not in ("time", "effort"):
            raise InputError(f"rank_by: expected 'time' or 'effort', found {self.rank_by!r}")


@dataclass(frozen=True)
class Parametrised:
    """A decoupling component as a smooth map p ↦ ξ(p) of free coefficients.

    ``dim`` free parameters; ``xi(p)`` (6,) displacement twist; ``jac(p)`` (6, dim);
    ``lower`` bound on the parameters (0 for one-sided rays, −inf otherwise).
    ``constraint(p)`` optional residuals that must vanish (the decoupling condition of a
    free field of the input distribution); ``repeatable`` families may follow
    themselves in a chain (their members differ from segment to segment).
    """

    name: str
    dim: int
    xi: Callable[[Array], Array]
    jac: Callable[[Array], Array]
    span: Array
    lower: float = -np.inf
    constraint: Callable[[Array], Array] | None = None
    repeatable: bool = False


def _linear(name: str, basis: Array) -> Parametrised:
    b = np.array(basis, dtype=float)
    return Parametrised(name, b.shape[1], lambda p: b @ p, lambda p: b, b)


def _ray(name: str, direction: Array, lower: float) -> Parametrised:
    d = np.asarray(direction, dtype=float)[:, None]
    return Parametrised(name, 1, lambda p: d[:, 0] * p[0], lambda p: d, d, lower)


def _quadric(name: str, to_twist: Array, form: Array) -> Parametrised:
    """y ↦ to_twist @ y on {yᵀ Q y = 0}, parametrised by the signature split of Q."""
    lam, u = np.linalg.eigh(0.5 * (form + form.T))
    scale = np.abs(lam).max()
    pos = np.flatnonzero(lam > 1e-9 * scale)
    neg = np.flatnonzero(lam < -1e-9 * scale)
    zer = np.flatnonzero(np.abs(lam) <= 1e-9 * scale)
    sp, sn = np.sqrt(lam[pos]), np.sqrt(-lam[neg])
    npos, nneg = pos.size, neg.size

    def xi(p: Array) -> Array:
        a, b, z = p[:npos], p[npos:npos + nneg], p[npos + nneg:]
        nb = np.linalg.norm(b)
        coef = np.zeros(lam.size)
        coef[pos] = a / sp
        coef[neg] = (np.linalg.norm(a) / nb) * b / sn if nb > 1e-300 else 0.0
        coef[zer] = z
        return to_twist @ (u @ coef)

    def jac(p: Array) -> Array:
        h = 1e-7 * max(1.0, float(np.linalg.norm(p)))
        cols = [(xi(p + h * e) - xi(p - h * e)) / (2 * h) for e in np.eye(p.size)]
        return np.column_stack(cols)

    span = orthonormal_span(to_twist.T)
    return Parametrised(name, lam.size, xi, jac, span)


def free_field_family(result: DecouplingResult) -> Parametrised | None:
    """Any field V of the input distribution, with the decoupling condition itself as
    constraint residuals: N^T(G∇_V V + D∘V∘|V|) = 0 (and D_L V ∈ W built into the basis).

    Used when drag acts outside the inputs: the decoupling set is then a union of many
    one-sided pieces, and solving with the condition directly lets each segment find its
    own orthant.
    """
    from ..geometry.se3 import coadjoint

    g = result.metric
    n = result.inputs.annihilator
    if n.shape[1] == 0:
        return None
    y = np.linalg.solve(g, result.inputs.basis)
    c = n.T @ result.linear_damping @ y
    if np.abs(c).max() > 1e-12:
        _, sv, vt = np.linalg.svd(c)
        rank = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
        y = y @ vt[rank:].T
    if y.shape[1] == 0:
        return None
    y = y / np.linalg.norm(y, axis=0)
    drag = result.drag
    scale = float(np.abs(g).max())

    def constraint(p: Array) -> Array:
        v = y @ p
        return (n.T @ (-coadjoint(v, g @ v) + drag * v * np.abs(v))) / scale

    return Parametrised("decoupling field (free, drag-aware)", y.shape[1], lambda p: y @ p,
                        lambda p: y, orthonormal_span(y.T), constraint=constraint,
                        repeatable=True)


def component_parametrisations(result: DecouplingResult, rng: np.random.Generator
                               ) -> list[Parametrised]:
    """Turn each decoupling component into a parametrised family of displacements."""
    out: list[Parametrised] = []
    for comp in result.components:
        try:
            out.extend(_parametrise(comp, rng))
        except RuntimeError:
            # a sign-restricted piece too thin to sample: it cannot seed a motion
            continue
    return out


def _parametrise(comp: DecouplingComponent, rng: np.random.Generator) -> list[Parametrised]:
    cone, to_tw = comp._cone, comp._to_twist
    assert cone is not None and to_tw is not None
    if comp.signs is not None and comp.kind not in ("linear", "quadric"):
        # one-sided curved piece: a few sampled rays, travelled forward only
        return [_ray(f"{comp.name} ray {k + 1}", comp.sample(rng), 0.0) for k in range(3)]
    # one-sided linear and quadric pieces use their full family; the search keeps only
    # solutions whose every segment passes the decoupling check (right orthant)
    if comp.kind == "linear":
        return [_linear(comp.name, comp.span)]
    if comp.kind == "quadric" and len(cone.forms) == 1:
        return [_quadric(comp.name, to_tw @ cone.basis, np.asarray(cone.forms[0]))]
    # varieties: sampled directions, both ways
    return [_ray(f"{comp.name} direction {k + 1}", comp.sample(rng), -np.inf)
            for k in range(4)]


# ---------------------------------------------------------------------------
# the least-squares chain solver
# ---------------------------------------------------------------------------
def _residual_and_jacobian(families: Sequence[Parametrised], splits: Any,
                           p: Array, goal_inv: tuple[Array, Array],
                           start: tuple[Array, Array]) -> tuple[Array, Array]:
    xis = [f.xi(p[a:b]) for f, a, b in zip(families, splits[:-1], splits[1:], strict=True)]
    exps = [se3_exp(x) for x in xis]
    # suffix products S_i = E_{i+1} ⋯ E_k
    k = len(families)
    suffix: list[tuple[Array, Array]] = [(np.eye(3), np.zeros(3))] * k
    acc = (np.eye(3), np.zeros(3))
    for i in range(k - 1, -1, -1):
        suffix[i] = acc
        acc = compose(exps[i][0], exps[i][1], acc[0], acc[1])
    total = compose(start[0], start[1], acc[0], acc[1])
    g = compose(goal_inv[0], goal_inv[1], total[0], total[1])
    r = se3_log(g[0], g[1])
    jr_inv = right_jacobian_inv_se3(r)
    cols = []
    for i, (f, a, b) in enumerate(zip(families, splits[:-1], splits[1:], strict=True)):
        s_inv = inverse(*suffix[i])
        cols.append(Ad(*s_inv) @ right_jacobian_se3(xis[i]) @ f.jac(p[a:b]))
    jac = jr_inv @ np.hstack(cols)
    extra_r, extra_j = [], []
    for f, a, b in zip(families, splits[:-1], splits[1:], strict=True):
        if f.constraint is None:
            continue
        c0 = f.constraint(p[a:b])
        rows = np.zeros((c0.size, p.size))
        h = 1e-7 * max(1.0, float(np.linalg.norm(p[a:b])))
        for j in range(a, b):
            e = np.zeros(b - a)
            e[j - a] = h
            rows[:, j] = (f.constraint(p[a:b] + e) - f.constraint(p[a:b] - e)) / (2 * h)
        extra_r.append(c0)
        extra_j.append(rows)
    if extra_r:
        return np.concatenate([r, *extra_r]), np.vstack([jac, *extra_j])
    return r, jac


def solve_chain(
    families: Sequence[Parametrised],
    start: tuple[Array, Array],
    goal: tuple[Array, Array],
    p0: Array,
    *,
    tol: float = 1e-9,
    max_iter: int = 60,
) -> tuple[Array, float]:
    """Levenberg–Marquardt on log(g_f⁻¹ · g0 Π exp(ξ_i(p))) = 0 from p0.

    Returns (p, ‖r‖).  Parameters with a lower bound are kept above it by projection.
    """
    splits = np.concatenate([[0], np.cumsum([f.dim for f in families])]).astype(int)
    lower = np.concatenate([np.full(f.dim, f.lower) for f in families])
    goal_inv = inverse(*goal)
    p = np.maximum(np.asarray(p0, dtype=float), lower)
    r, jac = _residual_and_jacobian(families, splits, p, goal_inv, start)
    cost = float(r @ r)
    mu = 1e-3 * max(1.0, float(np.max(np.sum(jac * jac, axis=0))))
    history = [cost]
    for it in range(max_iter):
        if np.sqrt(cost) < tol:
            break
        # give up on a stalled start: a solvable chain converges quadratically
        if it >= 8 and cost > 1e-6 and cost > 0.5 * history[-6]:
            break
        jtj = jac.T @ jac
        g = jac.T @ r
        improved = False
        for _ in range(8):
            step = -np.linalg.solve(jtj + mu * np.eye(p.size), g)
            trial = np.maximum(p + step, lower)
            r_t, jac_t = _residual_and_jacobian(families, splits, trial, goal_inv, start)
            c_t = float(r_t @ r_t)
            if np.isfinite(c_t) and c_t < cost:
                p, r, jac, cost = trial, r_t, jac_t, c_t
                mu = max(mu / 5.0, 1e-15)
                improved = True
                break
            mu *= 8.0
        history.append(cost)
        if not improved:
            break
    return p, float(np.sqrt(cost))


def refine_min_norm(families: Sequence[Parametrised], start: tuple[Array, Array],
                    goal: tuple[Array, Array], p: Array, *, tol: float = 1e-9,
                    iterations: int = 40) -> tuple[Array, float]:
    """Slide along the solution set toward small displacements.

    A chain with more free coefficients than equations has a family of solutions;
    projected gradient steps on ½‖p‖² (in the null space of the Jacobian) with
    Gauss–Newton corrections back onto r = 0 pick a short one.  The result is kept only
    if it still meets ``tol``.
    """
    splits = np.concatenate([[0], np.cumsum([f.dim for f in families])]).astype(int)
    lower = np.concatenate([np.full(f.dim, f.lower) for f in families])
    goal_inv = inverse(*goal)
    best = np.asarray(p, dtype=float)
    r, jac = _residual_and_jacobian(families, splits, best, goal_inv, start)
    best_err = float(np.linalg.norm(r))
    cur = best.copy()
    for _ in range(iterations):
        jp = np.linalg.pinv(jac)
        null = np.eye(cur.size) - jp @ jac
        step = -jp @ r - 0.3 * null @ cur
        trial = np.maximum(cur + step, lower)
        r, jac = _residual_and_jacobian(families, splits, trial, goal_inv, start)
        cur = trial
        err = float(np.linalg.norm(r))
        if err < tol and np.linalg.norm(cur) < np.linalg.norm(best) - 1e-12:
            best, best_err = cur.copy(), err
        if np.linalg.norm(step) < 1e-12:
            break
    return best, best_err


def _in_closure(basis: Array, v: Array, tol: float = 1e-7) -> bool:
    nv = float(np.linalg.norm(v))
    if nv < 1e-12:
        return True
    return bool(np.linalg.norm(v - basis @ (basis.T @ v)) <= tol * max(1.0, nv))


# ---------------------------------------------------------------------------
def segment_duration(field: Array, displacement: float, options: PlanOptions) -> float:
    """Duration of a polynomial-scaled segment from the peak-speed limits."""
    from .scaling import _PEAKS

    kind = options.scaling if isinstance(options.scaling, str) else "cubic"
    v_peak = _PEAKS.get(kind, _PEAKS["cubic"])[0]
    lin = float(np.linalg.norm(field[:3])) * displacement
    ang = float(np.linalg.norm(field[3:])) * displacement
    return max(v_peak * lin / options.max_speed, v_peak * ang / options.max_angular_speed,
               1e-6)


def build_trajectory(start: tuple[Array, Array], steps: Sequence[tuple[Array, str]],
                     options: PlanOptions) -> Trajectory:
    """Segments from displacement twists (ξ_i, component name) with the options' scaling."""
    segments: list[Segment] = []
    t0 = 0.0
    for xi, name in steps:
        disp = float(np.linalg.norm(xi))
        if disp < 1e-12:
            continue
        v = np.asarray(xi, dtype=float) / disp
        if callable(options.scaling) and not isinstance(options.scaling, str):
            sc = options.scaling(v, disp)
        else:
            sc = scaling_for(options.scaling, disp, segment_duration(v, disp, options))
        segments.append(Segment(v, disp, sc, t0, name))
        t0 += sc.duration
    return Trajectory(np.asarray(start[0], dtype=float), np.asarray(start[1], dtype=float),
                      tuple(segments))


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`search_chains`.

    feasible : a chain reaching the goal was found.  reason : why not, otherwise.
    trajectory : the best chain (None when infeasible).  alternatives : other chains,
    best first.  final_pose_error : ‖log(g_f⁻¹ g_end)‖ of the best chain.
    sequences_tried, search_time : search statistics.  closure_rank : dimension of the
    Lie closure of the decoupling fields; missing : the directions it misses.
    """

    feasible: bool
    reason: str
    trajectory: Trajectory | None
    alternatives: tuple[Trajectory, ...]
    final_pose_error: float
    sequences_tried: int
    search_time: float
    closure_rank: int
    missing: str
    costs: tuple[float, ...] = field(default_factory=tuple)


def search_chains(
    decoupling: DecouplingResult,
    start: tuple[Array, Array],
    goal: tuple[Array, Array],
    options: PlanOptions = PlanOptions(),
    *,
    cost: Callable[[Trajectory], float] | None = None,
) -> PlanResult:
    """Search chains of kinematic motions from ``start`` to ``goal`` (see module doc)."""
    t_start = time.perf_counter()
    rng = np.random.default_rng(options.seed)
    families = component_parametrisations(decoupling, rng)
    free = free_field_family(decoupling) if decoupling.drag_relevant else None
    if len(families) > options.max_families:
        # many one-sided pieces (drag outside the inputs): search the richest ones —
        # most free coefficients first, two-sided before one-sided
        families = sorted(families, key=lambda f: (-f.dim, f.lower != -np.inf))[
            : options.max_families]
    if free is not None:
        families = [free, *families[: max(0, options.max_families - 1)]]
    delta = log_error(start[0], start[1], goal[0], goal[1])  # log(g0⁻¹ g_f)
    scale = max(1.0, float(np.linalg.norm(delta)))
    # reachability from the decoupling components themselves (the free family spans the
    # whole input distribution, a superset of the decoupling fields)
    all_spans = [c.span for c in decoupling.components]
    closure = lie_closure(np.hstack(all_spans)) if all_spans else np.zeros((6, 0))
    missing = complement_text(closure, AXIS_NAMES)
    if float(np.linalg.norm(delta)) < options.tol:
        traj = Trajectory(np.asarray(start[0], float), np.asarray(start[1], float), ())
        return PlanResult(True, "", traj, (), float(np.linalg.norm(delta)), 0,
                          time.perf_counter() - t_start, closure.shape[1], missing, (0.0,))
    if not families:
        return PlanResult(False, "the input set has no decoupling vector fields (no "
                          "kinematic motion is possible)", None, (), float("inf"), 0,
                          time.perf_counter() - t_start, 0, "all")
    if not _in_closure(closure, delta):
        out = delta - closure @ (closure.T @ delta)
        worst = ", ".join(f"{AXIS_NAMES[i]} {out[i]:+.3g}" for i in np.argsort(-np.abs(out))[:3]
                          if abs(out[i]) > 1e-9)
        return PlanResult(
            False,
            f"not reachable with kinematic motions: the Lie closure of the decoupling fields "
            f"has dimension {closure.shape[1]} and misses {missing}; the goal needs "
            f"{worst} (body-frame log of start⁻¹·goal)",
            None, (), float(np.linalg.norm(delta)), 0, time.perf_counter() - t_start,
            closure.shape[1], missing)
    closures: dict[frozenset[int], Array] = {}

    def subset_closure(idx: frozenset[int]) -> Array:
        if idx not in closures:
            closures[idx] = lie_closure(np.hstack([families[i].span for i in sorted(idx)]))
        return closures[idx]

    solutions: list[tuple[float, Trajectory, float]] = []
    seen: set[tuple[int, ...]] = set()
    tried = 0
    best_err = float("inf")
    found_at: int | None = None
    for length in range(1, options.max_segments + 1):
        if found_at is not None and (length > found_at + 1 or len(solutions) >= 2):
            break
        for seq in itertools.product(range(len(families)), repeat=length):
            if time.perf_counter() - t_start > options.time_budget:
                break
            if any(a == b and not families[a].repeatable
                   for a, b in zip(seq[:-1], seq[1:], strict=False)):
                continue
            if not _in_closure(subset_closure(frozenset(seq)), delta):
                continue
            fams = [families[i] for i in seq]
            n_par = sum(f.dim for f in fams)
            seeds = options.n_seeds if n_par >= subset_closure(frozenset(seq)).shape[1] else 2
            tried += 1
            for k_seed in range(seeds):
                if time.perf_counter() - t_start > options.time_budget:
                    break
                spread = (0.3, 0.8, 1.5)[k_seed % 3]
                p0 = rng.normal(scale=spread * scale / np.sqrt(length), size=n_par)
                p, err = solve_chain(fams, start, goal, p0, tol=options.tol)
                best_err = min(best_err, err)
                if err < options.tol:
                    if n_par > 1:
                        p, err = refine_min_norm(fams, start, goal, p, tol=options.tol)
                    steps = []
                    splits = np.concatenate([[0], np.cumsum([f.dim for f in fams])]).astype(int)
                    for f, a, b in zip(fams, splits[:-1], splits[1:], strict=True):
                        steps.append((f.xi(p[a:b]), f.name))
                    # every segment must be decoupling as travelled (sign-restricted
                    # pieces: the right orthant) — checked directly, not by construction
                    if not all(np.linalg.norm(x) < 1e-12 or decoupling.is_decoupling(
                            x / np.linalg.norm(x), tol=1e-7) for x, _ in steps):
                        continue
                    traj = build_trajectory(start, steps, options)
                    key = tuple(np.round(np.concatenate([s[0] for s in steps]), 6))
                    if key in seen:
                        continue
                    seen.add(key)
                    c = traj.duration if cost is None or options.rank_by == "time" else cost(traj)
                    solutions.append((c, traj, err))
                    found_at = length if found_at is None else found_at
                    break
            if len(solutions) >= options.n_solutions:
                break
        if len(solutions) >= options.n_solutions or (
                time.perf_counter() - t_start > options.time_budget):
            break
    elapsed = time.perf_counter() - t_start
    if not solutions:
        return PlanResult(False, f"no chain of at most {options.max_segments} kinematic "
                          f"motions reached the goal within {options.time_budget:g} s of search "
                          f"(best residual {best_err:.3g}); the goal lies in the reachable "
                          "directions, so a longer search may succeed", None, (), best_err, tried,
                          elapsed, closure.shape[1], missing)
    solutions.sort(key=lambda s: s[0])
    best = solutions[0]
    return PlanResult(True, "", best[1], tuple(s[1] for s in solutions[1:]), best[2], tried,
                      elapsed, closure.shape[1], missing, tuple(s[0] for s in solutions))
