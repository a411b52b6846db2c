"""Time-optimal scaling of kinematic motions (geoauv.actuation.timeopt and friends).

References used here are independent of the phase-plane code: closed-form bang-bang
solutions of the 1-D heave problem, a 1-D ODE solution of surge with linear and
quadratic drag, the dynamic-programming reference on an (s, ṡ²) lattice, the full
simulator, and scipy's linprog for the zonotope.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, linprog

from geoauv import load_vehicle
from geoauv.actuation.allocation import allocate
from geoauv.actuation.path_dynamics import KinematicPath, PathDynamics
from geoauv.actuation.timeopt import time_optimal
from geoauv.actuation.timeopt_reference import brute_force_time_optimal
from geoauv.actuation.zonotope import Zonotope
from geoauv.analysis.inputs import input_set
from geoauv.errors import InputError
from geoauv.geometry.so3 import log_so3
from geoauv.mission.few_switch import few_switch
from geoauv.simulation import simulate, thruster_input
from geoauv.vehicle.model import QuadraticDamping

HEAVE = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
PITCH = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
SURGE = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
M3, D3, S_HEAVE = 196.0, 115.0, 2.5


@pytest.fixture(scope="module")
def odin():
    return load_vehicle("odin")


@pytest.fixture(scope="module")
def bluerov():
    return load_vehicle("bluerov2-heavy")


@pytest.fixture(scope="module")
def z_odin(odin):
    return Zonotope.from_vehicle(odin)


@pytest.fixture(scope="module")
def z_blue(bluerov):
    return Zonotope.from_vehicle(bluerov)


# ---------------------------------------------------------------------------------
# closed-form references
# ---------------------------------------------------------------------------------
def heave_bang_bang(f_acc: float, f_brake: float, m: float = M3, d: float = D3,
                    length: float = S_HEAVE) -> tuple[float, float]:
    """Duration and switch point of the rest-to-rest bang-bang heave.

    Accelerating with force F against drag D v²: m v dv/ds = F − D v², so
    v² = (F/D)(1 − e^{−2Ds/m}) and v = √(F/D) tanh(t √(FD)/m).  Braking with F':
    v² = (F'/D)(e^{2D(S−s)/m} − 1) and v decreases as √(F'/D) tan(√(F'D)(t_end−t)/m).
    Equal speeds at the switch: F(1 − E) = F'(K E − 1) with E = e^{−2Ds/m},
    K = e^{2DS/m}.
    """
    big_k = math.exp(2.0 * d * length / m)
    e = (f_acc + f_brake) / (f_acc + f_brake * big_k)
    s_switch = -m / (2.0 * d) * math.log(e)
    v_switch = math.sqrt(f_acc / d * (1.0 - e))
    t_acc = m / math.sqrt(f_acc * d) * math.atanh(v_switch / math.sqrt(f_acc / d))
    t_brake = m / math.sqrt(f_brake * d) * math.atan(v_switch / math.sqrt(f_brake / d))
    return t_acc + t_brake, s_switch


def surge_reference(m: float, d1: float, d2: float, f_plus: float, f_minus: float,
                    length: float) -> float:
    """Rest-to-rest bang-bang duration of m v̇ = F − d1 v − d2 v|v| (1-D, by ODE).

    Forward from rest with F = f_plus; backward in time from the stop with
    F = f_minus (< 0); the switch is where both reach the same speed and their
    distances add up to the length.
    """
    def acc(t, y):
        return [y[1], (f_plus - d1 * y[1] - d2 * y[1] * abs(y[1])) / m]

    def brake_back(t, y):  # time runs backward from the stop: ds/dτ = v, dv/dτ = −v̇
        return [y[1], -(f_minus - d1 * y[1] - d2 * y[1] * abs(y[1])) / m]

    def past_end(t, y):
        return y[0] - length

    past_end.terminal = True  # type: ignore[attr-defined]
    v_term = (-d1 + math.sqrt(d1 * d1 + 4.0 * d2 * f_plus)) / (2.0 * d2)

    def too_fast(t, y):
        return y[1] - 1.5 * v_term

    too_fast.terminal = True  # type: ignore[attr-defined]
    sa = solve_ivp(acc, (0.0, 1e4), [0.0, 0.0], dense_output=True, rtol=1e-12,
                   atol=1e-14, events=past_end)
    sb = solve_ivp(brake_back, (0.0, 1e4), [0.0, 0.0], dense_output=True, rtol=1e-12,
                   atol=1e-14, events=too_fast)
    ta, tb = sa.t[-1], sb.t[-1]

    def brake_time(v):
        return brentq(lambda tau: sb.sol(tau)[1] - v, 0.0, tb, xtol=1e-14)

    def gap(t1):
        pos, v = sa.sol(t1)
        return pos + sb.sol(brake_time(v))[0] - length

    t1 = brentq(gap, 1e-9, ta, xtol=1e-14)
    return t1 + brake_time(sa.sol(t1)[1])


def extreme_force(zon: Zonotope, axis: int, rest: np.ndarray) -> tuple[float, float]:
    """min and max of w[axis] over Z with the other components fixed to ``rest``."""
    g = zon.generators
    others = [i for i in range(6) if i != axis]
    out = []
    for sign in (1.0, -1.0):
        res = linprog(-sign * g[axis], A_eq=g[others], b_eq=rest[others],
                      bounds=list(zip(zon.lo, zon.hi, strict=True)), method="highs")
        assert res.status == 0
        out.append(float(g[axis] @ res.x))
    return min(out), max(out)


# ---------------------------------------------------------------------------------
# ODIN heave: closed form, phase plane and dynamic programming
# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("compensate", [True, False])
def test_heave_matches_closed_form_and_brute_force(odin, z_odin, compensate):
    path = KinematicPath(odin, HEAVE, S_HEAVE, np.eye(3), drag_coefficients=[D3] * 6,
                         compensate_potential=compensate)
    # W − B = −1.3 N: buoyancy helps braking (downward motion), hinders accelerating
    lift = -(odin.weight - odin.buoyancy) if compensate else 0.0
    t_ref, s_ref = heave_bang_bang(80.0 - lift, 80.0 + lift)
    res = time_optimal(path, z_odin)
    assert res.success, res.message
    assert abs(res.duration / t_ref - 1.0) < 0.005
    assert abs(res.duration / t_ref - 1.0) < 1e-4  # in fact much better than required
    assert len(res.switches) == 1
    assert res.switches[0][1] == "accelerate→brake"
    assert abs(res.switches[0][0] - s_ref) < 1e-3
    bf = brute_force_time_optimal(path, z_odin, n_s=1000, n_v=60)
    assert bf.success, bf.message
    assert abs(bf.duration / res.duration - 1.0) < 0.005


def test_heave_scaling_is_consistent(odin, z_odin):
    path = KinematicPath(odin, HEAVE, S_HEAVE, drag_coefficients=[D3] * 6)
    res = time_optimal(path, z_odin)
    sc = res.scaling
    assert sc is not None
    t = np.linspace(0.0, res.duration, 2001)
    s, v, a = sc.s(t), sc.ds(t), sc.dds(t)
    assert s[0] == 0.0 and abs(s[-1] - S_HEAVE) < 1e-12
    assert v[0] == 0.0 and v[-1] == 0.0
    assert np.all(np.diff(s) >= -1e-15)
    # ṡ is the derivative of s, s̈ of ṡ (piecewise-linear acceleration)
    assert np.allclose(np.gradient(s, t), v, atol=2e-3)
    # the facets of Z moved inward (locally) so that the wrench stays inside between
    # the nodes: by a small fraction of the 80 N heave authority
    assert 0.0 <= res.margin < 0.01
    f_acc = 78.7
    # near the start s ≈ ½ a t² with the full acceleration (80 − 1.3) / 196
    tt = np.array([1e-3, 1e-2])
    assert np.allclose(sc.s(tt), 0.5 * (f_acc / 196.0) * tt ** 2, rtol=1e-3)
    assert np.all(a[t < res.switch_times[0] - 1e-9] > 0.0)
    assert np.all(a[t > res.switch_times[0] + 1e-9] < 0.0)
    # the profile at the nodes agrees with the closed-form maximum-acceleration curve
    before = res.s_grid <= res.switches[0][0]
    v2 = f_acc / D3 * (1.0 - np.exp(-2.0 * D3 * res.s_grid[before] / M3))
    assert np.allclose(res.sdot[before] ** 2, v2, atol=2e-5)  # of 0.6 m²/s²
    # outside [0, T] the vehicle is at rest at the ends
    assert sc.s(-1.0) == 0.0 and sc.s(res.duration + 1.0) == S_HEAVE
    assert sc.ds(res.duration + 1.0) == 0.0


# ---------------------------------------------------------------------------------
# ODIN pitch: the allocated thrusts stay within the limits and reach the goal
# ---------------------------------------------------------------------------------
def test_pitch_simulated_with_allocated_thrusts(odin, z_odin):
    path = KinematicPath(odin, PITCH, math.pi / 6.0, np.eye(3))
    res = time_optimal(path, z_odin)
    assert res.success, res.message
    lo, hi = odin.thrust_limits
    t = np.linspace(0.0, res.duration, 401)
    w = res.wrench_at(t)
    alloc = allocate(z_odin, w)
    u, resid = alloc.forces, np.linalg.norm(alloc.residual, axis=1)
    # the requested wrench lies in Z up to the discretisation (≪ thruster size)
    assert resid.max() < 0.01 * 20.0
    assert np.all(u >= lo - 1e-9) and np.all(u <= hi + 1e-9)
    # minimum-norm allocation would exceed the limits: the optimum uses the limits
    # of T5/T7 while T6/T8 carry the buoyancy — a bounded allocation is needed
    u_mn = np.linalg.pinv(odin.thruster_matrix) @ w.T
    assert np.max(np.abs(u_mn)) > 20.0

    def thrust(tt: float) -> np.ndarray:
        return allocate(z_odin, res.wrench_at(np.array([tt]))).forces[0]

    run = simulate(odin, res.duration, thruster_input(odin.thruster_matrix, thrust),
                   dt=0.005)
    assert run.success and run.thrusts is not None
    assert np.all(run.thrusts >= lo - 1e-9) and np.all(run.thrusts <= hi + 1e-9)
    assert np.max(np.abs(run.thrusts)) > 19.99  # bang arcs saturate
    r_goal, b_goal = path.goal
    att = np.degrees(np.linalg.norm(log_so3(r_goal.T @ run.rotations[-1])))
    assert att < 0.2
    assert np.linalg.norm(run.positions[-1] - b_goal) < 1e-3
    assert np.abs(run.twists[-1, 4]) < 0.02  # rad/s, against 0.9 rad/s at the peak
    assert np.abs(run.twists[:, 4]).max() > 0.5


# ---------------------------------------------------------------------------------
# BlueROV2 Heavy surge (linear + quadratic damping)
# ---------------------------------------------------------------------------------
def test_bluerov_surge_against_brute_force_and_ode(bluerov, z_blue):
    path = KinematicPath(bluerov, SURGE, 2.0)
    res = time_optimal(path, z_blue)
    assert res.success, res.message
    bf = brute_force_time_optimal(path, z_blue, n_s=1000, n_v=60)
    assert bf.success, bf.message
    assert abs(res.duration / bf.duration - 1.0) < 0.005
    # independent 1-D reference: the extreme surge forces with the heave force that
    # holds the vehicle's weight excess, then m v̇ = F − d1 v − d2 v²
    rest = -np.concatenate([[0.0, 0.0, bluerov.weight - bluerov.buoyancy], np.zeros(3)])
    f_minus, f_plus = extreme_force(z_blue, 0, rest)
    m = bluerov.metric[0, 0]
    t_ode = surge_reference(m, bluerov.linear_damping[0, 0],
                            bluerov.quadratic_damping.coefficients[0], f_plus, f_minus, 2.0)
    assert abs(res.duration / t_ode - 1.0) < 1e-3


def test_linear_damping_changes_the_optimum(bluerov, z_blue):
    """Dropping D_L (what an a s̈ + b ṡ² + c parametrisation forces) gives a time
    that is too short, and its profile needs more thrust than the vehicle has."""
    full = KinematicPath(bluerov, SURGE, 2.0)
    no_lin = KinematicPath(dataclasses.replace(bluerov, linear_damping=np.zeros((6, 6))),
                           SURGE, 2.0)
    t_full = time_optimal(full, z_blue)
    t_nolin = time_optimal(no_lin, z_blue)
    assert t_nolin.duration < 0.97 * t_full.duration
    # the same gap in the independent 1-D references
    rest = -np.concatenate([[0.0, 0.0, bluerov.weight - bluerov.buoyancy], np.zeros(3)])
    f_minus, f_plus = extreme_force(z_blue, 0, rest)
    m, d1 = bluerov.metric[0, 0], bluerov.linear_damping[0, 0]
    d2 = bluerov.quadratic_damping.coefficients[0]
    ref_full = surge_reference(m, d1, d2, f_plus, f_minus, 2.0)
    ref_nolin = surge_reference(m, 0.0, d2, f_plus, f_minus, 2.0)
    assert abs(t_full.duration / ref_full - 1.0) < 1e-3
    assert abs(t_nolin.duration / ref_nolin - 1.0) < 1e-3
    # the too-fast profile, evaluated with the true model, leaves the attainable set
    sc = t_nolin.scaling
    assert sc is not None
    t = np.linspace(0.0, sc.duration, 400)
    w = full.wrench(sc.s(t), sc.ds(t), sc.dds(t))
    assert z_blue.violation(w).max() > 3.0  # N: about d1 · v = 13.7 · 0.78


# ---------------------------------------------------------------------------------
# maximum-velocity curve: analytic paths with a velocity limit
# ---------------------------------------------------------------------------------
class BumpPath(PathDynamics):
    """A 1 m path whose cross-track wrench c(s) ṡ² limits the speed near s = 0.5."""

    def __init__(self, k: float = 0.0) -> None:
        self.length = 1.0
        self.k = k

    def affine(self, s, sdot):
        s, x = np.broadcast_arrays(np.asarray(s, float), np.asarray(sdot, float))
        c = 0.5 + 4.0 * np.exp(-(((s - 0.5) / 0.1) ** 2))
        a = np.zeros(s.shape + (6,))
        a[..., 0] = 1.0
        r = np.zeros(s.shape + (6,))
        r[..., 0] = self.k * x * x
        r[..., 1] = c * x * x
        return a, r


E6 = np.eye(6)
DIAMOND = Zonotope(np.stack([E6[0] + E6[1], E6[0] - E6[1]], axis=1), -np.ones(2), np.ones(2))
BOX = Zonotope(np.stack([2.0 * E6[0], E6[1]], axis=1), -np.ones(2), np.ones(2))


@pytest.mark.parametrize(("zon", "k", "structure"), [
    (DIAMOND, -0.5, ["accelerate", "brake", "accelerate", "brake"]),  # tangency point
    (BOX, 0.5, ["accelerate", "brake", "limit", "accelerate", "brake"]),  # slides on MVC
])
def test_velocity_limit_curve(zon, k, structure):
    path = BumpPath(k)
    res = time_optimal(path, zon)
    assert res.success, res.message
    assert [kind for _, _, kind in res.arcs] == structure
    assert np.all(res.sdot <= res.mvc * (1.0 + 1e-6) + 1e-9)
    bf = brute_force_time_optimal(path, zon, n_s=1000, n_v=150)
    assert bf.success, bf.message
    assert abs(res.duration / bf.duration - 1.0) < 0.005
    # the switches of the reference are within a few grid steps of ours
    ours = [s for s, _ in res.switches]
    theirs = [s for s, _ in bf.switches]
    assert len(ours) == len(theirs)
    assert np.allclose(ours, theirs, atol=5e-3)


# ---------------------------------------------------------------------------------
# evaluation modes, speed tables and unattainable potential forces
# ---------------------------------------------------------------------------------
def test_direct_mode_agrees_and_tables_select_it(odin, z_odin):
    path = KinematicPath(odin, HEAVE, S_HEAVE, drag_coefficients=[D3] * 6)
    poly = time_optimal(path, z_odin, n_grid=60)
    direct = time_optimal(path, z_odin, n_grid=60, mode="direct")
    assert "polynomial" in poly.method and "direct" in direct.method
    assert abs(poly.duration - direct.duration) < 1e-9 * poly.duration
    table = QuadraticDamping(odin.quadratic_damping.coefficients,
                             {2: (np.array([0.0, 0.3, 0.6]), np.array([80.0, 115.0, 140.0]))})
    tabled = KinematicPath(dataclasses.replace(odin, quadratic_damping=table), HEAVE, S_HEAVE)
    res = time_optimal(tabled, z_odin, n_grid=60)
    assert "direct" in res.method
    assert res.duration > poly.duration  # more drag at speed than 115 kg/m


def test_kinematic_path_is_the_inverse_dynamics(odin, rng):
    from geoauv.dynamics.equations import inverse_dynamics, restoring_wrench
    from geoauv.dynamics.parameters import ModelParameters

    twist = rng.normal(size=6)
    r0 = KinematicPath(odin, SURGE, 1.0).rotation(0.7)  # any rotation
    path = KinematicPath(odin, twist, 3.0, r0)
    s, x, a = rng.uniform(0, 3, 7), rng.uniform(0, 2, 7), rng.normal(size=7)
    w = path.wrench(s, x, a)
    rot = path.rotation(s)
    want = inverse_dynamics(odin, rot, x[:, None] * twist, a[:, None] * twist)
    assert np.allclose(w, want, atol=1e-10)
    aa, rr = path.affine(s, np.zeros(7))
    assert np.allclose(aa, odin.metric @ twist)
    params = ModelParameters.from_vehicle(odin)
    assert np.allclose(rr, -restoring_wrench(params, rot))
    assert np.allclose(path.rotation(s), rot)
    no_pot = KinematicPath(odin, twist, 3.0, r0, compensate_potential=False)
    assert np.allclose(no_pot.affine(s, np.zeros(7))[1], 0.0, atol=1e-12)


def test_infeasible_when_thrust_cannot_hold_the_vehicle(odin, z_odin):
    heavy = dataclasses.replace(odin, buoyancy=odin.buoyancy - 100.0)  # 98.7 N > 80 N
    res = time_optimal(KinematicPath(heavy, SURGE, 1.0), z_odin)
    assert res.status == "infeasible" and not res.success
    assert "at rest" in res.message and math.isinf(res.duration)
    assert res.scaling is None
    assert brute_force_time_optimal(KinematicPath(heavy, SURGE, 1.0), z_odin, 100,
                                    20).status == "infeasible"


def test_unattainable_potential_is_reported(odin):
    no_vertical = Zonotope.from_vehicle(odin, failed=[4, 5, 6, 7])
    surge = KinematicPath(odin, SURGE, 2.0)
    res = time_optimal(surge, no_vertical)
    assert res.status == "infeasible"
    assert "drop_unattainable_potential" in res.message
    assert abs(res.unattainable_potential - 1.3) < 1e-6
    dropped = time_optimal(surge, no_vertical, drop_unattainable_potential=True)
    assert dropped.success
    # heave itself is out of reach without the vertical thrusters
    heave = time_optimal(KinematicPath(odin, HEAVE, 1.0, compensate_potential=False),
                         no_vertical)
    assert heave.status == "infeasible"


# ---------------------------------------------------------------------------------
# few switchings
# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("k", [1, 3])
def test_few_switch_heave(odin, z_odin, k):
    path = KinematicPath(odin, HEAVE, S_HEAVE, drag_coefficients=[D3] * 6)
    opt = time_optimal(path, z_odin)
    fs = few_switch(path, z_odin, odin, k, t_optimal=opt)
    assert fs.forces.shape == (k + 1, odin.n_thrusters)
    changes = sum(np.linalg.norm(fs.forces[j + 1] - fs.forces[j]) > 1e-9 for j in range(k))
    assert fs.switchings <= k and fs.switchings <= changes
    assert fs.switch_times.shape == (k,)
    assert fs.duration >= opt.duration * (1.0 - 1e-3)
    assert fs.gap_to_optimal == pytest.approx(fs.duration / opt.duration - 1.0, abs=1e-15)
    assert fs.gap_to_optimal < 0.10
    assert fs.final_position_error < 1e-3 and fs.final_speed < 1e-3
    assert fs.status == "success" and fs.ok and fs.converged
    lo, hi = odin.thrust_limits
    assert np.all(fs.forces >= lo - 1e-9) and np.all(fs.forces <= hi + 1e-9)
    # the reported end state is the simulator's
    sim = fs.simulation
    assert sim is not None
    assert np.linalg.norm(sim.positions[-1] - path.goal[1]) == pytest.approx(
        fs.final_position_error)


def test_few_switch_reports_what_constant_thrust_cannot_do(odin, z_odin):
    """Pitch with buoyancy: the restoring force turns with the body, so one switch of
    constant thrusts cannot end exactly at rest; the residual is reported."""
    path = KinematicPath(odin, PITCH, math.pi / 6.0)
    fs = few_switch(path, z_odin, odin, 1)
    assert fs.switchings <= 1
    # 1.3 N of buoyancy turning by 30° in the body over ~1 s drifts ODIN by ~1e-3 m/s
    assert fs.final_speed > 2e-4
    within = (fs.final_position_error <= 1e-3 and fs.final_attitude_error_deg <= 0.1
              and fs.final_speed <= 1e-3 and fs.final_angular_speed <= 1e-3)
    assert fs.status == ("success" if within else "missed") and fs.ok == within
    assert fs.to_json()["converged"] == within
    assert fs.final_attitude_error_deg < 1.0  # but close to the goal
    assert fs.duration >= fs.t_optimal * (1.0 - 1e-3)


# ---------------------------------------------------------------------------------
# zonotope H-representation against linear programming
# ---------------------------------------------------------------------------------
def _lp_member(g, lo, hi, w) -> bool:
    res = linprog(np.zeros(g.shape[1]), A_eq=g, b_eq=w,
                  bounds=list(zip(lo, hi, strict=True)), method="highs")
    return res.status == 0


def _lp_interval(g, lo, hi, a, r) -> tuple[float, float]:
    k = g.shape[1]
    a_eq = np.hstack([g, -a[:, None]])
    bounds = [*zip(lo, hi, strict=True), (None, None)]
    out = []
    for sign in (1.0, -1.0):
        c = np.zeros(k + 1)
        c[-1] = sign
        res = linprog(c, A_eq=a_eq, b_eq=r, bounds=bounds, method="highs")
        if res.status == 2:
            return math.inf, -math.inf
        assert res.status == 0
        out.append(res.x[-1])
    return out[0], out[1]


def test_zonotope_against_linprog():
    rng = np.random.default_rng(20240611)
    checked = 0
    for trial in range(30):
        k = int(rng.integers(1, 9))
        rank = int(rng.integers(1, 7))
        g = rng.normal(size=(6, rank)) @ rng.normal(size=(rank, k))
        lo = -rng.uniform(0.1, 2.0, k)
        hi = rng.uniform(0.1, 2.0, k)
        if trial % 5 == 4:
            lo[0] = hi[0] = 0.3  # a fixed thruster
        zon = Zonotope(g, lo, hi)
        normals, offsets = zon.facets
        assert normals.shape[1] == zon.dimension <= min(rank, k)
        # every facet supports Z: its offset is the LP maximum along its normal
        for n, o in zip(normals, offsets, strict=True):
            c6 = zon.basis @ n
            res = linprog(-(c6 @ g), bounds=list(zip(lo, hi, strict=True)), method="highs")
            assert -res.fun == pytest.approx(o, abs=1e-8 * zon.scale)
        for _ in range(8):
            u = lo + (hi - lo) * rng.uniform(-0.4, 1.4, k)
            w = g @ u
            if rng.uniform() < 0.2:
                w = w + 1e-3 * rng.normal(size=6)  # usually leaves the span
            margin = float(zon.violation(w))
            if abs(margin) < 1e-6 * zon.scale:
                continue  # on the boundary: either answer is right
            assert bool(zon.contains(w)) == _lp_member(g, lo, hi, w)
            checked += 1
            a = g @ rng.normal(size=k)
            want = _lp_interval(g, lo, hi, a, w)
            got = zon.interval(a, w)
            if math.isinf(want[0]):
                assert got[0] > got[1] + 0.0 or not np.isfinite(got[0])
            elif want[1] - want[0] > 1e-6:
                assert got[0] == pytest.approx(want[0], abs=1e-6 * (1 + abs(want[0])))
                assert got[1] == pytest.approx(want[1], abs=1e-6 * (1 + abs(want[1])))
    assert checked > 100


def test_zonotope_batched_interval_and_vehicle_facets(odin, z_odin):
    # ODIN: 8 thrusters in two groups of four (surge/sway/yaw and heave/roll/pitch)
    assert z_odin.dimension == 6
    a = np.broadcast_to(odin.metric @ np.array(HEAVE), (5, 6))
    r = np.zeros((5, 6))
    r[:, 2] = np.linspace(-10.0, 10.0, 5)
    lo, hi = z_odin.interval(a, r)
    assert np.allclose(hi, (80.0 - r[:, 2]) / M3) and np.allclose(lo, (-80.0 - r[:, 2]) / M3)
    failed = Zonotope.from_vehicle(odin, failed=[0])
    alloc = allocate(failed, np.array([0.0, 0.0, 40.0, 0.0, 0.0, 0.0]))
    assert alloc.max_residual < 1e-9 and alloc.forces.shape == (1, 8)
    assert alloc.forces[0, 0] == 0.0 and alloc.working == tuple(range(1, 8))


def test_allocation_on_a_zonotope_is_the_allocation_geoauv_run_flies(odin):
    """One allocator: the forces for a zonotope of working thrusters are those of
    allocate(vehicle, working=...) — bit for bit — for wrenches inside and outside Z."""
    rng = np.random.default_rng(7)
    w = rng.normal(size=(40, 6)) * np.array([50.0, 50.0, 50.0, 8.0, 8.0, 8.0])
    working = [1, 2, 4, 5, 6, 7]
    zon = Zonotope.from_vehicle(odin, failed=[0, 3])
    np.testing.assert_array_equal(allocate(zon, w).forces,
                                  allocate(odin, w, working=working).forces)
    # the working-thrusters zonotope of an input set (ODIN's vertical group for heave,
    # roll and pitch)
    ins = input_set(odin, directions=np.eye(6)[:, 2:5])
    vertical = Zonotope.from_inputs(odin, ins)
    assert list(vertical.thrusters) == list(ins.working_thrusters(odin.thruster_matrix))
    assert vertical.thrusters.size == 4 and vertical.n_total == 8
    with pytest.raises(InputError, match="working, limits"):
        allocate(zon, w, working=working)


# ---------------------------------------------------------------------------------
# Every sampled control of a time-optimal plan is attainable within the limits
# ---------------------------------------------------------------------------------
def _assert_within_limits(vehicle, wrench, working, t):
    from geoauv.actuation import allocate

    alloc = allocate(vehicle, wrench, working=working, times=t)  # t None: sample indices
    lo, hi = vehicle.thrust_limits
    # the allocation geoauv run flies reproduces every wrench (round-off only) ...
    assert bool(np.all(alloc.attainable)), alloc.max_residual
    assert alloc.max_residual < 1e-9
    # ... with every thruster within its limits, no tolerance beyond round-off
    assert np.all(alloc.forces >= lo - 1e-9) and np.all(alloc.forces <= hi + 1e-9)
    return alloc


def test_time_optimal_plan_controls_stay_within_limits(odin):
    """Sampled at the mission's sample_dt and at 10× the profile's node density."""
    from geoauv.planning import PlanOptions, plan
    from geoauv.planning.controls import dynamic_controls

    p = plan(odin, [0] * 6, [0.8, 0, 1.5, 0, 0, 0], axes=[3, 4, 5],
             options=PlanOptions(scaling="time-optimal"))
    assert p.feasible and all(s.scaling.kind == "time-optimal" for s in p.segments)
    working = p.inputs.working_thrusters(odin.thruster_matrix)
    dense = np.concatenate([np.linspace(s.start_time, s.start_time + s.duration,
                                        10 * 301 + 1) for s in p.segments])
    for kw in ({"sample_dt": 0.05}, {"sample_dt": 0.01}, {"t": dense}):
        c = dynamic_controls(odin, p.trajectory, p.inputs, potential="in-span", **kw)
        alloc = _assert_within_limits(odin, c.wrench, working, None)
        # the profile rides the limits: some thruster is at its bound
        assert np.max(np.abs(alloc.forces)) > 19.9


@pytest.mark.parametrize(("failed", "twist"), [((), SURGE), ((5,), SURGE),
                                               ((5, 6), HEAVE)])
def test_time_optimal_wrench_attainable_between_nodes(bluerov, failed, twist):
    zon = Zonotope.from_vehicle(bluerov, failed=list(failed))
    working = [k for k in range(8) if k not in failed]
    path = KinematicPath(bluerov, twist, 2.0)
    res = time_optimal(path, zon, drop_unattainable_potential=True)
    assert res.success, res.message
    assert res.max_wrench_excess == 0.0 and res.margin < 0.01 * 30.4
    t = np.linspace(0.0, res.duration, 20 * 301 + 1)
    _assert_within_limits(bluerov, res.wrench_at(t), working, t)
    # the forces of the time-optimal path come from the same allocation
    u = res.thrusts_at(t[::97])
    from geoauv.actuation import allocate
    np.testing.assert_allclose(u, allocate(bluerov, res.wrench_at(t[::97]),
                                           working=working).forces, atol=1e-9)
