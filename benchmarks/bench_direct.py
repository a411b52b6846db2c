"""Benchmark: geoauv's planner against a direct trajectory optimisation (CasADi + IPOPT).

The same goals are solved two ways and both answers are flown on geoauv's own
simulator (:func:`geoauv.simulation.simulate`, RKMK4) from rest:

* **geoauv**: :func:`geoauv_solve` — the mission pipeline: the automatic planner with
  time-optimal scalings (``planner.scaling = "time-optimal"``, potential "in-span"),
  the allocated sample-and-hold thruster schedule (``mission_schedule``) and the
  simulation.  It is one function so the mission package can replace it.
* **direct**: :func:`direct_solve` — what many engineers would write instead: multiple
  shooting on the full model, the working thrusters' forces as piecewise-constant
  controls within their limits, free final time.

Direct problem (multiple shooting, N = 40 intervals of length T/N, each integrated by
M = 3 RK4 steps, T ≤ 60 s): state x = (b, q, ξ) — position (NED, m), unit quaternion
(w, x, y, z) body → earth, body twist (ν, Ω); controls u_k ∈ [lo, hi] (the working
thrusters' forces, N) held on each interval;

.. math::

    \\min_{T, x_k, u_k} \\; T + w_u \\frac{T}{N} \\sum_k \\lVert u_k \\rVert^2
    \\quad \\text{s.t.} \\quad x_{k+1} = \\Phi_{T/N}(x_k, u_k),\\; x_0 = x_{start},\\;
    b_N = b_{goal},\\; \\xi_N = 0,\\; \\operatorname{vec}(\\bar q_{goal} q_N) = 0,\\;
    q_{goal} \\cdot q_N \\ge 0,\\; b_{z,k} \\ge 0,\\; |\\xi_{k,i}| \\le 3,

i.e. minimum time — the same aim as geoauv's time-optimal scalings — with a small
effort term (w_u = 1e-5 s per N²·s: about 1 % of T at full thrust) that picks one of
the many minimum-time controls of a vehicle with redundant thrusters.  Rest to rest,
below the surface (z ≥ 0 at every node); Φ renormalises the quaternion after each
interval, and every twist component is bounded by 3 m/s or rad/s at the nodes (it keeps
IPOPT away from the model's blow-ups; no goal here needs more).  The initial guess
knows nothing of geoauv: a straight line in position, a normalised linear blend of the
quaternions, zero twist and zero thrust, T₀ = 4 s + 2 s/m · distance + 2 s/rad · angle.
IPOPT is capped at ``max_iter`` iterations.

The model is built with CasADi from geoauv's own parameter arrays
(:class:`geoauv.dynamics.parameters.ModelParameters`: metric G = M_RB + M_A, Kirchhoff
term ad_ξᵀ G ξ, linear and quadratic damping, restoring wrench with CG ≠ CB, thruster
matrix; seed Eqs. 2.34–2.43); ``tests/test_direct_model.py`` checks it against
:func:`geoauv.dynamics.body_acceleration` to 1e-10.

A goal counts as reached when the *flown* end pose (the schedule simulated by geoauv)
is within 0.1 m and 2° of the goal, and the flown path stays below the surface.
Motion time is the planned duration, ∫u² the thrust-squared integral of the flown
(clipped) schedule over that time, compute time the wall time of planning (for geoauv
including allocation and discretisation; not the check simulation).

Run: python benchmarks/bench_direct.py [--quick] [--goals N] [--json]
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from geoauv import load_vehicle
from geoauv.dynamics.equations import parameters_of
from geoauv.geometry.rotations import (
    quaternion_from_rotation,
    rotation_from_euler,
)
from geoauv.geometry.so3 import log_so3
from geoauv.simulation import simulate, thruster_input

POSITION_TOL = 0.1  # m
ATTITUDE_TOL_DEG = 2.0
EFFORT_WEIGHT = 1e-5  # s per N²·s
SPEED_BOUND = 3.0  # m/s and rad/s, every twist component at the shooting nodes
T_MAX = 60.0  # s, upper bound of the free final time (keeps the RK4 steps stable)
SEED = 10


# =====================================================================================
# goals
# =====================================================================================
@dataclass(frozen=True)
class Case:
    """One benchmark goal: vehicle preset, failed thrusters (1-based) or axes, start
    and goal as (x, y, z m, roll, pitch, yaw deg)."""

    vehicle: str
    label: str
    axes: tuple[int, ...] | None
    failed: tuple[int, ...] | None
    start: tuple[float, ...]
    goal: tuple[float, ...]


def _goal(rng: np.random.Generator) -> tuple[float, ...]:
    x, y = rng.uniform(-4.0, 4.0, size=2)
    z = rng.uniform(0.5, 6.0)
    roll, pitch = rng.uniform(-60.0, 60.0, size=2)
    yaw = rng.uniform(-180.0, 180.0)
    return tuple(float(v) for v in (x, y, z, roll, pitch, yaw))


def cases(n_odin: int = 20, n_rov: int = 20, seed: int = SEED) -> list[Case]:
    """The goals of issue 10: ODIN with axes {3,4,5}; the BlueROV2 Heavy with random
    single and double thruster failures (half each); start at rest 2 m deep."""
    rng = np.random.default_rng(seed)
    start = (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)
    out = [Case("odin", "ODIN {3,4,5}", (3, 4, 5), None, start, _goal(rng))
           for _ in range(n_odin)]
    for k in range(n_rov):
        count = 1 if k < (n_rov + 1) // 2 else 2
        failed = tuple(sorted(int(i) for i in rng.choice(np.arange(1, 9), count,
                                                         replace=False)))
        out.append(Case("bluerov2-heavy", f"BlueROV2 failed {failed}", None, failed, start,
                        _goal(rng)))
    return out


def _pose(values: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    r = rotation_from_euler(*np.radians(values[3:]))
    return np.asarray(r), np.asarray(values[:3], dtype=float)


def _working(vehicle: Any, case: Case) -> list[int]:
    from geoauv.analysis import input_set

    iset = (input_set(vehicle, axes=list(case.axes)) if case.axes is not None else
            input_set(vehicle, failed=list(case.failed or ())))
    return list(iset.working_thrusters(vehicle.thruster_matrix))


# =====================================================================================
# outcome, flown on geoauv's simulator
# =====================================================================================
@dataclass(frozen=True)
class Outcome:
    """What one method did for one goal."""

    solved: bool  # the method returned an answer (planner feasible / IPOPT converged)
    reached: bool  # flown end pose within the tolerances, below the surface
    motion_time: float  # s (nan when nothing was returned)
    effort: float  # ∫ Σ u² dt, N²·s
    compute_time: float  # s
    position_error: float  # m, flown
    attitude_error_deg: float  # flown
    min_depth: float  # m, flown (z ≥ 0 is below the surface)
    note: str = ""


def fly(vehicle: Any, case: Case, times: np.ndarray, forces: np.ndarray, duration: float,
        dt: float = 0.01) -> tuple[float, float, float, float]:
    """Simulate a piecewise-constant schedule (forces (k, n) from times (k,)) from rest
    at the start; (position error m, attitude error deg, min depth m, ∫u² N²·s)."""
    from geoauv.actuation import thrust_squared_integral

    lo, hi = vehicle.thrust_limits
    ctl = thruster_input(vehicle.thruster_matrix, forces, times, limits=(lo, hi))
    run = simulate(vehicle, duration, ctl, initial_pose=_pose(case.start), dt=dt)
    rg, bg = _pose(case.goal)
    pos = float(np.linalg.norm(run.positions[-1] - bg))
    att = float(np.degrees(np.linalg.norm(log_so3(rg.T @ run.rotations[-1]))))
    effort = thrust_squared_integral(times, np.clip(forces, lo, hi), hold=True,
                                     end=duration)[1]
    ok = run.status == "success"
    return (pos if ok else math.inf, att if ok else math.inf,
            float(np.min(run.positions[:, 2])), float(effort))


def _outcome(vehicle: Any, case: Case, solved: bool, times: np.ndarray, forces: np.ndarray,
             duration: float, compute: float, note: str = "") -> Outcome:
    pos, att, depth, effort = fly(vehicle, case, times, forces, duration)
    reached = pos <= POSITION_TOL and att <= ATTITUDE_TOL_DEG and depth >= 0.0
    return Outcome(solved, bool(solved and reached), duration, effort, compute, pos, att,
                   depth, note)


def _failed(compute: float, note: str) -> Outcome:
    nan = float("nan")
    return Outcome(False, False, nan, nan, compute, nan, nan, nan, note)


# =====================================================================================
# geoauv's side (one function: the mission pipeline may replace it)
# =====================================================================================
def geoauv_solve(case: Case) -> Outcome:
    """Plan with geoauv (time-optimal scalings), refine the chain against its flown
    execution (:func:`geoauv.mission.plan_mission`), build the schedule ``geoauv run``
    flies, fly it."""
    from geoauv.mission import mission_from_dict, mission_schedule, plan_mission

    inputs = ({"axes": list(case.axes)} if case.axes is not None else
              {"failed": list(case.failed or ())})
    data = {
        "mission": {"name": case.label, "vehicle": case.vehicle},
        "inputs": inputs,
        "start": {"position": list(case.start[:3]), "euler_deg": list(case.start[3:])},
        "goal": {"position": list(case.goal[:3]), "euler_deg": list(case.goal[3:])},
        "planner": {"scaling": "time-optimal"},
        "controls": {"potential": "in-span"},
    }
    mission = mission_from_dict(data)
    t0 = time.perf_counter()
    try:
        plan = plan_mission(mission)
        if not plan.feasible:
            return _failed(time.perf_counter() - t0, f"infeasible: {plan.reason}")
        sched = mission_schedule(mission, plan)
    except Exception as exc:  # the benchmark records failures, it does not stop
        return _failed(time.perf_counter() - t0, f"{type(exc).__name__}: {exc}")
    compute = time.perf_counter() - t0
    return _outcome(mission.vehicle, case, True, sched.t, sched.forces,
                    float(plan.total_time), compute)


# =====================================================================================
# the direct method's model, in CasADi, from geoauv's parameter arrays
# =====================================================================================
def _constant_drag(params: Any) -> np.ndarray:
    """The quadratic drag coefficients (6,); speed tables must be constant (one value)."""
    for axis, (_, values) in params.drag_tables.items():
        if np.ptp(values) > 0.0:
            raise ValueError(f"drag table of axis {axis + 1}: the direct model supports "
                             f"constant coefficients only")
    return np.asarray(params.drag_coefficients(np.zeros(6)), dtype=float)


def casadi_model(vehicle: Any, working: list[int]) -> Any:
    """CasADi Function f(x (13), u (k)) → ẋ of the full model (one model: geoauv's
    parameter arrays; the same terms as geoauv.dynamics.equations).

    x = (b (3), q (4, scalar first, body → earth), ξ (6)); u the forces of the working
    thrusters (N).  ḃ = R(q) ν, q̇ = ½ q ⊗ (0, Ω), and (seed Eqs. 2.36–2.38, 2.34–2.35)
    G ξ̇ = ad_ξᵀ G ξ − D_L ξ − D_Q(ξ) + w_rest(R) + B_w u.
    """
    import casadi as ca

    p = parameters_of(vehicle)
    if p.has_current:
        raise ValueError("the direct model has no current")
    g = ca.DM(p.metric)
    ginv = ca.DM(p.metric_inv)
    d_lin = ca.DM(p.linear_damping)
    d_quad = ca.DM(_constant_drag(p))
    bw = ca.DM(p.thruster_matrix[:, working])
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


def quat_rotation(q: Any) -> Any:
    """R (3, 3) of the quaternion q / |q| (w, x, y, z), body → earth (CasADi)."""
    import casadi as ca

    n2 = ca.dot(q, q)
    w, x, y, z = q[0], q[1], q[2], q[3]
    rows = [[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]]
    return ca.vertcat(*[ca.horzcat(*row) for row in rows]) / n2


def _rk4(f: Any, x: Any, u: Any, h: Any, steps: int) -> Any:
    for _ in range(steps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _quat(r: np.ndarray) -> np.ndarray:
    return np.asarray(quaternion_from_rotation(r), dtype=float)


def direct_solve(case: Case, *, intervals: int = 40, substeps: int = 3,
                 max_iter: int = 300) -> Outcome:
    """Multiple-shooting minimum-time problem (module docstring) solved by IPOPT, then
    its piecewise-constant thrust flown on geoauv's simulator."""
    import casadi as ca

    vehicle = load_vehicle(case.vehicle)
    working = _working(vehicle, case)
    lo, hi = vehicle.thrust_limits
    t0 = time.perf_counter()
    f = casadi_model(vehicle, working)
    rs, bs = _pose(case.start)
    rg, bg = _pose(case.goal)
    qs, qg = _quat(rs), _quat(rg)
    if float(qs @ qg) < 0.0:
        qg = -qg
    n, k = intervals, len(working)
    opti = ca.Opti()
    xs = opti.variable(13, n + 1)
    us = opti.variable(k, n)
    tf = opti.variable()
    h = tf / n / substeps
    # one shooting interval as an SX function, mapped over all intervals
    xsym, usym, hsym = ca.SX.sym("x", 13), ca.SX.sym("u", k), ca.SX.sym("h")
    nxt = _rk4(f, xsym, usym, hsym, substeps)
    # the quaternion renormalised after each interval (RK4 does not keep |q| = 1)
    nxt = ca.vertcat(nxt[0:3], nxt[3:7] / ca.norm_2(nxt[3:7]), nxt[7:13])
    step = ca.Function("step", [xsym, usym, hsym], [nxt]).map(n)
    opti.subject_to(xs[:, 1:] == step(xs[:, :n], us, ca.repmat(h, 1, n)))
    # keep the NLP in a sane region: unit-ish quaternions, bounded speeds
    opti.subject_to(opti.bounded(-1.0, ca.vec(xs[3:7, 1:]), 1.0))
    opti.subject_to(opti.bounded(-SPEED_BOUND, ca.vec(xs[7:13, 1:]), SPEED_BOUND))
    opti.subject_to(xs[:, 0] == np.concatenate([bs, qs, np.zeros(6)]))
    opti.subject_to(xs[0:3, n] == bg)
    opti.subject_to(xs[7:13, n] == 0)
    qn = xs[3:7, n]
    # vector part of conj(q_goal) ⊗ q_N (zero: same attitude), and the same hemisphere
    gw, gv = float(qg[0]), ca.DM(qg[1:])
    opti.subject_to(gw * qn[1:4] - qn[0] * gv - ca.cross(gv, qn[1:4]) == 0)
    opti.subject_to(ca.dot(ca.DM(qg), qn) >= 0)
    opti.subject_to(xs[2, :] >= 0)  # below the surface (NED, z down)
    for j, idx in enumerate(working):
        opti.subject_to(opti.bounded(lo[idx], us[j, :], hi[idx]))
    opti.subject_to(opti.bounded(0.2, tf, T_MAX))
    opti.minimize(tf + EFFORT_WEIGHT * tf / n * ca.sumsqr(us))
    # initial guess: straight line, blended quaternions, rest, no thrust
    dist = float(np.linalg.norm(bg - bs))
    ang = float(np.linalg.norm(log_so3(rs.T @ rg)))
    t_guess = 4.0 + 2.0 * dist + 2.0 * ang
    lam = np.linspace(0.0, 1.0, n + 1)
    qq = (1 - lam)[:, None] * qs + lam[:, None] * qg
    qq /= np.linalg.norm(qq, axis=1, keepdims=True)
    guess = np.zeros((13, n + 1))
    guess[0:3] = (bs[:, None] * (1 - lam) + bg[:, None] * lam)
    guess[3:7] = qq.T
    opti.set_initial(xs, guess)
    opti.set_initial(us, np.zeros((k, n)))
    opti.set_initial(tf, t_guess)
    opti.solver("ipopt", {"print_time": False, "show_eval_warnings": False},
                {"max_iter": int(max_iter), "print_level": 0, "sb": "yes", "tol": 1e-8,
                 "acceptable_tol": 1e-6, "constr_viol_tol": 1e-8})
    try:
        sol = opti.solve()
        stats = sol.stats()
        solved = bool(stats.get("success", False))
        get = sol.value
        note = str(stats.get("return_status", ""))
    except RuntimeError:
        stats = opti.stats()
        solved = False
        get = opti.debug.value
        note = str(stats.get("return_status", "failed"))
    compute = time.perf_counter() - t0
    note = f"{note}, {stats.get('iter_count', '?')} iterations"
    duration = float(get(tf))
    u = np.atleast_2d(np.asarray(get(us), dtype=float)).reshape(k, n)
    if not solved or not math.isfinite(duration) or duration <= 0.0:
        return _failed(compute, note)
    forces = np.zeros((n, vehicle.n_thrusters))
    forces[:, working] = u.T
    times = np.arange(n) * (duration / n)
    return _outcome(vehicle, case, solved, times, forces, duration, compute, note)


