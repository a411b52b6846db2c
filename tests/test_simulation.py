"""Simulator: conservation laws, analytic solutions, convergence order, batch mode."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv.dynamics import ModelParameters, kinetic_energy, spatial_momentum
from geoauv.geometry.rotations import rotation_from_euler
from geoauv.simulation import piecewise_constant, simulate, simulate_batch, wrench_function

from conftest import make_vehicle, random_spd


def _free_body(rng):
    return make_vehicle(added_mass=random_spd(rng, scale=0.4), cg=(0.02, -0.01, 0.03),
                        cb=(0.02, -0.01, 0.03))


@pytest.mark.parametrize("method", ["rkmk4", "DOP853"])
def test_free_motion_conserves_energy_and_spatial_momentum(rng, method):
    v = _free_body(rng)
    xi0 = np.array([0.3, -0.2, 0.1, 0.4, -0.3, 0.5])
    res = simulate(v, 10.0, None, initial_twist=xi0, method=method, dt=0.005, record_dt=0.5,
                   initial_pose=(rotation_from_euler(0.1, 0.2, 0.3), np.array([1.0, 2, 3])))
    assert res.success
    e = kinetic_energy(v, res.twists)
    mom = spatial_momentum(v, res.rotations, res.positions, res.twists)
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-9
    assert np.max(np.abs(mom - mom[0])) / np.linalg.norm(mom[0]) < 1e-8
    # the rotation stays orthonormal without renormalisation
    err = np.abs(np.einsum("nji,njk->nik", res.rotations, res.rotations) - np.eye(3)).max()
    assert err < 1e-12


def test_kinetic_energy_never_increases_under_drag(rng):
    v = make_vehicle(added_mass=random_spd(rng, scale=0.4), quadratic=(20, 25, 30, 2, 2, 3),
                     linear=(1, 0, 2, 0, 0.1, 0))
    res = simulate(v, 8.0, None, initial_twist=[0.5, -0.4, 0.3, 0.6, -0.5, 0.4], dt=0.005,
                   record_dt=0.01)
    e = kinetic_energy(v, res.twists)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 0.5 * e[0]


def test_constant_heave_force_with_quadratic_drag_is_tanh():
    m, added, d3, force = 100.0, 50.0, 40.0, 30.0
    v = make_vehicle(mass=m, added_mass=(10, 20, added, 1, 1, 1), quadratic=(0, 0, d3, 0, 0, 0))
    m3 = m + added
    res = simulate(v, 20.0, [0, 0, force, 0, 0, 0], dt=0.01, record_dt=0.1)
    exact = np.sqrt(force / d3) * np.tanh(res.t * np.sqrt(force * d3) / m3)
    np.testing.assert_allclose(res.twists[:, 2], exact, atol=1e-9)
    np.testing.assert_allclose(res.twists[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-14)
    depth = m3 / d3 * np.log(np.cosh(res.t * np.sqrt(force * d3) / m3))
    np.testing.assert_allclose(res.positions[:, 2], depth, atol=1e-8)


def _reference_case():
    v = make_vehicle(added_mass=(5, 8, 12, 0.2, 0.4, 0.3), quadratic=(10, 12, 15, 1, 1, 1),
                     cg=(0, 0, 0), cb=(0, 0, -0.02), buoyancy=20 * 9.81 + 2.0)

    def w(t):
        return np.array([5 * np.sin(t), 3.0, -2 * np.cos(0.5 * t), 0.5, 0.3 * np.sin(2 * t), 0.4])

    return v, wrench_function(w)


def test_fixed_step_convergence_order_is_four():
    # v|v| drag is only C¹ at v = 0, which caps any Runge-Kutta method's order where a
    # component changes sign: measure the order on a smooth model (linear damping).
    _, ctl = _reference_case()
    v = make_vehicle(added_mass=(5, 8, 12, 0.2, 0.4, 0.3), linear=(10, 12, 15, 1, 1, 1),
                     cb=(0, 0, -0.02), buoyancy=20 * 9.81 + 2.0)
    kw = {"initial_twist": [0.2, 0.1, -0.1, 0.3, -0.2, 0.5], "record_dt": 2.0}
    ref = simulate(v, 4.0, ctl, method="DOP853", rtol=1e-13, atol=1e-14, **kw)
    errs = []
    for dt in (0.4, 0.2, 0.1):
        r = simulate(v, 4.0, ctl, dt=dt, **kw)
        errs.append(np.abs(r.positions[-1] - ref.positions[-1]).max()
                    + np.abs(r.twists[-1] - ref.twists[-1]).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.35), orders


def test_fixed_and_adaptive_agree():
    v, ctl = _reference_case()
    kw = {"initial_twist": [0.2, 0.1, -0.1, 0.3, -0.2, 0.5], "record_dt": 0.5}
    a = simulate(v, 10.0, ctl, dt=0.01, **kw)
    b = simulate(v, 10.0, ctl, method="RK45", rtol=1e-10, atol=1e-12, **kw)
    np.testing.assert_allclose(a.t, b.t)
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-7)
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-7)
    np.testing.assert_allclose(a.twists, b.twists, atol=1e-7)


def test_piecewise_constant_schedule_is_exact_at_switches():
    """A heave step schedule: integrating across switch times loses no accuracy."""
    m, d3 = 100.0, 40.0
    v = make_vehicle(mass=m, added_mass=(0, 0, 0, 0, 0, 0), quadratic=(0, 0, d3, 0, 0, 0))
    sched = piecewise_constant([0.0, 1.37, 2.91], [[0, 0, 30, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                                                    [0, 0, 0, 0, 0, 0]])
    a = simulate(v, 5.0, sched, dt=0.05)
    b = simulate(v, 5.0, sched, method="DOP853", rtol=1e-12, atol=1e-13, record_dt=0.05)
    np.testing.assert_allclose(a.twists[-1], b.twists[-1], atol=1e-9)
    # the held values are reported at the recorded times
    assert a.wrenches[np.searchsorted(a.t, 1.0), 2] == 30.0
    assert a.wrenches[np.searchsorted(a.t, 2.0), 2] == 0.0


def test_current_moves_the_water_frame_only():
    """Galilean check: in a uniform current the motion relative to the water is the
    still-water motion; the earth-frame path is shifted by v_c t."""
    v, ctl = _reference_case()
    vc = np.array([0.4, -0.2, 0.1])
    r0 = rotation_from_euler(0.1, -0.2, 0.7)
    xi0 = np.array([0.2, 0.1, -0.1, 0.3, -0.2, 0.5])
    still = simulate(v, 6.0, ctl, initial_pose=(r0, np.zeros(3)), initial_twist=xi0,
                     record_dt=0.5)
    moving = simulate(ModelParameters.from_vehicle(v, current=vc), 6.0, ctl,
                      initial_pose=(r0, np.zeros(3)),
                      initial_twist=xi0 + np.concatenate([r0.T @ vc, np.zeros(3)]),
                      record_dt=0.5)
    np.testing.assert_allclose(moving.rotations, still.rotations, atol=1e-10)
    np.testing.assert_allclose(moving.positions, still.positions + still.t[:, None] * vc,
                               atol=1e-9)


def test_batch_matches_single_runs(rng):
    vs = [make_vehicle(mass=10 + k, buoyancy=(10 + k) * 9.81 + k, cb=(0, 0, -0.01 * k),
                       quadratic=(k, 1, 2, 0.1, 0.2, 0.3)) for k in range(4)]
    batch = ModelParameters.stack([ModelParameters.from_vehicle(v) for v in vs])
    xi0 = rng.normal(scale=0.3, size=(4, 6))
    w = np.array([1.0, 0, 2, 0, 0.1, 0])
    res = simulate_batch(batch, 3.0, w, initial_twist=xi0, dt=0.01, record_dt=0.5)
    assert res.success.all()
    for k, v in enumerate(vs):
        single = simulate(v, 3.0, w, initial_twist=xi0[k], dt=0.01, record_dt=0.5)
        np.testing.assert_allclose(res.positions[k], single.positions, atol=1e-12)
        np.testing.assert_allclose(res.twists[k], single.twists, atol=1e-12)
    final = simulate_batch(batch, 3.0, w, initial_twist=xi0, dt=0.01, record="final")
    np.testing.assert_allclose(final.positions[:, -1], res.positions[:, -1], atol=1e-12)


def test_divergence_is_reported_not_returned_silently():
    v = make_vehicle()
    res = simulate(v, 5.0, wrench_function(lambda t: [np.exp(20 * t), 0, 0, 0, 0, 0]),
                   dt=0.01)
    assert res.status == "diverged" and not res.success
    assert "t =" in res.message
    assert np.all(np.isfinite(res.twists))
    nan_res = simulate(v, 1.0, wrench_function(lambda t: [np.nan if t > 0.5 else 0] * 6))
    assert nan_res.status == "diverged" and "NaN" in nan_res.message
    batch = ModelParameters.stack([ModelParameters.from_vehicle(v)] * 3)

    def w(t):
        out = np.zeros((3, 6))
        out[1, 0] = np.exp(20 * t)
        return out

    b = simulate_batch(batch, 5.0, wrench_function(w), dt=0.01)
    assert list(b.status) == ["success", "diverged", "success"]



def test_a_single_run_is_a_batch_of_one():
    """simulate (rkmk4) and simulate_batch step through the same loop: a run equals the
    one member of a batch of one, open loop and with state feedback."""
    from geoauv.simulation import ControlInput

    v = make_vehicle(added_mass=(5, 8, 12, 0.2, 0.4, 0.3), quadratic=(10, 12, 15, 1, 1, 1),
                     cb=(0, 0, -0.02))
    one = ModelParameters.from_vehicle(v).batched(1)
    w = piecewise_constant([0.0, 0.7], [[1.0, 0, 2, 0, 0.1, 0], [0, 1, 0, 0.2, 0, 0]])
    fb = ControlInput(w.wrench, w.breakpoints, feedback=lambda t, r, b, x: -2.0 * x)
    for control in (w, fb):
        single = simulate(v, 1.5, control, initial_twist=[0.2, 0, 0, 0, 0.1, 0], dt=0.01,
                          record_dt=0.1)
        batch = simulate_batch(one, 1.5, ControlInput(
            w.wrench, w.breakpoints,
            feedback=None if control is w else lambda t, r, b, x: -2.0 * x),
            initial_twist=[0.2, 0, 0, 0, 0.1, 0], dt=0.01, record_dt=0.1)
        member = batch.member(0)
        for name in ("t", "positions", "rotations", "twists", "wrenches"):
            assert np.array_equal(getattr(single, name), getattr(member, name)), name


def test_a_closed_loop_batch_that_diverges_everywhere_records_frozen_states():
    """Once every member has diverged the stepping stops; the records after that hold
    each member's last good state (as while some are still alive)."""
    from geoauv.simulation import ControlInput

    batch = ModelParameters.from_vehicle(make_vehicle()).batched(2)
    res = simulate_batch(batch, 2.0, ControlInput(lambda t: np.zeros(6), np.zeros(0),
                                                  feedback=lambda t, r, b, x: 1e5 * (1 + t)
                                                  * np.ones((2, 6))),
                         dt=0.05, max_speed=50.0, record_dt=0.1)
    assert list(res.status) == ["diverged", "diverged"]
    assert np.all(np.isfinite(res.twists))
    assert np.array_equal(res.twists[:, 1:], np.broadcast_to(res.twists[:, 1:2],
                                                             res.twists[:, 1:].shape))
    assert np.all(np.abs(res.twists) <= 50.0)

