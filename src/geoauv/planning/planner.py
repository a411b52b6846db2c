"""Automatic motion planning by concatenated kinematic motions (seed §4.4, §5.5).

Given a start g0, a goal g_f and an input set, find a chain

    g0 · exp(ξ_1) · exp(ξ_2) ⋯ exp(ξ_k) = g_f,   each ξ_i on a decoupling component,

so that every segment, run with a rest-to-rest time scaling, is a trajectory of the
under-actuated vehicle (Definition 4.3).  The search grows the chain length k; for
each sequence of components it solves the 6 equations log(g_f⁻¹ · g(p)) = 0 for the
components' free coefficients p by damped Gauss–Newton (Levenberg–Marquardt) from
several seeds, with the exact Jacobian of the product of exponentials

    ∂r/∂p_i = J_r⁻¹(r) · Ad(S_i⁻¹) · J_r(ξ_i) · ∂ξ_i/∂p_i,   S_i = exp(ξ_{i+1})⋯exp(ξ_k),

and accepts a chain when ‖r‖ < tol (1e-7 by default) in the planner's own model.

The chain must also be one the vehicle can fly open loop (:class:`PathLimits`): at
sampled poses along every segment the attitude-error stiffness of the restoring moment
(:func:`geoauv.dynamics.stability.attitude_margin`) stays above a share of its level
value — for ODIN, whose centre of buoyancy is 7 mm above its CG, the default share 0.5
bounds the tilt to 60°, well away from the inverted pendulum beyond 90° — and the depth
stays below the surface.  Both enter the least squares as hinge residuals that vanish
when the limit holds, so a chain is accepted only when they are all zero.

The search is bounded by work done, never by the clock: at most ``max_chains``
sequences are tried, each from ``n_seeds`` seeds of a fixed random generator, each solve
at most ``max_iterations`` Levenberg–Marquardt steps.  The same input gives the same
chains on any machine under any load.  ``time_limit`` (s, off by default) is an opt-in
wall-clock cap; when it cuts the search the result says so.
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
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.closure import complement_text, lie_closure, orthonormal_span, span_contains
from ..analysis.decoupling import DecouplingComponent, DecouplingResult
from ..analysis.inputs import ATTITUDE_LEVER
from ..dynamics.equations import restoring_wrench
from ..dynamics.parameters import ModelParameters
from ..dynamics.stability import attitude_margin, level_margin, margin_lipschitz
from ..errors import InputError
from ..geometry import kernels
from ..geometry.connection import steady_motion_wrench
from ..geometry.se3 import (
    log_error,
)
from ..vehicle.model import AXIS_NAMES
from .compiled import segment_twist, solve_chain_compiled
from .motion import Segment, Trajectory
from .scaling import TimeScaling, scaling_for

__all__ = ["Feasibility", "PlanOptions", "PlanResult", "PathLimits", "Chain", "DriftModel",
           "solve_chain",
           "search_chains", "residual_and_jacobian",
           "Parametrised", "component_parametrisations", "segment_duration"]

Array = NDArray[np.float64]

#: rad: the path check samples every segment at least this finely in rotation
SAMPLE_ROTATION = float(np.radians(2.0))
#: m: … and in travel
SAMPLE_TRAVEL = 0.02
#: degrees: by default no segment of a chain turns the vehicle more than this
MAX_SEGMENT_ROTATION_DEG = 360.0

#: s: no planned segment is shorter (a tiny displacement flown in microseconds would ask
#: the thrusters for an unbounded wrench)
MIN_SEGMENT_DURATION = 0.5


@dataclass(frozen=True)
class PlanOptions:
    """Options of the automatic planner.

    scaling : "cubic" or "quintic" (rest-to-rest polynomial), "time-optimal", or a
        callable (field, displacement) → TimeScaling.
    max_speed, max_angular_speed : peak speed limits (m/s, rad/s) that set each
        segment's duration for the polynomial scalings.
    max_segments : longest chain searched.  n_seeds : starts per sequence.
    n_solutions : solutions collected before stopping (best + alternatives).
    max_chains : at most this many sequences of components are solved (the work bound
        of the search; the same input always gives the same result).
    max_iterations : Levenberg–Marquardt steps per solve.
    time_limit : optional wall-clock cap in s (None, the default: no cap).  A search cut
        by it says so in its result (``PlanResult.cut_by_time``) and is then not
        reproducible.
    time_budget : deprecated and ignored (it was a wall-clock budget); kept so that
        older mission files load.
    tol : accepted ‖log(g_f⁻¹ g)‖ (and every constraint residual).
    rank_by : "time" or "effort" (∫‖σ‖² dt of the dynamic controls; needs a cost
        callback, see :func:`search_chains`).
    fit_to_limits : lengthen segments until the working thrusters can give the wrench
        (see :mod:`geoauv.planning.limits`); potential_check is the compensation policy
        used for that check.
    max_families : at most this many decoupling families enter the search (the
        richest); an input set with drag outside its span can have dozens of one-sided
        pieces.
    stability_ratio : along the chain the attitude-error stiffness of the restoring
        moment must stay above this share of its level value (0.5: ODIN tilts at most
        60°), or above what a more tilted (but stable) start or goal needs; None switches
        the check off.
    min_depth : m (NED z, down positive): the chain stays at least this deep, or as
        deep as its start and goal if either is shallower; None switches it off (a
        mission that may surface).
    max_segment_rotation_deg : no segment turns the vehicle by more than this (degrees;
        default one full turn): a chain that tumbles the vehicle round and round is
        refused, whatever its sampled poses look like.
    full_rank : accept only chains whose end pose moves in all six directions with
        their coefficients (the end map's Jacobian has rank 6): such a chain can be
        re-aimed at any nearby target, which is what the refinement needs to absorb a
        drift in any direction (:mod:`geoauv.mission.refine`).
    """

    scaling: str | Callable[[Array, float], TimeScaling] = "cubic"
    max_speed: float = 0.3
    max_angular_speed: float = 0.2
    max_segments: int = 8
    n_seeds: int = 6
    n_solutions: int = 3
    max_chains: int = 400
    max_iterations: int = 60
    time_limit: float | None = None
    time_budget: float | None = None
    tol: float = 1e-7
    rank_by: str = "time"
    seed: int = 0
    max_families: int = 12
    fit_to_limits: bool = True
    potential_check: str = "in-span"
    stability_ratio: float | None = 0.5
    min_depth: float | None = 0.0
    max_segment_rotation_deg: float = MAX_SEGMENT_ROTATION_DEG
    full_rank: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.scaling, str | type(None)) and not callable(self.scaling):
            raise InputError(f"scaling: expected a name or a callable, found {self.scaling!r}")
        if isinstance(self.scaling, str) and self.scaling not in ("cubic", "quintic",
                                                                   "time-optimal"):
            raise InputError("scaling: expected 'cubic', 'quintic' or 'time-optimal', "
                             f"found {self.scaling!r}")
        for name in ("max_speed", "max_angular_speed"):
            v = getattr(self, name)
            if not (_is_number(v) and v > 0 and np.isfinite(v)):
                raise InputError(f"{name}: expected a positive number, found {v!r}")
        for name in ("time_limit", "time_budget"):
            v = getattr(self, name)
            if v is not None and not (_is_number(v) and v > 0 and np.isfinite(v)):
                raise InputError(f"{name}: expected a positive number of seconds, found {v!r}")
        if not (_is_int(self.max_segments) and 1 <= self.max_segments <= 20):
            raise InputError(f"max_segments: expected an integer in 1..20, "
                             f"found {self.max_segments!r}")
        for name, lo, hi in (("max_chains", 1, 100_000), ("max_iterations", 1, 10_000),
                             ("n_seeds", 1, 1000), ("n_solutions", 1, 100),
                             ("max_families", 1, 1000)):
            v = getattr(self, name)
            if not (_is_int(v) and lo <= v <= hi):
                raise InputError(f"{name}: expected an integer in {lo}..{hi}, found {v!r}")
        if self.rank_by not in ("time", "effort"):
            raise InputError(f"rank_by: expected 'time' or 'effort', found {self.rank_by!r}")
        if self.stability_ratio is not None and not (
                _is_number(self.stability_ratio) and 0 <= self.stability_ratio < 1):
            raise InputError("stability_ratio: expected a number in [0, 1) or none, "
                             f"found {self.stability_ratio!r}")
        if self.min_depth is not None and not (_is_number(self.min_depth)
                                               and np.isfinite(self.min_depth)):
            raise InputError(f"min_depth: expected a number of metres or none, "
                             f"found {self.min_depth!r}")
        if not (_is_number(self.max_segment_rotation_deg)
                and 0 < self.max_segment_rotation_deg <= 3600):
            raise InputError("max_segment_rotation_deg: expected a number of degrees in "
                             f"(0, 3600], found {self.max_segment_rotation_deg!r}")


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


#: poses per segment of the second solve of a chain the acceptance check refused
#: between the search's samples (PathLimits.samples)
RESOLVE_SAMPLES = 12


@dataclass(frozen=True)
class PathLimits:
    """What an open-loop chain must respect along its path (see the module doc).

    params : the model (for the restoring moment).  min_margin : 1/s², the smallest
    attitude-error stiffness allowed (None: no check).  reference_margin : 1/s², the
    level value the hinge residual is scaled by.  min_depth : m (None: no check).
    samples : poses per segment in the least squares (evenly in the motion parameter);
    check_samples, slack : the finer acceptance check (:meth:`accepts`).
    """

    params: ModelParameters | None
    min_margin: float | None
    reference_margin: float
    min_depth: float | None
    samples: int = 3
    check_samples: int = 16
    slack: float = 0.02

    @classmethod
    def for_plan(cls, params: ModelParameters, options: PlanOptions,
                 start: tuple[Array, Array], goal: tuple[Array, Array]) -> PathLimits:
        """The limits of a plan from its options, lowered to what the start and goal need.

        Parameters
        ----------
        params : ModelParameters
            The model.
        options : PlanOptions
            ``stability_ratio`` (share of the level stiffness kept) and ``min_depth``.
        start, goal : tuple of arrays
            (R, b) poses.

        Returns
        -------
        PathLimits
            The limits (inactive when the options set none).
        """
        mu0 = level_margin(params)
        min_margin = None
        if options.stability_ratio is not None and mu0 > 1e-9:
            min_margin = options.stability_ratio * mu0
            # a start or goal tilted further than the limit (but still statically stable)
            # lowers it to what they need; an unstable start or goal does not
            ends = attitude_margin(params, np.array([start[0], goal[0]]))
            if ends.min() > 0:
                min_margin = min(min_margin, 0.98 * float(ends.min()))
        depth = None
        if options.min_depth is not None:
            depth = min(float(options.min_depth), float(start[1][2]), float(goal[1][2]))
        return cls(params, min_margin, max(mu0, 1e-9), depth)

    @property
    def active(self) -> bool:
        """Whether any limit applies (stability or depth)."""
        return self.min_margin is not None or self.min_depth is not None

    def accepts(self, start: tuple[Array, Array], xis: Sequence[Array]) -> bool:
        """The acceptance check of a solved chain, with nothing left between its samples.

        Every segment is sampled at the same fractions s = 0, 1/m, …, 1 with m at least
        ``check_samples`` and enough that no segment turns more than
        :data:`SAMPLE_ROTATION` or travels more than :data:`SAMPLE_TRAVEL` between two
        samples.  Along a segment ξ = (v, ω) the origin moves at the constant speed
        ‖v‖ (d b/ds = R v) and "down" in body coordinates turns at ‖ω‖, so a quantity q
        with |dq/ds| ≤ c cannot fall below (q_k + q_{k+1} − c/m)/2 between two samples
        q_k, q_{k+1}: depth with c = ‖v‖, the attitude margin with c = L‖ω‖
        (L = :func:`margin_lipschitz`).  Those bounds, not the sampled values, must meet
        the limits, each hinge within ``slack`` (a share of the level stiffness; m of
        depth).

        Parameters
        ----------
        start : tuple of arrays
            (R, b) start pose.
        xis : sequence of (6,) arrays
            The chain's displacement twists.

        Returns
        -------
        bool
            True when the chain respects the limits everywhere along its path.
        """
        if not self.active or not len(xis):
            return True
        x = np.array(xis, dtype=float)
        turn = np.linalg.norm(x[:, 3:], axis=1)
        travel = np.linalg.norm(x[:, :3], axis=1)
        m = max(self.check_samples, int(np.ceil(turn.max() / SAMPLE_ROTATION)),
                int(np.ceil(travel.max() / SAMPLE_TRAVEL)))
        rots, pos = path_samples(start, x, np.arange(m + 1, dtype=float) / m)
        k = x.shape[0]

        def lowest(q: Array, rate: Array) -> Array:
            """(k, m) lower bounds of q between consecutive samples of each segment."""
            q = q.reshape(k, m + 1)
            return 0.5 * (q[:, :-1] + q[:, 1:] - (rate / m)[:, None])

        if self.min_margin is not None:
            assert self.params is not None
            lip = margin_lipschitz(self.params)
            bound = lowest(attitude_margin(self.params, rots), lip * turn)
            if np.any(np.maximum(0.0, self.min_margin - bound) / self.reference_margin
                      > self.slack):
                return False
        if self.min_depth is not None:
            bound = lowest(pos[:, 2], travel)
            if np.any(np.maximum(0.0, self.min_depth - bound) > self.slack):
                return False
        return True

    def residuals(self, start: tuple[Array, Array], xis: Any) -> Array:
        """Hinge residuals at the sampled poses: max(0, μ_min − μ)/μ_ref (stability) and
        max(0, z_min − z) in m (depth); all zero when the path respects the limits.

        Parameters
        ----------
        start : tuple of arrays
            (R, b) start pose.
        xis : array
            (k, 6) displacement twists, or (V, k, 6) for V chains at once.

        Returns
        -------
        ndarray
            (r,), or (V, r) for V chains.
        """
        x = np.asarray(xis, dtype=float)
        single = x.ndim == 2
        if single:
            x = x[None]
        if not self.active or x.shape[1] == 0:
            return np.zeros((x.shape[0], 0))[0] if single else np.zeros((x.shape[0], 0))
        rots, pos = path_samples(start, x, self.samples)
        out = []
        if self.min_margin is not None:
            assert self.params is not None
            mu = attitude_margin(self.params, rots)
            out.append(np.maximum(0.0, self.min_margin - mu) / self.reference_margin)
        if self.min_depth is not None:
            out.append(np.maximum(0.0, self.min_depth - pos[..., 2]))
        res = np.concatenate(out, axis=-1)
        return res[0] if single else res


def path_samples(start: tuple[Array, Array], xis: Any, samples: int | Array
                 ) -> tuple[Array, Array]:
    """Poses g0 Π_{j<i} exp(ξ_j) · exp(s ξ_i) at s = 1/m, 2/m, …, 1 of every segment i (or at
    the given fractions s); compiled: :func:`geoauv.geometry.kernels.chain_samples`.

    Parameters
    ----------
    start : tuple of arrays
        (R0, b0).
    xis : (…, k, 6) array
        Displacement twists.
    samples : int or array
        m, or the fractions s.

    Returns
    -------
    tuple of ndarray
        Rotations (…, k·m, 3, 3) and positions (…, k·m, 3).
    """
    x = np.asarray(xis, dtype=float)
    lead, k = x.shape[:-2], x.shape[-2]
    if np.ndim(samples) == 0:
        frac = np.arange(1, int(samples) + 1, dtype=float) / int(samples)
    else:
        frac = np.asarray(samples, dtype=float)
    m = frac.size
    flat = np.ascontiguousarray(x.reshape((-1, k, 6)))
    rots = np.empty((flat.shape[0], k * m, 3, 3))
    poss = np.empty((flat.shape[0], k * m, 3))
    kernels.chain_samples(np.ascontiguousarray(start[0], dtype=float),
                          np.ascontiguousarray(start[1], dtype=float), flat, frac, rots, poss)
    return rots.reshape(lead + (k * m, 3, 3)), poss.reshape(lead + (k * m, 3))


@dataclass(frozen=True)
class DriftModel:
    """The drift a chain's dropped potential wrench would cause, as a function of the
    chain (used to choose, among the chains that reach the goal, one whose unattainable
    wrench cancels itself out).

    Along segment i (duration T_i from the speed limits, cubic time law) the part of the
    gravity/buoyancy compensation the inputs cannot give, w_out(R) = P w(R) (``projector``
    P, :meth:`geoauv.analysis.inputs.InputSet.unattainable_projector`: the part that
    turns the vehicle least, so that the force part below is most of its effect), is
    missing; on a free body it accelerates the vehicle by a = R (−G⁻¹ w_out)_ν and turns
    it at α = R (−G⁻¹ w_out)_Ω (earth frame).  The displacement and the rotation this
    causes by the end of the chain are, to first order,

        D = ∫₀^T (T − t) a(t) dt,      Θ = ∫₀^T (T − t) α(t) dt,

    evaluated at ``samples`` midpoints per segment.  Drag is left out (it makes them
    upper bounds of the real drift); the refinement absorbs what remains.  The rotation
    counts as much as the displacement it is weighed against in the verdict
    (:data:`geoauv.analysis.inputs.ATTITUDE_LEVER`: 0.1 m per 2°): a light vehicle with
    no restoring yaw moment turns far on a small unattainable yaw moment (a BlueROV2
    Heavy without T1 and T2: 0.05 N·m over 30 s turned it 154°).
    """

    params: ModelParameters
    projector: Array
    max_speed: float
    max_angular_speed: float
    samples: int = 4

    def displacement(self, start: tuple[Array, Array], xis: Any) -> Array:
        """The drift D of chains.

        Parameters
        ----------
        start : tuple of arrays
            (R, b) start pose.
        xis : (…, k, 6) array
            The chains' displacement twists.

        Returns
        -------
        (…, 6) ndarray
            D (m) and Θ (rad).
        """
        x = np.asarray(xis, dtype=float)
        lead, k = x.shape[:-2], x.shape[-2]
        m = self.samples
        u = (np.arange(m, dtype=float) + 0.5) / m
        frac = 3 * u * u - 2 * u ** 3                        # cubic s(t)/S
        lin = np.linalg.norm(x[..., :3], axis=-1)
        ang = np.linalg.norm(x[..., 3:], axis=-1)
        dur = np.maximum(1.5 * np.maximum(lin / self.max_speed, ang / self.max_angular_speed),
                         MIN_SEGMENT_DURATION)               # cubic peak speed 1.5 S/T
        t_start = np.cumsum(dur, axis=-1) - dur
        total = dur.sum(axis=-1)
        rots = path_samples(start, x, frac)[0].reshape(lead + (k, m, 3, 3))
        out = -restoring_wrench(self.params, rots) @ self.projector.T
        body = -(out @ np.asarray(self.params.metric_inv, dtype=float).T)
        acc = np.concatenate([np.einsum("...ij,...j->...i", rots, body[..., :3]),
                              np.einsum("...ij,...j->...i", rots, body[..., 3:])],
                             axis=-1)                # earth frame, linear then angular
        t = t_start[..., :, None] + u[None, :] * dur[..., :, None]
        weight = (total[..., None, None] - t) * (dur[..., :, None] / m)
        return np.einsum("...km,...kmi->...i", weight, acc)

    def weighted(self, start: tuple[Array, Array], xis: Any) -> Array:
        """The drift as one length: D and ``ATTITUDE_LEVER`` · Θ.

        Parameters
        ----------
        start : tuple of arrays
            (R, b) start pose.
        xis : (…, k, 6) array
            The chains' displacement twists.

        Returns
        -------
        (…, 6) ndarray
            m.
        """
        d = self.displacement(start, xis)
        return np.concatenate([d[..., :3], ATTITUDE_LEVER * d[..., 3:]], axis=-1)


@dataclass(frozen=True)
class Condition:
    """The decoupling condition of a free field V of the input distribution as
    residuals, Nᵀ(G∇_V V + D∘V∘|V|)/scale = 0 (Corollary 4.1 with drag, Eq. 2.85).

    annihilator_t : (nc, 6) Nᵀ, the wrench directions the inputs cannot give.
    metric : (6, 6) G.  drag : (6,) quadratic drag D.  scale : residual scale."""

    annihilator_t: Array
    metric: Array
    drag: Array
    scale: float

    def residual(self, v: Array) -> Array:
        """The condition at a twist (the one steady-motion wrench; the compiled solver's
        copy is pinned to it).

        Parameters
        ----------
        v : (6,) body twist.

        Returns
        -------
        (nc,) ndarray
            Nᵀ σ(v) / scale.
        """
        return np.asarray(self.annihilator_t @ steady_motion_wrench(self.metric, v,
                                                                    drag=self.drag)
                          / self.scale, dtype=float)


@dataclass(frozen=True)
class Parametrised:
    """A decoupling component as a smooth map p ↦ ξ(p) of free coefficients.

    ``matrix`` (6, dim) in coefficient order p = (a, b, z): ξ(p) = M_a a +
    (‖a‖/‖b‖) M_b b + M_z z (:func:`geoauv.planning.compiled.segment_twist`) with
    ``n_a`` coefficients a and ``n_b`` coefficients b — a linear family has none of b
    (then ξ = M p), a quadric cone its negative directions.  ``lower`` bounds the
    coefficients (0 for one-sided rays, −inf otherwise).  ``condition``: residuals that
    must vanish (the decoupling condition of a free field of the input distribution);
    ``repeatable`` families may follow themselves in a chain (their members differ from
    segment to segment).  ``span`` orthonormal basis of the twists the family reaches.
    """

    name: str
    matrix: Array
    span: Array
    lower: float = -np.inf
    n_a: int = -1
    n_b: int = 0
    condition: Condition | None = None
    repeatable: bool = False

    def __post_init__(self) -> None:
        m = np.ascontiguousarray(self.matrix, dtype=float)
        object.__setattr__(self, "matrix", m)         # normalise the field (dataclass idiom)
        if self.n_a < 0:
            object.__setattr__(self, "n_a", m.shape[1] - self.n_b)

    @property
    def dim(self) -> int:
        """Free coefficients."""
        return int(self.matrix.shape[1])

    @property
    def linear(self) -> bool:
        """ξ = M p."""
        return self.n_b == 0

    def xi(self, p: Array) -> Array:
        """The displacement twist (6,) of coefficients ``p`` (dim,).

        Parameters
        ----------
        p : (dim,) coefficients.

        Returns
        -------
        (6,) ndarray
            ξ(p).
        """
        out = np.empty(6)
        segment_twist(self.matrix, self.n_a, self.n_b, np.ascontiguousarray(p, dtype=float),
                      out)
        return out


def _linear(name: str, basis: Array) -> Parametrised:
    b = np.array(basis, dtype=float)
    return Parametrised(name, b, b)


def ray_family(name: str, direction: Array, lower: float) -> Parametrised:
    """The motions p · direction with one coefficient p ≥ ``lower``.

    Parameters
    ----------
    name : str
        The component's name.
    direction : (6,) array
        The twist.
    lower : float
        Bound on p (0 for a one-sided ray, −inf for a line).

    Returns
    -------
    Parametrised
        The family.
    """
    d = np.asarray(direction, dtype=float)[:, None]
    return Parametrised(name, d, d, lower)


def _quadric(name: str, to_twist: Array, form: Array) -> Parametrised:
    """y ↦ to_twist @ y on {yᵀ Q y = 0}, parametrised by the signature split of Q:
    y = U c with c_pos = a/√λ, c_neg = (‖a‖/‖b‖) b/√−λ, c_zero = z."""
    lam, u = np.linalg.eigh(0.5 * (form + form.T))
    scale = np.abs(lam).max()
    pos = np.flatnonzero(lam > 1e-9 * scale)
    neg = np.flatnonzero(lam < -1e-9 * scale)
    zer = np.flatnonzero(np.abs(lam) <= 1e-9 * scale)
    m = np.asarray(to_twist, dtype=float) @ u
    matrix = np.hstack([m[:, pos] / np.sqrt(lam[pos]), m[:, neg] / np.sqrt(-lam[neg]),
                        m[:, zer]])
    span = orthonormal_span(to_twist.T)
    return Parametrised(name, matrix, span, n_a=pos.size, n_b=neg.size)


def free_field_family(result: DecouplingResult) -> Parametrised | None:
    """Any field V of the input distribution, with the decoupling condition itself as
    constraint residuals: N^T(G∇_V V + D∘V∘|V|) = 0 (and D_L V ∈ W built into the basis).

    Used when drag acts outside the inputs: the decoupling set is then a union of many
    one-sided pieces, and solving with the condition directly lets each segment find its
    own orthant.

    Parameters
    ----------
    result : DecouplingResult
        The decoupling analysis.

    Returns
    -------
    Parametrised or None
        The family, or None when the inputs span everything (no condition) or no
        field of the distribution satisfies D_L V ∈ W.
    """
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
    condition = Condition(np.ascontiguousarray(n.T, dtype=float), np.asarray(g, dtype=float),
                          np.asarray(result.drag, dtype=float), float(np.abs(g).max()))
    return Parametrised("decoupling field (free, drag-aware)", y, orthonormal_span(y.T),
                        condition=condition, repeatable=True)


def component_parametrisations(result: DecouplingResult, rng: np.random.Generator
                               ) -> list[Parametrised]:
    """Turn each decoupling component into a parametrised family of displacements.

    Parameters
    ----------
    result : DecouplingResult
        The decoupling analysis.
    rng : numpy.random.Generator
        For the sample points of curved components.

    Returns
    -------
    list of Parametrised
        One family per usable component.
    """
    out: list[Parametrised] = []
    for comp in result.components:
        try:
            out.extend(_parametrise(comp, rng))
        except RuntimeError:
            # a sign-restricted piece too thin to sample: it cannot seed a motion
            continue
    return out


def _parametrise(comp: DecouplingComponent, rng: np.random.Generator) -> list[Parametrised]:
    cone, to_tw = comp.cone, comp.to_twist
    if comp.signs is not None and comp.kind not in ("linear", "quadric"):
        # one-sided curved piece: a few sampled rays, travelled forward only
        return [ray_family(f"{comp.name} ray {k + 1}", comp.sample(rng), 0.0) for k in range(3)]
    # one-sided linear and quadric pieces use their full family; the search keeps only
    # solutions whose every segment passes the decoupling check (right orthant)
    if comp.kind == "linear":
        return [_linear(comp.name, comp.span)]
    if comp.kind == "quadric" and len(cone.forms) == 1:
        return [_quadric(comp.name, to_tw @ cone.basis, np.asarray(cone.forms[0]))]
    # varieties: sampled directions, both ways
    return [ray_family(f"{comp.name} direction {k + 1}", comp.sample(rng), -np.inf)
            for k in range(4)]


# ---------------------------------------------------------------------------
# the least-squares chain solver
# ---------------------------------------------------------------------------
def _splits(families: Sequence[Parametrised]) -> Array:
    return np.concatenate([[0], np.cumsum([f.dim for f in families])]).astype(int)


def chain_twists(families: Sequence[Parametrised], p: Array) -> list[Array]:
    """The displacement twists ξ_i(p) of a chain.

    Parameters
    ----------
    families : sequence of Parametrised
        The chain's families, in order.
    p : array
        All the chain's coefficients, family after family.

    Returns
    -------
    list of (6,) ndarray
        One twist per family.
    """
    splits = _splits(families)
    return [f.xi(p[a:b]) for f, a, b in zip(families, splits[:-1], splits[1:], strict=True)]


def residual_and_jacobian(families: Sequence[Parametrised],
                           p: Array, goal: tuple[Array, Array],
                           start: tuple[Array, Array],
                           limits: PathLimits | None = None, *, jacobian: bool = True
                           ) -> tuple[Array, Array]:
    """All residuals at p and their Jacobian.

    Parameters
    ----------
    families : sequence of Parametrised
        The chain's families, in order (their coefficients follow each other in p).
    p : array
        The coefficients.
    start, goal : tuple of arrays
        (R, b) poses.
    limits : PathLimits, optional
        Path limits whose hinge residuals are appended (None: none).
    jacobian : bool
        Compute the Jacobian (else an empty (0, n) array).

    Returns
    -------
    tuple of ndarray
        (r, J): the pose error log(g_f⁻¹ · g_end), the families' constraints and the
        path-limit hinges, and ∂r/∂p.
    """
    packed = _pack(families, limits)
    p = np.ascontiguousarray(p, dtype=float)
    res = np.empty(packed.n_res)
    jac = np.empty((packed.n_res, p.size))
    # the solver's kernel with no step and no bounds evaluates at p itself
    solve_chain_compiled(*packed.families, np.full(p.size, -np.inf), p,
                         *_pose_args(start, goal), *packed.limits, packed.n_res, 0.0, 0,
                         np.empty(p.size), res, jac)
    return res, (jac if jacobian else np.empty((0, p.size)))


@dataclass(frozen=True)
class _Packed:
    """A chain's families and path limits as the compiled kernels take them."""

    families: tuple[Any, ...]
    limits: tuple[Any, ...]
    n_res: int


def _pose_args(start: tuple[Array, Array], goal: tuple[Array, Array]) -> tuple[Array, ...]:
    return tuple(np.ascontiguousarray(x, dtype=float) for x in (*start, *goal))


def _pack(families: Sequence[Parametrised], limits: PathLimits | None) -> _Packed:
    k = len(families)
    dmax = max([f.dim for f in families], default=1)
    mats = np.zeros((k, 6, dmax))
    for i, f in enumerate(families):
        mats[i, :, :f.dim] = f.matrix
    dims = np.array([f.dim for f in families], dtype=np.int64)
    n_a = np.array([f.n_a for f in families], dtype=np.int64)
    n_b = np.array([f.n_b for f in families], dtype=np.int64)
    con = np.array([f.condition is not None for f in families], dtype=np.bool_)
    cond = next((f.condition for f in families if f.condition is not None), None)
    if cond is None:
        nt, g, drag, scale = np.zeros((0, 6)), np.eye(6), np.zeros(6), 1.0
    else:
        nt, g, drag, scale = cond.annihilator_t, cond.metric, cond.drag, cond.scale
    on = limits is not None and limits.active
    margin_on = bool(on and limits is not None and limits.min_margin is not None)
    depth_on = bool(on and limits is not None and limits.min_depth is not None)
    samples = limits.samples if limits is not None else 1
    fractions = np.arange(1, samples + 1, dtype=float) / samples
    c, net, ginv = np.zeros(3), 0.0, np.eye(6)
    min_margin = min_depth = 0.0
    if margin_on:
        assert limits is not None and limits.params is not None
        assert limits.min_margin is not None
        prm = limits.params
        c = (float(prm.buoyancy) * np.asarray(prm.cb, dtype=float)
             - float(prm.weight) * np.asarray(prm.cg, dtype=float))
        net = float(prm.weight) - float(prm.buoyancy)
        ginv = np.ascontiguousarray(prm.metric_inv, dtype=float)
        min_margin = float(limits.min_margin)
    if depth_on:
        assert limits is not None and limits.min_depth is not None
        min_depth = float(limits.min_depth)
    ref = float(limits.reference_margin) if limits is not None else 1.0
    n_res = (6 + int(con.sum()) * nt.shape[0] + (k * samples if margin_on else 0)
             + (k * samples if depth_on else 0))
    return _Packed((mats, dims, n_a, n_b, con, np.ascontiguousarray(nt, dtype=float),
                    np.ascontiguousarray(g, dtype=float), np.ascontiguousarray(drag,
                                                                               dtype=float),
                    float(scale)),
                   (fractions, margin_on, min_margin, ref, c, net, ginv, depth_on, min_depth),
                   n_res)


def solve_chain(
    families: Sequence[Parametrised],
    start: tuple[Array, Array],
    goal: tuple[Array, Array],
    p0: Array,
    *,
    tol: float = 1e-9,
    max_iter: int = 60,
    limits: PathLimits | None = None,
) -> tuple[Array, float]:
    """Levenberg–Marquardt on log(g_f⁻¹ · g0 Π exp(ξ_i(p))) = 0 from p0, with the families'
    constraints and the path limits' hinge residuals appended.

    Parameters with a lower bound are kept above it by projection.

    Parameters
    ----------
    families : sequence of Parametrised
        The chain's families, in order.
    start, goal : tuple of arrays
        (R, b) poses.
    p0 : array
        Starting coefficients.
    tol : float
        Residual norm accepted.
    max_iter : int
        Steps at most (a bound on work, not on time).
    limits : PathLimits, optional
        Path limits whose hinge residuals are appended (None: none).

    Returns
    -------
    tuple
        (p, ‖r‖) over all residuals.
    """
    return _solve_packed(_pack(families, limits), _lower(families), _pose_args(start, goal),
                         p0, tol, max_iter)


def _lower(families: Sequence[Parametrised]) -> Array:
    """The chain's coefficients' lower bounds, in order."""
    return (np.concatenate([np.full(f.dim, f.lower) for f in families]) if families
            else np.zeros(0))


def _solve_packed(packed: _Packed, lower: Array, poses: tuple[Array, ...], p0: Array,
                  tol: float, max_iter: int) -> tuple[Array, float]:
    """:func:`solve_chain` on a chain already packed (the search solves each sequence
    from several starts; it packs the sequence once)."""
    p = np.empty(lower.size)
    err = solve_chain_compiled(*packed.families, lower, np.ascontiguousarray(p0, dtype=float),
                               *poses, *packed.limits, packed.n_res, float(tol),
                               int(max_iter), p, np.empty(packed.n_res),
                               np.empty((packed.n_res, lower.size)))
    return p, float(err)


def refine_min_norm(families: Sequence[Parametrised], start: tuple[Array, Array],
                    goal: tuple[Array, Array], p: Array, *, tol: float = 1e-9,
                    iterations: int = 40, limits: PathLimits | None = None,
                    drift: DriftModel | None = None) -> tuple[Array, float]:
    """Slide along the solution set toward a better chain.

    A chain with more free coefficients than equations has a family of solutions.  Steps
    along the null space of the Jacobian, each followed by Gauss–Newton corrections back
    onto r = 0, descend the objective

        f(p) = ‖D(p)‖² + 10⁻³ ‖p‖²   (with a drift model D, :class:`DriftModel`)
        f(p) = ½ ‖p‖²                  (without: the shortest chain)

    (a chain whose unattainable potential wrench cancels out, and short).  A step is kept
    only if it still meets ``tol`` on every residual (path limits included) and lowers f.

    Parameters
    ----------
    families : sequence of Parametrised
        The chain's families, in order.
    start, goal : tuple of arrays
        (R, b) poses.
    p : array
        A solution.
    tol : float
        Residual norm every kept step meets.
    iterations : int
        Steps at most.
    limits : PathLimits, optional
        Path limits whose hinge residuals are appended (None: none).
    drift : DriftModel, optional
        The drift model (None: shortest chain).

    Returns
    -------
    tuple
        (p, ‖r‖) of the best chain found.
    """
    lower = np.concatenate([np.full(f.dim, f.lower) for f in families])
    goal_c = (np.ascontiguousarray(goal[0], dtype=float),
              np.ascontiguousarray(goal[1], dtype=float))

    def twists(q: Array) -> Array:
        return np.array(chain_twists(families, q))

    def objective(qs: Array) -> Array:
        """f at each row of qs (V, n)."""
        if drift is None:
            return 0.5 * np.sum(qs * qs, axis=-1)
        d = drift.weighted(start, np.array([twists(q) for q in qs]))
        return np.sum(d * d, axis=-1) + 1e-3 * np.sum(qs * qs, axis=-1)

    def gradient(q: Array) -> Array:
        if drift is None:
            return q
        h = 1e-6 * max(1.0, float(np.linalg.norm(q)))
        qs = np.vstack([q, q + h * np.eye(q.size)])
        f = objective(qs)
        return (f[1:] - f[0]) / h

    def correct(q: Array) -> tuple[Array, float, Array, Array]:
        r, jac = residual_and_jacobian(families, q, goal_c, start, limits)
        for _ in range(4):
            if float(np.linalg.norm(r)) < tol:
                break
            q = np.maximum(q - np.linalg.lstsq(jac, r, rcond=None)[0], lower)
            r, jac = residual_and_jacobian(families, q, goal_c, start, limits)
        return q, float(np.linalg.norm(r)), r, jac

    best = np.asarray(p, dtype=float)
    r, jac = residual_and_jacobian(families, best, goal_c, start, limits)
    best_err = float(np.linalg.norm(r))
    best_f = float(objective(best[None])[0])
    for _ in range(iterations):
        jp = np.linalg.pinv(jac)
        null = np.eye(best.size) - jp @ jac
        d = -null @ gradient(best)
        nd = float(np.linalg.norm(d))
        if nd < 1e-12:
            break
        moved = False
        for share in (0.3, 0.1, 0.03):
            alpha = share * max(1.0, float(np.linalg.norm(best))) / nd
            if drift is None:
                alpha = min(alpha, 0.3)
            trial, err, r_t, jac_t = correct(np.maximum(best + alpha * d, lower))
            if err < tol:
                f_t = float(objective(trial[None])[0])
                if f_t < best_f - 1e-12 * max(1.0, abs(best_f)):
                    best, best_err, best_f, r, jac = trial, err, f_t, r_t, jac_t
                    moved = True
                    break
        if not moved:
            break
    return best, best_err


# ---------------------------------------------------------------------------
def segment_duration(field: Array, displacement: float, options: PlanOptions) -> float:
    """Duration of a polynomial-scaled segment from the peak-speed limits.

    Parameters
    ----------
    field : (6,) array
        The segment's unit twist.
    displacement : float
        S.
    options : PlanOptions
        The scaling and the speed limits.

    Returns
    -------
    float
        s.
    """
    from .scaling import _PEAKS

    kind = options.scaling if isinstance(options.scaling, str) else "cubic"
    v_peak = _PEAKS.get(kind, _PEAKS["cubic"])[0]
    lin = float(np.linalg.norm(field[:3])) * displacement
    ang = float(np.linalg.norm(field[3:])) * displacement
    return max(v_peak * lin / options.max_speed, v_peak * ang / options.max_angular_speed,
               MIN_SEGMENT_DURATION)


def build_trajectory(start: tuple[Array, Array], steps: Sequence[tuple[Array, str]],
                     options: PlanOptions) -> Trajectory:
    """Segments from displacement twists with the options' scaling.

    Parameters
    ----------
    start : tuple of arrays
        (R, b) start pose.
    steps : sequence of tuple
        (ξ_i (6,), component name) per segment.
    options : PlanOptions
        The scaling and the speed limits.

    Returns
    -------
    Trajectory
        The timed chain.
    """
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
class Chain:
    """A solved chain in parametrised form: ``families[i].xi(p[split_i])`` is the
    displacement twist of segment i.  Kept so that a plan can be re-solved from it
    (warm start) when its target moves (:mod:`geoauv.mission.refine`)."""

    families: tuple[Parametrised, ...]
    p: Array

    def twists(self) -> list[Array]:
        """The chain's displacement twists.

        Returns
        -------
        list of (6,) ndarray
            ξ_i(p), one per family.
        """
        return chain_twists(self.families, self.p)

    def steps(self) -> list[tuple[Array, str]]:
        """The chain's segments as :func:`build_trajectory` takes them.

        Returns
        -------
        list of tuple
            (ξ_i, component name).
        """
        return [(x, f.name) for x, f in zip(self.twists(), self.families, strict=True)]


class Feasibility:
    """``status`` and ``ok`` (docs/conventions.md) of a result that says whether a chain
    reaches the goal by its ``feasible`` flag."""

    feasible: bool

    @property
    def status(self) -> str:
        """"success" when a chain reaches the goal, else "infeasible"."""
        return "success" if self.feasible else "infeasible"

    @property
    def ok(self) -> bool:
        """Whether a chain reaches the goal (:attr:`feasible`)."""
        return self.feasible


@dataclass(frozen=True)
class PlanResult(Feasibility):
    """Outcome of :func:`search_chains`.

    feasible : a chain reaching the goal was found (``status`` "success", else
    "infeasible"; ``ok`` the same as ``feasible``).  reason : why not, otherwise.
    trajectory : the best chain (None when infeasible).  alternatives : other chains,
    best first.  chains : the parametrised chains of trajectory and alternatives, same
    order.  final_pose_error : ‖log(g_f⁻¹ g_end)‖ of the best chain.
    sequences_tried : sequences of components solved (the search's work).
    cut_by_time : the optional ``time_limit`` stopped the search early.
    search_time : s of wall time (for information only; never part of a plan's JSON).
    closure_rank : dimension of the Lie closure of the decoupling fields; missing : the
    directions it misses.  costs : ranking cost of each solution.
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
    chains: tuple[Chain, ...] = field(default_factory=tuple)
    cut_by_time: bool = False


def end_map_rank(chain: Chain, start: tuple[Array, Array], goal: tuple[Array, Array]
                 ) -> int:
    """The rank of ∂(end pose)/∂p of a chain at its coefficients: in how many directions
    its end can be moved by re-solving it (6: any nearby target).

    Parameters
    ----------
    chain : Chain
        The chain.
    start, goal : tuple of arrays
        (R, b) poses (the goal only sets where the residual is measured).

    Returns
    -------
    int
        0 … 6.
    """
    if not chain.families:
        return 0
    _, jac = residual_and_jacobian(list(chain.families), chain.p, goal, start)
    sv = np.linalg.svd(jac[:6], compute_uv=False)
    return int(np.sum(sv > 1e-6 * max(1e-300, float(sv[0]))))


def repeatable_family(family: Parametrised) -> bool:
    """Whether two consecutive segments of one family can do what one cannot: true for the
    drag-aware free family and for families whose span does not commute (two rotations in
    the roll–pitch plane make a yaw; two heaves are one heave).

    Parameters
    ----------
    family : Parametrised
        The family.

    Returns
    -------
    bool
        True when it may follow itself in a chain.
    """
    if family.repeatable:
        return True
    if family.dim < 2:
        return False
    return lie_closure(family.span).shape[1] > family.span.shape[1]


def search_chains(
    decoupling: DecouplingResult,
    start: tuple[Array, Array],
    goal: tuple[Array, Array],
    options: PlanOptions = PlanOptions(),
    *,
    cost: Callable[[Trajectory], float] | None = None,
    limits: PathLimits | None = None,
    drift: DriftModel | None = None,
) -> PlanResult:
    """Search chains of kinematic motions from ``start`` to ``goal`` (see module doc).

    The work is bounded by ``options.max_chains``, ``n_seeds`` and ``max_iterations``;
    ``options.time_limit`` optionally caps the wall time (then ``cut_by_time`` says
    whether it did).

    Parameters
    ----------
    decoupling : DecouplingResult
        The decoupling analysis of the inputs.
    start, goal : tuple of arrays
        (R, b) poses.
    options : PlanOptions
        Search bounds, scaling and limits.
    cost : Callable, optional
        Trajectory → ranking cost, used unless ``options.rank_by`` is "time"
        (default the duration).
    limits : PathLimits, optional
        The open-loop path limits (stability, depth) every accepted chain meets; None
        accepts any path.
    drift : DriftModel, optional
        With it each solution slides along its solution set toward a chain whose dropped
        potential wrench cancels out (:func:`refine_min_norm`).

    Returns
    -------
    PlanResult
        The best chain and the alternatives, ``status`` "infeasible" when none is found.
    """
    t_start = time.perf_counter()
    deadline = None if options.time_limit is None else t_start + options.time_limit

    def out_of_time() -> bool:
        return deadline is not None and time.perf_counter() > deadline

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
    repeat = [repeatable_family(f) for f in families]
    # coefficients a family really frees: its own less the condition residuals it carries
    free_dims = [f.dim - (0 if f.condition is None else f.condition.annihilator_t.shape[0])
                 for f in families]
    delta = log_error(start[0], start[1], goal[0], goal[1])  # log(g0⁻¹ g_f)
    # seeds: a family's coefficients are drawn at the size of what it must do — its
    # rotational part about half a radian (well inside the stability limit), its
    # translational part the distance to the goal
    travel = max(1.0, float(np.linalg.norm(goal[1] - start[1])))
    family_scale = {}
    for f in families:
        rot = float(np.linalg.norm(f.span[3:])) / max(1e-12, float(np.linalg.norm(f.span)))
        family_scale[f.name] = rot * 0.5 + (1.0 - rot) * travel
    # reachability from the decoupling components themselves (the free family spans the
    # whole input distribution, a superset of the decoupling fields)
    all_spans = [c.span for c in decoupling.components]
    closure = lie_closure(np.hstack(all_spans)) if all_spans else np.zeros((6, 0))
    missing = complement_text(closure, AXIS_NAMES)
    if float(np.linalg.norm(delta)) < options.tol:
        traj = Trajectory(np.asarray(start[0], float), np.asarray(start[1], float), ())
        return PlanResult(True, "", traj, (), float(np.linalg.norm(delta)), 0,
                          time.perf_counter() - t_start, closure.shape[1], missing, (0.0,),
                          (Chain((), np.zeros(0)),))
    if not families:
        return PlanResult(False, "the input set has no decoupling vector fields (no "
                          "kinematic motion is possible)", None, (), float("inf"), 0,
                          time.perf_counter() - t_start, 0, "all")
    if not span_contains(closure, delta, tol=1e-7):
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

    solutions: list[tuple[float, Trajectory, float, Chain]] = []
    max_turn = float(np.radians(options.max_segment_rotation_deg))
    seen: set[tuple[float, ...]] = set()
    tried = 0
    best_err = float("inf")
    found_at: int | None = None
    cut = False
    exhausted = False
    for length in range(1, options.max_segments + 1):
        if found_at is not None and (length > found_at + 1 or len(solutions) >= 2):
            break
        # the sequences of this length, in order, generated only as far as the work bound
        # reaches (the rest would be cut anyway); closures are computed per subset, once
        room = options.max_chains - tried
        seqs: list[tuple[int, ...]] = []
        closure_ok: dict[frozenset[int], bool] = {}
        for seq in itertools.product(range(len(families)), repeat=length):
            if any(a == b and not repeat[a] for a, b in zip(seq[:-1], seq[1:], strict=False)):
                continue
            if options.full_rank and sum(free_dims[i] for i in seq) < 6:
                continue                  # too few free coefficients to move the end in 6 ways
            members = frozenset(seq)
            if members not in closure_ok:
                closure_ok[members] = span_contains(subset_closure(members), delta, tol=1e-7)
            if not closure_ok[members]:
                continue
            if len(seqs) == room:
                exhausted = True
                break
            seqs.append(seq)
        tried += len(seqs)
        n_seeds = [options.n_seeds if sum(families[i].dim for i in seq)
                   >= subset_closure(frozenset(seq)).shape[1] else 2 for seq in seqs]
        solved: set[int] = set()
        poses = _pose_args(start, goal)
        for idx, seq in enumerate(seqs):
            fams = [families[i] for i in seq]
            n_par = sum(f.dim for f in fams)
            scales = np.concatenate([np.full(f.dim, family_scale[f.name]) for f in fams])
            packed, lower = None, None        # packed at the first start (once per sequence)
            for k_seed in range(n_seeds[idx]):
                if idx in solved:
                    break
                if out_of_time():
                    cut = True
                    break
                spread = (0.3, 0.8, 1.5)[k_seed % 3]
                p0 = rng.normal(size=n_par) * spread * scales / np.sqrt(length)
                if packed is None or lower is None:
                    packed, lower = _pack(fams, limits), _lower(fams)
                p, err = _solve_packed(packed, lower, poses, p0, options.tol,
                                       options.max_iterations)
                best_err = min(best_err, err)
                if not err < options.tol:
                    continue

                def acceptable(ch: Chain) -> bool:
                    """Every segment decoupling as travelled (sign-restricted pieces: the
                    right orthant) — checked directly, not by construction — and the
                    path within its limits between the search's samples too (the cheap
                    turn bound first)."""
                    twists = ch.twists()
                    return (all(np.linalg.norm(x[3:]) <= max_turn for x in twists)
                            and all(np.linalg.norm(x) < 1e-12 or decoupling.is_decoupling(
                                x / np.linalg.norm(x), tol=1e-7) for x in twists)
                            and (limits is None or limits.accepts(start, twists))
                            and (not options.full_rank
                                 or end_map_rank(ch, start, goal) == 6))

                chain = Chain(tuple(fams), p)
                if not acceptable(chain) and limits is not None and limits.active:
                    # solved at the search's few samples per segment but refused between
                    # them: solved once more from there with the path held at
                    # RESOLVE_SAMPLES poses per segment
                    dense = replace(limits, samples=max(limits.samples, RESOLVE_SAMPLES))
                    p, err = solve_chain(fams, start, goal, p, tol=options.tol,
                                         max_iter=options.max_iterations, limits=dense)
                    chain = Chain(tuple(fams), p)
                    if not err < options.tol:
                        continue
                if not acceptable(chain):
                    continue
                if n_par > 1:
                    q, err_q = refine_min_norm(fams, start, goal, p, tol=options.tol,
                                               limits=limits, drift=drift, iterations=15)
                    better = Chain(tuple(fams), q)
                    if err_q < options.tol and acceptable(better):
                        chain, err = better, err_q
                steps = chain.steps()
                traj = build_trajectory(start, steps, options)
                key = tuple(np.round(np.concatenate([s[0] for s in steps]), 6))
                if key in seen:
                    continue
                seen.add(key)
                solved.add(idx)
                c = traj.duration if cost is None or options.rank_by == "time" else cost(traj)
                solutions.append((c, traj, err, chain))
                found_at = length if found_at is None else found_at
            if cut or len(solutions) >= options.n_solutions:
                break
        if len(solutions) >= options.n_solutions or cut or exhausted:
            break
    elapsed = time.perf_counter() - t_start
    if not solutions:
        if cut:
            why = f"the time limit of {options.time_limit:g} s cut the search"
        elif exhausted:
            why = f"the search tried its {options.max_chains} sequences (max_chains)"
        else:
            why = "every sequence was tried"
        limits_text = ""
        if limits is not None and limits.active:
            limits_text = (" that stays stable open loop and below the surface"
                           if limits.min_margin is not None and limits.min_depth is not None
                           else " within the path limits")
        return PlanResult(False, f"no chain of at most {options.max_segments} kinematic "
                          f"motions{limits_text} reached the goal: {why} (best residual "
                          f"{best_err:.3g}, SE(3) log norm); the goal lies in the reachable "
                          "directions, so a longer search may succeed", None, (), best_err, tried,
                          elapsed, closure.shape[1], missing, cut_by_time=cut)
    solutions.sort(key=lambda s: s[0])
    best = solutions[0]
    return PlanResult(True, "", best[1], tuple(s[1] for s in solutions[1:]), best[2], tried,
                      elapsed, closure.shape[1], missing, tuple(s[0] for s in solutions),
                      tuple(s[3] for s in solutions), cut_by_time=cut)