# =====================================================================================
# table
# =====================================================================================
METHODS: dict[str, Callable[[Case], Outcome]] = {"geoauv": geoauv_solve,
                                                 "direct": direct_solve}


def _summary(rows: list[Outcome]) -> dict[str, float]:
    ok = [r for r in rows if r.reached]

    def med(values: list[float]) -> float:
        return float(np.median(values)) if values else float("nan")

    return {
        "goals": len(rows),
        "solved": sum(r.solved for r in rows),
        "reached": len(ok),
        "success_rate": len(ok) / len(rows) if rows else float("nan"),
        "motion_time_median_s": med([r.motion_time for r in ok]),
        "effort_median_N2s": med([r.effort for r in ok]),
        "compute_median_s": med([r.compute_time for r in rows]),
        "compute_max_s": float(max((r.compute_time for r in rows), default=float("nan"))),
    }


def run(n_goals: int = 20, quick: bool = False, max_iter: int = 300,
        verbose: bool = False) -> dict[str, Any]:
    """Both methods on the goals; per vehicle group a summary, and per goal the rows."""
    n = 3 if quick else int(n_goals)
    todo = cases(n, n)
    groups: dict[str, dict[str, list[Outcome]]] = {}
    per_goal = []
    for c in todo:
        group = "ODIN {3,4,5}" if c.vehicle == "odin" else "BlueROV2 failures"
        row: dict[str, Any] = {"case": f"{c.label} -> {np.round(c.goal, 2).tolist()}"}
        for name, solve in METHODS.items():
            out = solve(c) if name != "direct" else direct_solve(c, max_iter=max_iter)
            groups.setdefault(group, {}).setdefault(name, []).append(out)
            row[name] = asdict(out)
            if verbose:
                print(f"{name:7s} {row['case']}: reached={out.reached} T={out.motion_time:.3g} "
                      f"pos={out.position_error:.3g} att={out.attitude_error_deg:.3g} "
                      f"cpu={out.compute_time:.3g} {out.note}", file=sys.stderr)
        # the same goal both ways, compared only where both arrive
        g, d = row["geoauv"], row["direct"]
        if g["reached"] and d["reached"]:
            row["time_ratio_direct_over_geoauv"] = d["motion_time"] / g["motion_time"]
            row["effort_ratio_direct_over_geoauv"] = d["effort"] / g["effort"]
        per_goal.append(row)
    summary = {grp: {name: _summary(rows) for name, rows in by.items()}
               for grp, by in groups.items()}
    both = [r for r in per_goal if "time_ratio_direct_over_geoauv" in r]
    paired = {"goals_both_reached": len(both)}
    if both:
        paired["time_ratio_median"] = float(np.median(
            [r["time_ratio_direct_over_geoauv"] for r in both]))
        paired["effort_ratio_median"] = float(np.median(
            [r["effort_ratio_direct_over_geoauv"] for r in both]))
    return {"summary": summary, "paired": paired, "settings": {
        "intervals": 40, "rk4_substeps": 3, "max_iter": max_iter, "t_max": T_MAX,
        "effort_weight": EFFORT_WEIGHT, "seed": SEED, "quick": quick}, "goals": per_goal}


