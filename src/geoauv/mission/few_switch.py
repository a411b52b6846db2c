"""Few-switch thrust schedules: piecewise-constant thruster forces tuned on the simulator.

A time-optimal rest-to-rest motion (:func:`geoauv.actuation.timeopt.time_optimal`) is
cut into k + 1 arcs of constant thruster forces with at most k switchings (Chyba et
al., Ocean Engineering 35 (2008) 63–76), and the arc durations are tuned on the full
simulator (:func:`geoauv.simulation.simulate`) so that the vehicle ends at the goal at
rest.  Because it flies the vehicle it sits above simulation, in the mission layer:
:func:`few_switch` does one motion, :func:`few_switch_schedules` every motion of a
trajectory (what ``geoauv plan --scaling few-switch`` reports and what a mission with
``switches = K`` flies, :mod:`geoauv.mission.schedule`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares, minimize

from ..actuation.allocation import allocate
from ..actuation.path_dynamics import KinematicPath
from ..actuation.profile import ACCELERATE, BRAKE, TimeOptimalResult
from ..actuation.timeopt import time_optimal
from ..actuation.zonotope import Zonotope
from ..analysis.inputs import InputSet
from ..errors import InputError
from ..geometry.pose import Pose
from ..geometry.so3 import log_so3
from ..io import finite_json
from ..planning.motion import Trajectory
from ..simulation import SimulationResult, simulate, thruster_input
from ..vehicle.model import Vehicle

__all__ = ["FewSwitchResult", "few_switch", "few_switch_schedules"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class FewSwitchResult:
    """A piecewise-constant thrust schedule with at most k switchings.

    duration : total time (s).  switch_times : (k,) arc boundaries (s) after 0.
    arc_durations : (k + 1,) s.  forces : (k + 1, n) constant thruster forces per arc.
    switchings : how many times the force vector actually changes (≤ k).
    final_position_error (m), final_attitude_error_deg, final_speed (m/s, linear),
    final_angular_speed (rad/s) : the simulated end state against the goal at rest.
    t_optimal : the time-optimal duration; gap_to_optimal = duration / t_optimal − 1.
    status : "success" (the simulated end is within the tolerances) or "missed" (it
        is not: constant thrusts cannot follow this path exactly), the package's status
        vocabulary (docs/conventions.md); ``ok`` is ``status == "success"``, and
        ``converged`` the older name of ``ok`` (kept, also in ``to_json``).
    message : what was found, in words.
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

    @property
    def ok(self) -> bool:
        """Whether ``status`` is "success"."""
        return self.status == "success"

    @property
    def converged(self) -> bool:
        """Older name of :attr:`ok`."""
        return self.ok

    def to_json(self) -> dict[str, Any]:
        """JSON-ready summary (no simulation): the keys ``geoauv plan --json`` writes
        under ``few_switch`` (durations s, forces N, errors m and degrees).

        Returns
        -------
        dict
        """
        return finite_json({
            "duration": float(self.duration), "t_optimal": float(self.t_optimal),
            "gap_to_optimal": float(self.gap_to_optimal),
            "switchings": int(self.switchings),
            "switch_times": [float(x) for x in self.switch_times],
            "forces": [[float(x) for x in row] for row in self.forces],
            "final_position_error": float(self.final_position_error),
            "final_attitude_error_deg": float(self.final_attitude_error_deg),
            "status": self.status, "ok": self.ok, "converged": self.converged,
            "message": self.message,
        })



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
    sc, path, zon = result.scaling, result.path, result.zonotope
    assert sc is not None and path is not None and zon is not None
    t0 = np.array([a for a, _, _ in arcs])
    s0, x0 = sc.s(t0), sc.ds(t0)
    a, r = path.affine(s0, x0)
    if result.drop_potential:
        _, rs = path.affine(s0, np.zeros_like(s0))
        r = r - zon.dropped_part(rs)
    lo, hi = zon.interval(a, r)
    mid = np.array([sc.dds(min(ta + 1e-9 * max(tb - ta, 0.0), tb)) for ta, tb, _ in arcs])
    acc = np.where([k == ACCELERATE for _, _, k in arcs], hi,
                   np.where([k == BRAKE for _, _, k in arcs], lo, mid))
    acc = np.clip(acc, np.minimum(lo, hi), np.maximum(lo, hi))
    return allocate(zon, a * acc[:, None] + r).forces