def _zero_crossing_period(t, x):
    s = np.sign(x)
    idx = np.flatnonzero(s[:-1] * s[1:] < 0)
    # linear interpolation of the crossing times
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return 2.0 * np.mean(np.diff(tc))


def test_odin_pitch_oscillation_period_matches_small_angle_formula():
    """CG below CB: a stable pitch oscillation with period 2π√(j2 / (B |z_B|))."""
    from geoauv import load_vehicle

    v = load_vehicle("odin")
    j2 = v.metric[4, 4]
    period = 2 * np.pi * np.sqrt(j2 / (v.buoyancy * abs(v.cb[2])))
    theta0 = np.radians(1.0)
    res = simulate(v, 4 * period, None, initial_pose=(rotation_from_euler(0, theta0, 0),
                                                      np.zeros(3)), dt=0.005, record_dt=0.005)
    pitch = res.euler[:, 1]
    assert np.abs(pitch).max() <= theta0 * (1 + 1e-6)  # drag only removes energy
    assert _zero_crossing_period(res.t, pitch) == pytest.approx(period, rel=0.01)
    # without drag and with W = B, the small-angle period is matched closely
    from dataclasses import replace

    from geoauv.vehicle.model import QuadraticDamping

    ideal = replace(v, weight=v.buoyancy, quadratic_damping=QuadraticDamping(np.zeros(6)))
    res = simulate(ideal, 4 * period, None, initial_pose=(rotation_from_euler(0, theta0, 0),
                                                          np.zeros(3)), dt=0.005,
                   record_dt=0.005)
    assert _zero_crossing_period(res.t, res.euler[:, 1]) == pytest.approx(period, rel=1e-3)