def table(result: dict[str, Any]) -> list[str]:
    """The side-by-side Markdown table of a :func:`run` result."""
    lines = ["| goals | method | reached (flown ≤ 0.1 m, 2°) | solver success | motion time "
             "median s | ∫u² median N²·s | compute median s | compute max s |",
             "|---|---|---|---|---|---|---|---|"]
    for grp, by in result["summary"].items():
        for name, s in by.items():
            lines.append(
                f"| {grp} | {name} | {s['reached']}/{s['goals']} | {s['solved']}/{s['goals']} "
                f"| {s['motion_time_median_s']:.3g} | {s['effort_median_N2s']:.4g} "
                f"| {s['compute_median_s']:.3g} | {s['compute_max_s']:.3g} |")
    p = result["paired"]
    lines.append("")
    lines.append(f"Goals reached by both: {p['goals_both_reached']}"
                 + (f"; there the direct solution's motion time is "
                    f"{p['time_ratio_median']:.3g}× geoauv's and its ∫u² "
                    f"{p['effort_ratio_median']:.3g}× (medians)." if "time_ratio_median" in p
                    else "."))
    return lines


def _wins(result: dict[str, Any]) -> list[str]:
    """Per group and figure, which method did better in this run (from the numbers)."""
    out = []
    for grp, by in result["summary"].items():
        g, d = by.get("geoauv"), by.get("direct")
        if g is None or d is None:
            continue
        parts = []
        for key, label, better in (("reached", "goals reached", max),
                                   ("motion_time_median_s", "median motion time", min),
                                   ("effort_median_N2s", "median ∫u²", min),
                                   ("compute_median_s", "median compute time", min)):
            gv, dv = g[key], d[key]
            if not (math.isfinite(gv) and math.isfinite(dv)) or gv == dv:
                continue
            who = "geoauv" if better(gv, dv) == gv else "direct"
            ratio = (max(gv, dv) / min(gv, dv)) if min(gv, dv) > 0 else float("inf")
            parts.append(f"{label}: {who} (geoauv {gv:.3g}, direct {dv:.3g}: ×{ratio:.2g})"
                         if key != "reached" else
                         f"{label}: {who} (geoauv {gv:.0f}, direct {dv:.0f})")
        out.append(f"- {grp} — " + "; ".join(parts) + ".")
    return out