def _final_errors(path: KinematicPath, run: SimulationResult) -> tuple[float, float, float,
                                                                       float, Array]:
    """(position error m, attitude error deg — the angle every report uses,
    :func:`~geoauv.geometry.so3.rotation_angle` —, speed m/s, angular speed rad/s, and
    the final-state error vector (Δb, log(R_gᵀ R), ν, Ω) (12,) the tuning drives to 0)."""
    goal, end = Pose(*path.goal), Pose(run.rotations[-1], run.positions[-1])
    nu = run.twists[-1, :3]
    om = run.twists[-1, 3:]
    return (goal.position_error(end), goal.attitude_error_deg(end),
            float(np.linalg.norm(nu)), float(np.linalg.norm(om)),
            np.concatenate([end.position - goal.position,
                            log_so3(goal.rotation.T @ end.rotation), nu, om]))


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
    allocated as ``geoauv run`` allocates, :func:`geoauv.actuation.allocate`, within
    [lo, hi]).  The arc durations τ_j ≥ 0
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
    is "missed" when they exceed the tolerances.

    Parameters
    ----------
    path : the kinematic motion.
    zonotope : the working thrusters (:meth:`Zonotope.from_inputs`).
    vehicle : the vehicle that is simulated (normally the path's own; another one,
        e.g. with perturbed parameters, shows how the schedule degrades).
    k : largest number of switchings (k ≥ 0).
    t_optimal : the time-optimal result (or its duration) to compare with; computed
        when None.
    dt : simulator step, s (default min(0.05, T*/100)).
    position_tol, attitude_tol_deg, speed_tol : m, degrees, m/s (and rad/s): final
        errors within which ``status`` is "success".
    max_nfev : model evaluations of the least-squares stage.

    Returns
    -------
    FewSwitchResult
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
           f"{att_err:.3g}°, {speed:.3g} m/s, {math.degrees(ang):.3g}°/s")
    if not ok:
        msg += (" — constant thrusts cannot follow this path exactly (potential forces "
                "that vary along s, or Coriolis terms): the final errors are real")
    return FewSwitchResult(duration, edges, tau, forces, changes, pos_err, att_err, speed,
                           ang, t_star, gap, "success" if ok else "missed", msg, final)


def few_switch_schedules(vehicle: Vehicle, trajectory: Trajectory, inputs: InputSet, k: int,
                         *, potential: str = "in-span") -> tuple[FewSwitchResult, ...]:
    """Per motion of a trajectory, a piecewise-constant thrust schedule with at most k
    switchings and its duration against the time-optimal one.

    Parameters
    ----------
    vehicle : the vehicle (simulated with its own parameters).
    trajectory : the planned motions, flown one after the other from rest.
    inputs : the input set; its working thrusters (:meth:`Zonotope.from_inputs`).
    k : largest number of switchings per motion (k ≥ 0).
    potential : "in-span" (compensate the potential forces, drop their part outside
        the inputs), "full" (compensate all of them) or "off" (none), as for the
        time-optimal scaling.

    Returns
    -------
    tuple of FewSwitchResult
        One per motion, in order (``to_json()`` for files).
    """
    zon = Zonotope.from_inputs(vehicle, inputs)
    out: list[FewSwitchResult] = []
    for seg, (r, b) in zip(trajectory.segments, trajectory.segment_start_poses(), strict=False):
        path = KinematicPath(vehicle, seg.field, seg.displacement, start_rotation=r,
                             start_position=b, compensate_potential=potential != "off")
        opt = time_optimal(path, zon, drop_unattainable_potential=potential != "full")
        out.append(few_switch(path, zon, vehicle, k, t_optimal=opt))
    return tuple(out)