def test_simulate_is_a_function_and_its_module_has_its_own_name():
    import importlib
    import inspect

    import geoauv
    import geoauv.simulation

    assert inspect.isfunction(geoauv.simulation.simulate)
    assert geoauv.simulate is geoauv.simulation.simulate is simulate
    module = importlib.import_module("geoauv.simulation.simulator")
    assert module.simulate is simulate and module.simulate_batch is simulate_batch


@pytest.mark.parametrize("offset", [1e-13, -1e-13])
def test_thrust_switches_off_the_grid_are_exact_step_boundaries(offset):
    """Issue 19 item 5: a schedule switch a hair (1e-13 s) off a grid point is a step
    boundary of its own (the step is split there, not the switch moved onto the grid
    point), so the fixed-step flight agrees with scipy's solve_ivp integrating each
    constant-thrust segment to 1e-9 m (a switch moved onto the grid point makes the
    first stage of the next step read the old thrust: 1.3e-4 m off)."""
    from scipy.integrate import solve_ivp

    from geoauv import load_vehicle
    from geoauv.dynamics.compiled import pack
    from geoauv.geometry.rotations import quaternion_from_rotation, rotation_from_quaternion
    from geoauv.simulation import kernels, thruster_input

    v = load_vehicle("bluerov2-heavy")
    rng = np.random.default_rng(5)
    switches = np.arange(0.25, 3.0, 0.25) + offset
    times = np.concatenate([[0.0], switches])
    lo, hi = v.thrust_limits
    forces = rng.uniform(0.4 * lo, 0.4 * hi, size=(times.size, v.n_thrusters))
    ctl = thruster_input(v.thruster_matrix, forces, times, limits=v.thrust_limits)
    dt, duration = 0.001, 3.0      # fine enough that RKMK4's own error is ~1e-10 m
    grid_pts = np.linspace(0.0, duration, 3001)
    assert np.min(np.abs(switches[:, None] - grid_pts[None, :])) < 2e-13
    sim = simulate(v, duration, ctl, dt=dt, record_dt=duration)
    # the reference: each segment of constant thrust with solve_ivp (DOP853), the
    # state (b, q, ξ) and its right-hand side the model's compiled quat_rhs
    rows, tx, ty, tn, flags = pack(ModelParameters.from_vehicle(v))
    y = np.concatenate([np.zeros(3), quaternion_from_rotation(np.eye(3)), np.zeros(6)])
    edges = np.concatenate([times, [duration]])
    for k in range(times.size):
        w = np.ascontiguousarray(np.clip(forces[k], lo, hi) @ v.thruster_matrix.T)

        def rhs(t, yy, w=w):
            out = np.empty(13)
            kernels.quat_rhs(rows[0], tx, ty, tn, flags, np.ascontiguousarray(yy), w, out)
            return out

        sol = solve_ivp(rhs, (edges[k], edges[k + 1]), y, method="DOP853", rtol=1e-13,
                        atol=1e-15)
        y = sol.y[:, -1]
    assert np.linalg.norm(sim.positions[-1] - y[:3]) < 1e-9
    r_ref = rotation_from_quaternion(y[3:7] / np.linalg.norm(y[3:7]))
    assert np.abs(sim.rotations[-1] - r_ref).max() < 1e-9