def markdown(result: dict[str, Any]) -> list[str]:
    """The docs/benchmarks.md section of a :func:`run` result."""
    st = result["settings"]
    lines = [
        "## direct: geoauv against a direct trajectory optimisation (CasADi + IPOPT)",
        "",
        "Written by `benchmarks/bench_direct.py` (its docstring has the full problem). The "
        "same random goals (issue 10: start at rest 2 m deep; goal within ±4 m "
        "horizontally, 0.5–6 m deep, roll and pitch within ±60°, any yaw; seed "
        f"{st['seed']}) solved by geoauv's planner with time-optimal scalings flown as the "
        "schedule `geoauv run` flies, and by multiple shooting on the same model "
        f"(CasADi, {st['intervals']} intervals × {st['rk4_substeps']} RK4 steps, "
        "piecewise-constant forces of the working thrusters within their limits, minimum "
        f"T + {st['effort_weight']:g}·∫u², rest to rest, z ≥ 0, IPOPT capped at "
        f"{st['max_iter']} iterations, a straight-line initial guess). Both answers are "
        "flown on geoauv's simulator; *reached* = flown end pose within 0.1 m and 2° and "
        "never above the surface. Motion time and ∫u² are medians over the goals that "
        "method reached; compute time over all goals.",
        "",
        *table(result),
        "",
        "Where each wins in this run:",
        "",
        *_wins(result),
        "",
        "| goal | geoauv: reached, T s, flown error m / deg, compute s | direct: reached, "
        "T s, flown error m / deg, compute s, IPOPT |",
        "|---|---|---|",
    ]

    def cell(o: dict[str, Any], note: bool) -> str:
        text = (f"{'yes' if o['reached'] else 'no'}, {o['motion_time']:.3g}, "
                f"{o['position_error']:.2g} / {o['attitude_error_deg']:.2g}, "
                f"{o['compute_time']:.3g}")
        if note or not o["solved"]:
            text += f", {o['note'] or 'not solved'}"
        return text

    for row in result["goals"]:
        lines.append(f"| {row['case']} | {cell(row['geoauv'], False)} | "
                     f"{cell(row['direct'], True)} |")
    return lines


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    goals = int(sys.argv[sys.argv.index("--goals") + 1]) if "--goals" in sys.argv else 20
    res = run(goals, quick=quick, verbose=True)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=1, default=float))
    else:
        print("\n".join(table(res)))
