"""The compiled model and stepping core pinned against independent references.

The references here are written in plain numpy/scipy in a different form from the
kernels (6×6 matrices of the Fossen form, scipy's expm and solve_ivp), so that the speed
work of the compiled core cannot drift its correctness.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from geoauv import load_vehicle
from geoauv.dynamics import ModelParameters, body_acceleration, inverse_dynamics
from geoauv.geometry import hat
from geoauv.simulation import ControlInput, simulate, simulate_batch
from geoauv.simulation.integrators import rkmk4_step


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _ad(xi):
    """ad_ξ as a 6×6 matrix for ξ = (ν, Ω): [[Ω̂, ν̂], [0, Ω̂]]."""
    out = np.zeros((6, 6))
    out[:3, :3] = _skew(xi[3:])
    out[:3, 3:] = _skew(xi[:3])
    out[3:, 3:] = _skew(xi[3:])
    return out


def _reference_acceleration(v, params, rot, xi, w):
    """G⁻¹ (ad_ξᵀ M_RB ξ + ad_ξrᵀ M_A ξr − M_A (Ω × ν_c, 0) − D_L ξr − D_Q(ξr) + w_rest + w),
    matrices built explicitly, drag tables through numpy.interp."""
    mrb, ma = params.rigid_metric, params.added_mass
    nu_c = rot.T @ params.current
    rel = xi - np.concatenate([nu_c, np.zeros(3)])
    d = params.quadratic.copy()
    for axis, (s, vals) in params.drag_tables.items():
        d[axis] = params.drag_scale[axis] * np.interp(abs(rel[axis]), s, vals)
    down = rot.T @ np.array([0.0, 0.0, 1.0])
    rest = np.concatenate([(params.weight - params.buoyancy) * down,
                           np.cross(params.cg, params.weight * down)
                           - np.cross(params.cb, params.buoyancy * down)])
    rhs = (_ad(xi).T @ (mrb @ xi) + _ad(rel).T @ (ma @ rel)
           - ma @ np.concatenate([np.cross(xi[3:], nu_c), np.zeros(3)])
           - params.linear_damping @ rel - d * rel * np.abs(rel) + rest + w)
    return np.linalg.solve(mrb + ma, rhs)


def _random_rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_compiled_model_matches_matrix_form(name):
    rng = np.random.default_rng(3)
    v = load_vehicle(name)
    params = ModelParameters.from_vehicle(v, current=[0.2, -0.1, 0.05])
    params = params.with_batched(cg=np.array([[0.01, -0.02, 0.03]]))  # CG ≠ CB
    params = params.take(0)
    for _ in range(20):
        rot = _random_rotation(rng)
        xi = rng.normal(size=6) * 0.7
        w = rng.normal(size=6) * 10
        got = body_acceleration(params, rot, xi, w)
        want = _reference_acceleration(v, params, rot, xi, w)
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
        # the inverse dynamics is its exact inverse
        assert np.allclose(inverse_dynamics(params, rot, xi, got), w, rtol=1e-11, atol=1e-10)


def test_drag_coefficients_match_numpy_interp():
    v = load_vehicle("odin")
    p = ModelParameters.from_vehicle(v)
    speeds = np.linspace(-3, 3, 61)[:, None] * np.ones(6)
    got = p.drag_coefficients(speeds)
    want = np.broadcast_to(p.quadratic, speeds.shape).copy()
    for axis, (s, d) in p.drag_tables.items():
        want[:, axis] = p.drag_scale[axis] * np.interp(np.abs(speeds[:, axis]), s, d)
    assert np.array_equal(got, want)


def test_rkmk4_step_of_a_constant_twist_is_the_exponential():
    xi = np.array([0.3, -0.2, 0.1, 0.4, 0.7, -0.5])
    r, b, x = rkmk4_step(lambda t, r, b, x: np.zeros(6), 0.0, 0.8, np.eye(3), np.zeros(3), xi)
    g = expm(0.8 * hat(xi))
    assert np.allclose(r, g[:3, :3], atol=1e-13)
    assert np.allclose(b, g[:3, 3], atol=1e-13)
    assert np.array_equal(x, xi)


def test_compiled_rkmk4_matches_scipy_on_an_independent_rhs():
    """simulate (compiled RKMK4) against solve_ivp on (b, R, ξ) with the matrix-form model."""
    rng = np.random.default_rng(5)
    v = load_vehicle("odin")
    params = ModelParameters.from_vehicle(v, current=[0.1, 0.05, 0.0])
    r0 = _random_rotation(rng)
    xi0 = rng.normal(size=6) * 0.3

    def wrench(t):
        return np.array([5 * np.sin(t), 2.0, 10 * np.cos(2 * t), 0.5, -1.0, 0.3 * t])

    def rhs(t, y):
        rot = y[3:12].reshape(3, 3)
        xi = y[12:]
        return np.concatenate([rot @ xi[:3], (rot @ _skew(xi[3:])).ravel(),
                               _reference_acceleration(v, params, rot, xi, wrench(t))])

    sol = solve_ivp(rhs, (0, 3), np.concatenate([np.zeros(3), r0.ravel(), xi0]),
                    rtol=1e-11, atol=1e-12, t_eval=[3.0], method="DOP853")
    sim = simulate(params, 3.0, wrench, initial_pose=(r0, np.zeros(3)), initial_twist=xi0,
                   dt=0.002, record_dt=3.0)
    assert sim.success
    assert np.allclose(sim.positions[-1], sol.y[:3, -1], atol=1e-8)
    assert np.allclose(sim.rotations[-1], sol.y[3:12, -1].reshape(3, 3), atol=1e-8)
    assert np.allclose(sim.twists[-1], sol.y[12:, -1], atol=1e-8)
    # the adaptive path (compiled quaternion RHS) agrees too
    ad = simulate(params, 3.0, wrench, initial_pose=(r0, np.zeros(3)), initial_twist=xi0,
                  method="DOP853", rtol=1e-11, atol=1e-12, record_dt=3.0)
    assert np.allclose(ad.positions[-1], sol.y[:3, -1], atol=1e-8)
    assert np.allclose(ad.twists[-1], sol.y[12:, -1], atol=1e-8)


def test_batch_of_different_vehicles_equals_single_runs():
    rng = np.random.default_rng(7)
    p = ModelParameters.from_vehicle(load_vehicle("bluerov2-heavy"))
    n = 5
    bp = p.batched(n).with_batched(
        added_mass=p.added_mass * (1 + 0.1 * rng.normal(size=(n, 1, 1))),
        drag_scale=1 + 0.2 * rng.normal(size=(n, 6)), current=rng.normal(size=(n, 3)) * 0.1)
    w = rng.normal(size=(n, 6)) * 5
    xi0 = rng.normal(size=(n, 6)) * 0.2
    batch = simulate_batch(bp, 1.5, w, initial_twist=xi0, dt=0.01, record_dt=0.5)
    for i in range(n):
        one = simulate(bp.take(i), 1.5, w[i], initial_twist=xi0[i], dt=0.01, record_dt=0.5)
        assert np.allclose(batch.positions[i], one.positions, rtol=0, atol=1e-12)
        assert np.allclose(batch.twists[i], one.twists, rtol=0, atol=1e-12)


def test_feedback_and_open_loop_paths_agree():
    """A feedback that only adds a constant equals the same constant in the open-loop path
    (the stage-wise path and the block kernel run the same scheme)."""
    v = load_vehicle("odin")
    w = np.array([3.0, 0, 5.0, 0, 0.5, 0])
    open_loop = simulate(v, 2.0, w, dt=0.01, record_dt=0.5)
    closed = simulate(v, 2.0, ControlInput(lambda t: np.zeros(6), np.zeros(0),
                                           feedback=lambda t, r, b, x: w), dt=0.01,
                      record_dt=0.5)
    assert np.array_equal(open_loop.positions, closed.positions)
    assert np.array_equal(open_loop.twists, closed.twists)


@pytest.mark.parametrize("method", ["rkmk4", "RK45", "Radau"])
def test_every_integrator_stops_on_divergence(method):
    v = load_vehicle("odin")
    res = simulate(v, 1.0, [1e308, 0, 0, 0, 0, 0], method=method)
    assert res.status == "diverged"
    assert res.message
    assert np.all(np.isfinite(res.twists))


def test_adaptive_speed_bound_and_unknown_method():
    v = load_vehicle("odin")
    res = simulate(v, 5.0, [2000.0, 0, 0, 0, 0, 0], method="RK45", max_speed=0.5)
    assert res.status == "diverged" and "twist exceeded" in res.message
    assert np.abs(res.twists).max() <= 0.5
    from geoauv.errors import InputError

    with pytest.raises(InputError, match="method: expected 'rkmk4' or one of RK23"):
        simulate(v, 1.0, None, method="bogus")


def test_json_output_of_a_diverged_result_has_nulls(capsys):
    from geoauv.cli.common import print_json

    print_json({"max_speed": float("inf"), "final": [1.0, float("nan")]})
    out = json.loads(capsys.readouterr().out)
    assert out == {"max_speed": None, "final": [1.0, None]}
