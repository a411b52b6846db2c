"""Direct trajectory optimisation on the full model (CasADi + IPOPT).

The one direct transcription of the package: ``benchmarks/bench_direct.py`` compares
geoauv's planner with it, and :mod:`geoauv.mission.polish` uses it twice — to polish a
refined geometric plan (its flight as the warm start) and, when no geometric chain
arrives, as the fallback from the SE(3) geodesic.  It needs the optional extra
``geoauv[optimal]`` (CasADi, which ships IPOPT).

**The model** (:func:`casadi_model`) is geoauv's own dynamics rebuilt symbolically from
the same parameter arrays (:class:`~geoauv.dynamics.parameters.ModelParameters`): the
metric G = M_RB + M_A (seed Eqs. 2.43, 2.45), the Kirchhoff term ad_ξᵀ G ξ (Eqs.
2.41–2.42), linear and quadratic damping, the restoring wrench with CG ≠ CB (Eqs.
2.34–2.35) and the working thrusters' columns of B:
G ξ̇ = ad_ξᵀ G ξ − D_L ξ − D_Q(ξ) + w_rest(R) + B_w u (Eqs. 2.36–2.38), with ḃ = R ν and
q̇ = ½ q ⊗ (0, Ω) (Eqs. 2.39–2.40).  ``tests/test_direct_model.py`` pins it to
:func:`geoauv.dynamics.body_acceleration` to 1e-10.  Speed-dependent drag tables and a
current are refused (the symbolic model has neither).

**The problem** (:func:`solve_direct`): multiple shooting with N intervals of length
T/N, each integrated by M RK4 steps, state x = (b, q, ξ) (position, unit quaternion
(w, x, y, z) body → earth, renormalised after each interval; body twist), the working
thrusters' forces u_k ∈ [lo, hi] held on each interval, from rest at the start to rest
at the goal:

* objective "time": min T + w_u (T/N) Σ‖u_k‖² over a free T ∈ [t_min, t_max] (w_u =
  1e-5 s per N²·s picks one of the many minimum-time controls of redundant thrusters);
* objective "effort": min (T/N) Σ‖u_k‖² (∫u² dt) at the given T;

subject to x_{k+1} = Φ(x_k, u_k), b_N = b_goal, ξ_N = 0, the vector part of
q̄_goal ⊗ q_N zero and q_goal · q_N ≥ 0, z_k ≥ ``min_depth`` at every node (NED: below
the surface) and |ξ_k,i| ≤ ``speed_bound`` (keeps IPOPT out of the model's blow-ups).

**Scaling.** IPOPT sees O(1) unknowns: each thruster's force divided by its largest
magnitude, T by its initial guess, positions by the goal distance (at least 1 m),
twists by the speed bound; the objective is divided by its value at the guess's scale.
The shooting defects are scaled like the states.

**Initial guesses.** :func:`geodesic_guess` is the standard one, and knows nothing of
geoauv's planner: poses along the SE(3) geodesic g0 · exp(s(t) log(g0⁻¹ g1)) with a cubic
rest-to-rest s, the matching body twists ṡ ξ, and at each interval the least-squares
thrust of the working thrusters for the wrench the full model needs there
(:func:`geoauv.dynamics.inverse_dynamics`), clipped to the limits; its T₀ is
4 s + 2 s/m · distance + 2 s/rad · angle.  :class:`DirectGuess` takes any other
(a geometric plan's flight, :mod:`geoauv.mission.polish`).

**Bounded by work.** IPOPT stops after ``max_iter`` iterations; no wall-clock limit
enters, so the same problem gives the same answer under any load.  The answer is
IPOPT's return status and iteration count beside the solution: a caller judges it by
flying it (:mod:`geoauv.mission.polish`, the benchmark), never by the status alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._optional import require
from ..dynamics.equations import inverse_dynamics, parameters_of
from ..errors import InputError
from ..geometry import se3
from ..geometry.rotations import quaternion_from_rotation
from ..geometry.so3 import log_so3

__all__ = ["DirectGuess", "DirectOptions", "DirectSolution", "OBJECTIVES", "casadi_model",
           "default_duration",
           "geodesic_guess", "quat_rotation", "solve_direct"]

Array = NDArray[np.float64]

#: what the direct method minimises: motion time, or ∫u² dt at a given time
OBJECTIVES = ("time", "effort")

#: IPOPT return statuses that count as converged (the answer is still flown before use)
_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: IPOPT return statuses that are a proof (locally) that no solution exists
_INFEASIBLE = ("Infeasible_Problem_Detected",)


def _casadi(feature: str = "the direct trajectory optimisation") -> Any:
    return require("casadi", feature, "optimal")


@dataclass(frozen=True)
class DirectOptions:
    """The direct problem's settings (module doc).

    intervals : N shooting intervals.  substeps : RK4 steps per interval.
    objective : "time" or "effort".  duration : s, the fixed T of "effort" (required
    there; with "time" it is ignored and T is free).  t_min, t_max : s, bounds of the
    free T.  effort_weight : w_u, s per N²·s.  speed_bound : m/s and rad/s, every twist
    component at the nodes.  min_depth : m (NED z) every node stays below, None for no
    bound.  max_iter : IPOPT iterations.  tol : IPOPT's tolerance (and the constraint
    violation tolerance).  warm : the guess is (nearly) a solution already (a geometric
    plan's flight): IPOPT starts with a small barrier parameter (1e-4) and keeps the
    guess within 1e-6 of its bounds instead of pushing it into their interior.
    """

    intervals: int = 40
    substeps: int = 3
    objective: str = "time"
    duration: float | None = None
    t_min: float = 0.2
    t_max: float = 60.0
    effort_weight: float = 1e-5
    speed_bound: float = 3.0
    min_depth: float | None = 0.0
    max_iter: int = 3000
    tol: float = 1e-8
    warm: bool = False

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise InputError(f"direct: objective: expected one of {', '.join(OBJECTIVES)}, "
                             f"found {self.objective!r}")
        for name in ("intervals", "substeps", "max_iter"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"direct: {name}: expected a positive integer, found "
                                 f"{value!r}")
        if self.objective == "effort" and not (
                self.duration is not None and math.isfinite(self.duration)
                and self.duration > 0):
            raise InputError(f"direct: duration: expected a positive time (s) for the "
                             f"'effort' objective, found {self.duration!r}")
        if not 0 < self.t_min < self.t_max or not math.isfinite(self.t_max):
            raise InputError(f"direct: t_min, t_max: expected 0 < t_min < t_max, found "
                             f"{self.t_min!r}, {self.t_max!r}")

    def to_json(self) -> dict[str, Any]:
        """The settings as JSON-ready values.

        Returns
        -------
        dict
            Every field.
        """
        return {"intervals": self.intervals, "substeps": self.substeps,
                "objective": self.objective, "duration": self.duration,
                "t_min": self.t_min, "t_max": self.t_max,
                "effort_weight": self.effort_weight, "speed_bound": self.speed_bound,
                "min_depth": self.min_depth, "max_iter": self.max_iter, "tol": self.tol,
                "warm": self.warm}


@dataclass(frozen=True)
class DirectGuess:
    """An initial guess: duration T (s), states (13, N + 1) at the nodes t_k = k T / N
    (b, q, ξ as in the module doc), forces (k, N) of the working thrusters on each
    interval (N), and where it came from (``source``, for reports)."""

    duration: float
    states: Array
    forces: Array
    source: str

    @property
    def intervals(self) -> int:
        """N, the number of shooting intervals."""
        return int(self.forces.shape[1])


@dataclass(frozen=True)
class DirectSolution:
    """What IPOPT returned for a direct problem.

    status : "success" (IPOPT converged: ``return_status`` Solve_Succeeded or
    Solved_To_Acceptable_Level), "infeasible" (IPOPT detected an infeasible problem) or
    "not_converged" (any other return: iteration cap, restoration failure, invalid
    number…); ``ok`` is ``status == "success"``.  return_status, iterations : IPOPT's.
    duration : s, T.  times : (N,) s, the interval starts.  forces : (N, n) N, every
    thruster (failed ones zero), held on each interval.  states : (13, N + 1), the nodes.
    objective : the objective's value (unscaled).  guess : the guess's source.
    options : the settings.  Values are IPOPT's last iterate even when not converged.
    """

    status: str
    return_status: str
    iterations: int
    duration: float
    times: Array
    forces: Array
    states: Array
    objective: float
    guess: str
    options: DirectOptions = field(default_factory=DirectOptions)

    @property
    def ok(self) -> bool:
        """Whether IPOPT converged (``status == "success"``)."""
        return self.status == "success"

    @property
    def rotations(self) -> Array:
        """(N + 1, 3, 3) the nodes' rotations (body → earth)."""
        from ..geometry.rotations import rotation_from_quaternion

        return np.asarray(rotation_from_quaternion(self.states[3:7].T), dtype=float)

    @property
    def positions(self) -> Array:
        """(N + 1, 3) m, the nodes' positions."""
        return np.asarray(self.states[0:3].T, dtype=float)

    @property
    def node_times(self) -> Array:
        """(N + 1,) s, the node times k T / N."""
        n = self.times.size
        return np.linspace(0.0, self.duration, n + 1)

    def to_json(self) -> dict[str, Any]:
        """The solution's figures as JSON-ready values (no arrays).

        Returns
        -------
        dict
            status, ok, return_status, iterations, duration, objective, guess, options.
        """
        return {"status": self.status, "ok": self.ok, "return_status": self.return_status,
                "iterations": self.iterations, "duration": self.duration,
                "objective": self.objective, "guess": self.guess,
                "options": self.options.to_json()}


# ------------------------------------------------------------------------------ model
def _constant_drag(params: Any) -> Array:
    """The quadratic drag coefficients (6,); speed tables must be constant (one value)."""
    for axis, (_, values) in params.drag_tables.items():
        if np.ptp(values) > 0.0:
            raise InputError(f"drag table of axis {axis + 1}: the direct model supports "
                             "constant coefficients only")
    return np.asarray(params.drag_coefficients(np.zeros(6)), dtype=float)


def quat_rotation(q: Any) -> Any:
    """R (3, 3) of the quaternion q / |q| (w, x, y, z), body → earth, in CasADi.

    Parameters
    ----------
    q : casadi SX or MX (4,)
        The quaternion (need not be unit).

    Returns
    -------
    casadi expression (3, 3)
        The rotation.
    """
    ca = _casadi()
    n2 = ca.dot(q, q)
    w, x, y, z = q[0], q[1], q[2], q[3]
    rows = [[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]]
    return ca.vertcat(*[ca.horzcat(*row) for row in rows]) / n2


def casadi_model(vehicle: Any, working: Sequence[int]) -> Any:
    """The full model as a CasADi Function f(x (13), u (k)) → ẋ (module doc).

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model (constant drag coefficients, no current).
    working : sequence of int
        0-based indices of the thrusters whose forces are the inputs u.

    Returns
    -------
    casadi.Function
        ``f(x, u)``: x = (b (3), q (4, scalar first, body → earth), ξ (6)); u the working
        thrusters' forces, N.

    Raises
    ------
    InputError
        The model has a current or a speed-dependent drag table.
    MissingDependencyError
        CasADi is not installed (``geoauv[optimal]``).
    """
    ca = _casadi()
    p = parameters_of(vehicle)
    if p.has_current:
        raise InputError("the direct model has no current: expected a model without "
                         "current")
    g = ca.DM(p.metric)
    ginv = ca.DM(p.metric_inv)
    d_lin = ca.DM(p.linear_damping)
    d_quad = ca.DM(_constant_drag(p))
    bw = ca.DM(p.thruster_matrix[:, list(working)])
    weight, buoy = float(p.weight), float(p.buoyancy)
    r_g, r_b = ca.DM(p.cg), ca.DM(p.cb)
    x = ca.SX.sym("x", 13)
    u = ca.SX.sym("u", len(working))
    q = x[3:7]
    xi = x[7:13]
    nu, om = xi[0:3], xi[3:6]
    rot = quat_rotation(q)
    mu = ca.mtimes(g, xi)
    pp, pi = mu[0:3], mu[3:6]
    coad = ca.vertcat(ca.cross(pp, om), ca.cross(pp, nu) + ca.cross(pi, om))
    down = rot[2, :].T  # Rᵀ e3
    rest = ca.vertcat((weight - buoy) * down,
                      ca.cross(r_g, weight * down) - ca.cross(r_b, buoy * down))
    drag = ca.mtimes(d_lin, xi) + d_quad * xi * ca.fabs(xi)
    xidot = ca.mtimes(ginv, coad - drag + rest + ca.mtimes(bw, u))
    bdot = ca.mtimes(rot, nu)
    qw, qv = q[0], q[1:4]
    qdot = 0.5 * ca.vertcat(-ca.dot(qv, om), qw * om + ca.cross(qv, om))
    return ca.Function("f", [x, u], [ca.vertcat(bdot, qdot, xidot)])


def _rk4(f: Any, x: Any, u: Any, h: Any, steps: int) -> Any:
    for _ in range(steps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


# ------------------------------------------------------------------------------ guess
def _quat(r: Array) -> Array:
    return np.asarray(quaternion_from_rotation(r), dtype=float)


def _pose_pair(pose: Any) -> tuple[Array, Array]:
    r, b = pose
    return np.asarray(r, dtype=float), np.asarray(b, dtype=float)


def default_duration(start: Any, goal: Any) -> float:
    """T₀ of the geodesic guess: 4 s + 2 s/m · distance + 2 s/rad · rotation angle.

    Parameters
    ----------
    start, goal : (R, b)
        Poses.

    Returns
    -------
    float
        s.
    """
    rs, bs = _pose_pair(start)
    rg, bg = _pose_pair(goal)
    dist = float(np.linalg.norm(bg - bs))
    ang = float(np.linalg.norm(log_so3(rs.T @ rg)))
    return 4.0 + 2.0 * dist + 2.0 * ang


def geodesic_guess(vehicle: Any, working: Sequence[int], start: Any, goal: Any, *,
                   intervals: int = 40, duration: float | None = None) -> DirectGuess:
    """The standard initial guess (module doc): the SE(3) geodesic with a cubic
    rest-to-rest time scaling, its twists, and least-squares thrust.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The model.
    working : sequence of int
        0-based indices of the working thrusters.
    start, goal : (R, b)
        Poses.
    intervals : int
        N.
    duration : float, optional
        T₀, s (default :func:`default_duration`).

    Returns
    -------
    DirectGuess
        The guess (source "SE(3) geodesic").
    """
    p = parameters_of(vehicle)
    rs, bs = _pose_pair(start)
    rg, bg = _pose_pair(goal)
    t_total = float(default_duration(start, goal) if duration is None else duration)
    r_rel, b_rel = se3.compose(*se3.inverse(rs, bs), rg, bg)
    xi = se3.log(r_rel, b_rel)
    n = int(intervals)
    tau = np.linspace(0.0, 1.0, n + 1)
    s = 3 * tau**2 - 2 * tau**3
    sdot = 6 * tau * (1 - tau) / t_total
    rr, bb = se3.exp(s[:, None] * xi)
    rot, pos = se3.compose(np.broadcast_to(rs, rr.shape), np.broadcast_to(bs, bb.shape),
                           rr, bb)
    quats = _quat(rot)
    # keep the quaternions on one hemisphere (continuous along the path)
    for k in range(1, n + 1):
        if float(quats[k] @ quats[k - 1]) < 0.0:
            quats[k] = -quats[k]
    states = np.vstack([pos.T, quats.T, (sdot[:, None] * xi).T])
    # least-squares thrust of the wrench the full model needs at each interval's middle
    mid = (np.arange(n) + 0.5) / n
    sm = 3 * mid**2 - 2 * mid**3
    smd = 6 * mid * (1 - mid) / t_total
    smdd = (6 - 12 * mid) / t_total**2
    rm, _ = se3.exp(sm[:, None] * xi)
    rmid = np.einsum("ij,njk->nik", rs, rm)
    wrench = inverse_dynamics(p, rmid, smd[:, None] * xi, smdd[:, None] * xi)
    bw = p.thruster_matrix[:, list(working)]
    u = np.linalg.lstsq(bw, wrench.T, rcond=None)[0]
    lo, hi = _limits(vehicle, working)
    u = np.clip(u, lo[:, None], hi[:, None])
    return DirectGuess(t_total, states, np.asarray(u, dtype=float), "SE(3) geodesic")


def _limits(vehicle: Any, working: Sequence[int]) -> tuple[Array, Array]:
    lo, hi = vehicle.thrust_limits
    idx = list(working)
    return np.asarray(lo, dtype=float)[idx], np.asarray(hi, dtype=float)[idx]


# ------------------------------------------------------------------------------ solve
def _status_of(return_status: str) -> str:
    if return_status in _CONVERGED:
        return "success"
    if return_status in _INFEASIBLE:
        return "infeasible"
    return "not_converged"


def solve_direct(vehicle: Any, working: Sequence[int], start: Any, goal: Any,
                 guess: DirectGuess | None = None,
                 options: DirectOptions | None = None) -> DirectSolution:
    """Solve the direct problem of the module doc with IPOPT.

    Parameters
    ----------
    vehicle : Vehicle
        The model (its thrust limits bound the forces).
    working : sequence of int
        0-based indices of the working thrusters (the others stay at zero).
    start, goal : (R, b)
        Poses: from rest at ``start`` to rest at ``goal``.
    guess : DirectGuess, optional
        The initial guess (default :func:`geodesic_guess`; its number of intervals
        must be ``options.intervals``).
    options : DirectOptions, optional
        The settings (default :class:`DirectOptions`).

    Returns
    -------
    DirectSolution
        IPOPT's answer, converged or not (``status``).

    Raises
    ------
    InputError
        A guess of the wrong shape, or a model the symbolic dynamics do not cover.
    MissingDependencyError
        CasADi is not installed (``geoauv[optimal]``).
    """
    ca = _casadi()
    opts = options or DirectOptions()
    working = [int(k) for k in working]
    n, m, k = opts.intervals, opts.substeps, len(working)
    if guess is None:
        guess = geodesic_guess(vehicle, working, start, goal, intervals=n,
                               duration=opts.duration if opts.objective == "effort" else None)
    if guess.states.shape != (13, n + 1) or guess.forces.shape != (k, n):
        raise InputError(f"direct: guess: expected states (13, {n + 1}) and forces ({k}, {n}),"
                         f" found {guess.states.shape} and {guess.forces.shape}")
    f = casadi_model(vehicle, working)
    rs, bs = _pose_pair(start)
    rg, bg = _pose_pair(goal)
    qs, qg = _quat(rs), _quat(rg)
    if float(qs @ qg) < 0.0:
        qg = -qg
    lo, hi = _limits(vehicle, working)
    # scales: O(1) unknowns for IPOPT
    length = max(1.0, float(np.linalg.norm(bg - bs)))
    sx = np.concatenate([np.full(3, length), np.ones(4), np.full(6, opts.speed_bound)])
    su = np.maximum(np.maximum(np.abs(lo), np.abs(hi)), 1e-9)
    fixed = opts.objective == "effort"
    t_ref = float(opts.duration) if fixed and opts.duration is not None else float(
        np.clip(guess.duration, opts.t_min, opts.t_max))

    # unknowns, scaled: X (13, N + 1), U (k, N), and τ = T / T_ref when T is free
    # (MX: the mapped shooting step stays one node, its derivatives generated once)
    xs_s = ca.MX.sym("X", 13, n + 1)
    us_s = ca.MX.sym("U", k, n)
    tau = None if fixed else ca.MX.sym("tau")
    xs = ca.diag(ca.DM(sx)) @ xs_s
    us = ca.diag(ca.DM(su)) @ us_s
    tf = ca.DM(t_ref) if tau is None else t_ref * tau
    h = tf / n / m
    xsym, usym, hsym = ca.SX.sym("x", 13), ca.SX.sym("u", k), ca.SX.sym("h")
    nxt = _rk4(f, xsym, usym, hsym, m)
    # the quaternion renormalised after each interval (RK4 does not keep |q| = 1)
    nxt = ca.vertcat(nxt[0:3], nxt[3:7] / ca.norm_2(nxt[3:7]), nxt[7:13])
    step = ca.Function("step", [xsym, usym, hsym], [nxt]).map(n)
    defect = ca.diag(ca.DM(1.0 / sx)) @ (step(xs[:, :n], us, ca.repmat(h, 1, n))
                                         - xs[:, 1:])
    qn = xs_s[3:7, n]
    # vector part of conj(q_goal) ⊗ q_N (zero: same attitude), and the same hemisphere
    gw, gv = float(qg[0]), ca.DM(qg[1:])
    attitude = gw * qn[1:4] - qn[0] * gv - ca.cross(gv, qn[1:4])
    g = ca.vertcat(ca.vec(defect), attitude, ca.dot(ca.DM(qg), qn))
    lbg = np.concatenate([np.zeros(13 * n + 3), [0.0]])
    ubg = np.concatenate([np.zeros(13 * n + 3), [np.inf]])
    # simple bounds are bounds of the unknowns (not constraints): the start and the
    # goal's position and rest fixed, the quaternions in [-1, 1], the twists within the
    # speed bound, the depth, the forces within the limits, T within [t_min, t_max]
    x_lo = np.empty((13, n + 1))
    x_hi = np.empty((13, n + 1))
    x_lo[0:3], x_hi[0:3] = -np.inf, np.inf
    if opts.min_depth is not None:
        x_lo[2] = float(opts.min_depth) / length
    x_lo[3:13], x_hi[3:13] = -1.0, 1.0
    x_lo[:, 0] = x_hi[:, 0] = np.concatenate([bs, qs, np.zeros(6)]) / sx
    x_lo[0:3, n] = x_hi[0:3, n] = bg / length
    x_lo[7:13, n] = x_hi[7:13, n] = 0.0
    u_lo = np.repeat((lo / su)[:, None], n, axis=1)
    u_hi = np.repeat((hi / su)[:, None], n, axis=1)
    unknowns = [ca.vec(xs_s), ca.vec(us_s)]
    bounds_lo = [x_lo.ravel(order="F"), u_lo.ravel(order="F")]
    bounds_hi = [x_hi.ravel(order="F"), u_hi.ravel(order="F")]
    start_at = [(guess.states / sx[:, None]).ravel(order="F"),
                (np.clip(guess.forces, lo[:, None], hi[:, None]) / su[:, None]).ravel(
                    order="F")]
    if tau is not None:
        unknowns.append(tau)
        bounds_lo.append(np.array([opts.t_min / t_ref]))
        bounds_hi.append(np.array([opts.t_max / t_ref]))
        start_at.append(np.array([float(np.clip(guess.duration, opts.t_min, opts.t_max))
                                  / t_ref]))
    w = ca.vertcat(*unknowns)
    effort = tf / n * ca.sumsqr(us)
    full_scale = t_ref * float(np.sum(su**2))           # ∫u² at full thrust over T₀
    objective = effort if fixed else tf + opts.effort_weight * effort
    scaled = effort / full_scale if fixed else objective / t_ref
    ipopt = {"max_iter": int(opts.max_iter), "print_level": 0, "sb": "yes",
             "tol": opts.tol, "acceptable_tol": 1e-6, "constr_viol_tol": opts.tol}
    if opts.warm:
        # a guess that is (nearly) a solution already: start the barrier small and do
        # not push the guess far into the interior of its bounds
        ipopt.update({"mu_init": 1e-4, "bound_push": 1e-6, "bound_frac": 1e-6,
                      "slack_bound_push": 1e-6, "slack_bound_frac": 1e-6})
    solver = ca.nlpsol("direct", "ipopt", {"x": w, "f": scaled, "g": g},
                       {"print_time": False, "show_eval_warnings": False,
                        "error_on_fail": False, "ipopt": ipopt})
    res = solver(x0=np.concatenate(start_at), lbx=np.concatenate(bounds_lo),
                 ubx=np.concatenate(bounds_hi), lbg=lbg, ubg=ubg)
    stats = solver.stats()
    wopt = np.asarray(res["x"], dtype=float).ravel()
    value_of = ca.Function("value", [w], [objective, xs, us, tf])
    obj_v, xs_v, us_v, tf_v = value_of(wopt)
    ret = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", 0))
    duration = float(tf_v)
    states = np.asarray(xs_v, dtype=float).reshape(13, n + 1)
    u = np.asarray(us_v, dtype=float).reshape(k, n)
    forces = np.zeros((n, vehicle.n_thrusters))
    forces[:, working] = u.T
    value = float(obj_v)
    status = _status_of(ret)
    if status == "success" and not (math.isfinite(duration) and duration > 0
                                    and np.all(np.isfinite(states))):
        status = "not_converged"
    times = np.asarray(np.arange(n) * (duration / n) if math.isfinite(duration)
                       else np.zeros(n), dtype=float)
    return DirectSolution(status, ret, iters, duration, times, forces, states, value,
                          guess.source, opts)
