"""Tests of geoauv.actuation: allocation, attainable set, command maps, PWM, schedules,
export and effort."""

from __future__ import annotations

import csv
import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, minimize

from geoauv.actuation import (
    ALLOCATION_METHODS,
    ARDUSUB_VECTORED6DOF,
    ARDUSUB_VECTORED6DOF_FACTORS,
    ArduSubMotor,
    actuation_energy,
    allocate,
    allocation_matrix,
    ardusub_pwm,
    command_schedule,
    command_to_thrust,
    derive_ardusub_mapping,
    discretise,
    is_attainable,
    max_wrench_along,
    normalised_from_pwm,
    pwm_from_normalised,
    thrust_range,
    thrust_squared_integral,
    thrust_to_command,
    thrust_to_command_detail,
    write_command_csv,
    write_command_json,
)
from geoauv.errors import InfeasibleError, InputError, ScheduleError
from geoauv.mission.stepping import SampledFlight, choose_step, discretisation_error
from geoauv.vehicle import load_vehicle
from geoauv.vehicle.model import CommandMap

ODIN = load_vehicle("odin")
ROV = load_vehicle("bluerov2-heavy")
VEHICLES = {"odin": ODIN, "bluerov2-heavy": ROV}

fractions = st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8)


def _rel_residual(b, u, w):
    return np.linalg.norm(b @ u - w) / max(1.0, np.linalg.norm(w))


# ---------------------------------------------------------------------------
# allocation
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(VEHICLES))
@settings(max_examples=60, deadline=None)
@given(frac=fractions)
def test_allocation_reproduces_attainable_wrenches_within_bounds(name, frac):
    v = VEHICLES[name]
    b = v.thruster_matrix
    lo, hi = v.thrust_limits
    u = lo + np.asarray(frac) * (hi - lo)
    w = b @ u
    a = allocate(v, w)
    f = a.forces[0]
    assert a.attainable[0]
    assert a.status in ("ok", "saturated")
    assert _rel_residual(b, f, w) <= 1e-9
    assert np.all(f >= lo) and np.all(f <= hi)
    # minimum norm among the feasible forces: never larger than the witness u
    assert np.linalg.norm(f) <= np.linalg.norm(u) + 1e-9


@pytest.mark.parametrize("name", sorted(VEHICLES))
@settings(max_examples=40, deadline=None)
@given(frac=fractions, failed=st.sets(st.integers(0, 7), min_size=1, max_size=2))
def test_failed_thrusters_get_zero_and_the_others_reproduce(name, frac, failed):
    v = VEHICLES[name]
    b = v.thruster_matrix
    lo, hi = v.thrust_limits
    u = lo + np.asarray(frac) * (hi - lo)
    u[list(failed)] = 0.0
    w = b @ u
    working = [k for k in range(8) if k not in failed]
    a = allocate(v, w, working=working)
    assert np.all(a.forces[0, list(failed)] == 0.0)
    assert a.attainable[0]
    assert _rel_residual(b, a.forces[0], w) <= 1e-9
    assert np.all(a.forces[0] >= lo) and np.all(a.forces[0] <= hi)
    assert a.working == tuple(working)


def test_bounded_solution_is_the_minimum_norm_one():
    """Compare with an independent QP solve (SLSQP) on saturated but attainable wrenches."""
    rng = np.random.default_rng(7)
    b = ROV.thruster_matrix
    lo, hi = ROV.thrust_limits
    checked = 0
    while checked < 8:
        u = rng.uniform(lo, hi)
        u[rng.choice(8, 3, replace=False)] = hi[0]
        w = b @ u
        a = allocate(ROV, w)
        if not a.saturated.any():
            continue
        res = minimize(lambda x: 0.5 * x @ x, u, jac=lambda x: x, method="SLSQP",
                       bounds=list(zip(lo, hi, strict=True)),
                       constraints=[{"type": "eq", "fun": lambda x, w=w: b @ x - w,
                                     "jac": lambda x: b}],
                       options={"ftol": 1e-12, "maxiter": 1000})
        x = np.clip(res.x, lo, hi)
        assert np.linalg.norm(b @ x - w) < 1e-6  # SLSQP found a feasible point
        assert np.linalg.norm(a.forces[0]) <= np.linalg.norm(x) + 1e-8
        np.testing.assert_allclose(a.forces[0], x, atol=1e-4)
        assert a.status == "saturated"
        checked += 1


def test_odin_heave_saturation_by_hand():
    """Four vertical thrusters (T5–T8, +z, ±20 N): 100 N of heave asks 25 N of each,
    they stop at 20 N (excess 5 N), 80 N is produced and 20 N of heave is missing."""
    a = allocate(ODIN, [0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(a.forces[0], [0, 0, 0, 0, 20, 20, 20, 20], atol=1e-12)
    np.testing.assert_allclose(a.unconstrained[0, 4:], 25.0, rtol=1e-12)
    np.testing.assert_allclose(a.residual[0], [0, 0, 20.0, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(a.achieved[0, 2], 80.0, rtol=1e-12)
    assert not a.attainable[0]
    assert a.status == "unattainable"
    assert a.max_residual == pytest.approx(20.0, abs=1e-9)
    assert [s.name for s in a.saturations] == ["T5", "T6", "T7", "T8"]
    for s in a.saturations:
        assert s.side == "max"
        assert s.requested == pytest.approx(25.0, abs=1e-9)
        assert s.limit == 20.0
        assert s.excess == pytest.approx(5.0, abs=1e-9)
    doc = a.to_json()
    json.dumps(doc, allow_nan=False)
    assert doc["saturations"][0]["number"] == 5


def test_saturation_events_are_contiguous_intervals():
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    heave = [50.0, 90.0, 100.0, 70.0, 100.0]  # per thruster 12.5, 22.5, 25, 17.5, 25
    w = np.zeros((5, 6))
    w[:, 2] = heave
    a = allocate(ODIN, w, times=t)
    t5 = [s for s in a.saturations if s.name == "T5"]
    assert [(s.start, s.end, s.samples) for s in t5] == [(1.0, 2.0, 2), (4.0, 4.0, 1)]
    assert t5[0].time == 2.0
    assert t5[0].excess == pytest.approx(5.0)
    assert len(a.saturations) == 8
    assert list(a.sample_status) == ["ok", "unattainable", "unattainable", "ok",
                                     "unattainable"]


def test_redistribution_when_min_norm_violates_a_bound():
    """Three surge thrusters, bounds ±10, ±10, ±1 N; 15 N of surge: min-norm 5, 5, 5
    violates the third, the bounded minimum-norm answer is 7, 7, 1."""
    b = np.zeros((6, 3))
    b[0] = 1.0
    limits = (np.array([-10.0, -10.0, -1.0]), np.array([10.0, 10.0, 1.0]))
    a = allocate(b, [15.0, 0, 0, 0, 0, 0], limits=limits)
    np.testing.assert_allclose(a.forces[0], [7.0, 7.0, 1.0], atol=1e-12)
    assert a.attainable[0] and a.status == "saturated"
    (s,) = a.saturations
    assert (s.thruster, s.requested, s.limit) == (2, pytest.approx(5.0), 1.0)
    assert s.excess == pytest.approx(4.0)
    # the naive alternatives
    clip = allocate(b, [15.0, 0, 0, 0, 0, 0], limits=limits, method="clip")
    np.testing.assert_allclose(clip.forces[0], [5.0, 5.0, 1.0])
    assert clip.status == "unattainable"
    pinv = allocate(b, [15.0, 0, 0, 0, 0, 0], limits=limits, method="pinv")
    np.testing.assert_allclose(pinv.forces[0], [5.0, 5.0, 5.0])


def test_unattainable_wrench_gets_the_smallest_forces_for_the_best_wrench():
    # heave is cut at 80 N; the surge and yaw part is still produced, by the same
    # (minimum-norm) horizontal forces as on its own
    a = allocate(ODIN, [30.0, 0, 100.0, 0, 0, 5.0])
    alone = allocate(ODIN, [30.0, 0, 0, 0, 0, 5.0])
    np.testing.assert_allclose(a.achieved[0], [30.0, 0, 80.0, 0, 0, 5.0], atol=1e-9)
    np.testing.assert_allclose(a.forces[0, :4], alone.forces[0, :4], atol=1e-9)
    np.testing.assert_allclose(a.forces[0, 4:], 20.0)


def test_wrench_outside_the_span_is_least_squares():
    # ODIN without its vertical thrusters cannot heave at all
    a = allocate(ODIN, [10.0, 0, 5.0, 0, 0, 0], working=[0, 1, 2, 3])
    np.testing.assert_allclose(a.achieved[0], [10.0, 0, 0, 0, 0, 0], atol=1e-9)
    assert a.status == "unattainable"
    assert np.all(a.forces[0, 4:] == 0.0)


def test_allocation_matrix_is_method_pinv_and_methods_are_a_registry():
    """The pseudo-inverse map used by feedback control is the allocator's "pinv" method,
    and a new method is one function and one registry entry."""
    rng = np.random.default_rng(1)
    w = rng.normal(size=(25, 6)) * 30.0
    working = [0, 1, 2, 4, 5, 6]
    a = allocation_matrix(ODIN, working=working)
    assert a.shape == (8, 6) and not np.any(a[[3, 7]])
    np.testing.assert_allclose(w @ a.T, allocate(ODIN, w, working=working,
                                                 method="pinv").forces, atol=1e-12)
    assert set(ALLOCATION_METHODS) >= {"auto", "pinv", "clip"}

    def zero(solver, wrenches, minimum_norm, tol):
        return np.zeros_like(minimum_norm)

    ALLOCATION_METHODS["zero"] = zero
    try:
        out = allocate(ODIN, w, method="zero")
        assert not np.any(out.forces) and out.method == "zero"
        assert out.status == "unattainable"
    finally:
        del ALLOCATION_METHODS["zero"]


def test_allocate_validates_inputs():
    with pytest.raises(InputError, match=r"wrench: expected an array of shape \(6,\)"):
        allocate(ODIN, [1.0, 2.0])
    with pytest.raises(InputError, match="working: expected 0-based thruster indices"):
        allocate(ODIN, np.zeros(6), working=[8])
    with pytest.raises(InputError, match="method: expected one of"):
        allocate(ODIN, np.zeros(6), method="magic")
    with pytest.raises(ValueError, match="times: expected strictly increasing"):
        allocate(ODIN, np.zeros((2, 6)), times=[1.0, 1.0])


# ---------------------------------------------------------------------------
# attainable set
# ---------------------------------------------------------------------------
def test_max_wrench_odin_heave_is_80_newtons():
    scale, forces = max_wrench_along(ODIN, [0, 0, 1.0, 0, 0, 0])
    assert scale == pytest.approx(80.0, rel=1e-9)
    np.testing.assert_allclose(forces, [0, 0, 0, 0, 20, 20, 20, 20], atol=1e-9)
    down, _ = max_wrench_along(ODIN, [0, 0, -1.0, 0, 0, 0])
    assert down == pytest.approx(80.0, rel=1e-9)
    # with 30 N of heave already needed (offset), 50 N more is left
    more, _ = max_wrench_along(ODIN, [0, 0, 1.0, 0, 0, 0], offset=[0, 0, 30.0, 0, 0, 0])
    assert more == pytest.approx(50.0, rel=1e-9)
    # one vertical thruster failed: 60 N of pure heave would need a pitch moment
    # the others cannot cancel; the opposite thruster must match it, 40 N remain
    failed, _ = max_wrench_along(ODIN, [0, 0, 1.0, 0, 0, 0],
                                 working=[0, 1, 2, 3, 5, 6, 7])
    assert failed == pytest.approx(40.0, rel=1e-9)


def test_max_wrench_bluerov_surge_matches_vertex_hull():
    direction = np.array([1.0, 0, 0, 0, 0, 0])
    scale, forces = max_wrench_along(ROV, direction)
    b = ROV.thruster_matrix
    lo, hi = ROV.thrust_limits
    # independent: the zonotope is the convex hull of the 256 images of the box's
    # vertices; maximise t with t e1 = Σ λ_j v_j, Σ λ_j = 1, λ ≥ 0
    verts = np.array([b @ np.where(np.array(s), hi, lo)
                      for s in itertools.product([0, 1], repeat=8)])
    m = verts.shape[0]
    a_eq = np.vstack([np.hstack([verts.T, -direction[:, None]]),
                      np.hstack([np.ones((1, m)), np.zeros((1, 1))])])
    b_eq = np.concatenate([np.zeros(6), [1.0]])
    c = np.zeros(m + 1)
    c[-1] = -1.0
    res = linprog(c, A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * (m + 1), method="highs")
    assert res.status == 0
    assert scale == pytest.approx(res.x[-1], rel=1e-7)
    # four horizontal T200s at 45°: close to 4 × 30.4 N × cos 45° = 86.0 N
    assert scale == pytest.approx(4 * 30.4 / np.sqrt(2), rel=1e-3)
    np.testing.assert_allclose(b @ forces, scale * direction, atol=1e-7)
    assert np.all(forces >= lo - 1e-12) and np.all(forces <= hi + 1e-12)


def test_is_attainable_and_infeasible_offset():
    assert is_attainable(ODIN, [0, 0, 80.0, 0, 0, 0])
    assert not is_attainable(ODIN, [0, 0, 80.001, 0, 0, 0])
    with pytest.raises(InfeasibleError, match="offset"):
        max_wrench_along(ODIN, [1.0, 0, 0, 0, 0, 0], offset=[0, 0, 81.0, 0, 0, 0])
    unbounded, _ = max_wrench_along(np.eye(6), [1.0, 0, 0, 0, 0, 0])
    assert unbounded == float("inf")


# ---------------------------------------------------------------------------
# command maps and PWM
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_command_maps_round_trip_monotonic_and_end_points(name):
    v = VEHICLES[name]
    lo, hi = v.thrust_limits
    for k, th in enumerate(v.thrusters):
        cmap = th.command_map
        f = np.linspace(lo[k], hi[k], 2001)
        u = thrust_to_command(cmap, f)
        np.testing.assert_allclose(command_to_thrust(cmap, u), f, rtol=0, atol=1e-9)
        assert np.all(np.diff(u) > 0)
        assert np.all(np.diff(command_to_thrust(cmap, np.linspace(*cmap.command_range, 500)))
                      >= 0)
        assert thrust_to_command(cmap, 0.0) == 0.0
        f_lo, f_hi = thrust_range(cmap)
        assert f_lo <= lo[k] + 1e-9 and f_hi >= hi[k] - 1e-9
        ends = command_to_thrust(cmap, np.array(cmap.command_range))
        np.testing.assert_allclose(ends, [f_lo, f_hi])
        np.testing.assert_allclose(thrust_to_command(cmap, [f_lo, f_hi]), cmap.command_range,
                                   atol=1e-12)
    if name == "odin":  # the table's ends are the thrust limits: ±20 N at ±3 V
        cmap = v.thrusters[0].command_map
        np.testing.assert_array_equal(thrust_to_command(cmap, [-20.0, 20.0]), [-3.0, 3.0])
        np.testing.assert_allclose(thrust_to_command(cmap, 5.0), 1.5)
    else:  # F(±0.9716) = ±30.6218 N ≥ the ±30.4 N limits (see the preset's note)
        cmap = v.thrusters[0].command_map
        assert thrust_range(cmap)[1] == pytest.approx(30.6218, abs=1e-3)
        u = thrust_to_command(cmap, 30.4)
        assert 0.9 < u < 0.9716


def test_thrust_beyond_the_map_is_clipped_and_flagged():
    cmap = ODIN.thrusters[0].command_map
    d = thrust_to_command_detail(cmap, [-25.0, 0.0, 25.0])
    np.testing.assert_array_equal(d.command, [-3.0, 0.0, 3.0])
    np.testing.assert_array_equal(d.clipped, [True, False, True])
    np.testing.assert_array_equal(d.thrust, [-20.0, 0.0, 20.0])
    assert command_to_thrust(cmap, 4.0) == 20.0  # commands are clipped to the range


def test_deadband_forward_and_inverse():
    # flat deadband in the table (−0.5..0.5 V) and a declared deadband (−1, 1) V
    cmap = CommandMap("table", "V", (-3.0, 3.0), (-3.0, -1.0, -0.5, 0.5, 1.0, 3.0),
                      (-20.0, -3.0, 0.0, 0.0, 3.0, 20.0), deadband=(-1.0, 1.0))
    np.testing.assert_array_equal(command_to_thrust(cmap, [-0.99, 0.0, 0.7]), 0.0)
    assert command_to_thrust(cmap, 1.0) == 3.0  # the edge of the open interval
    d = thrust_to_command_detail(cmap, [0.0, 1.0, -2.0, 3.0, 10.0])
    np.testing.assert_allclose(d.command, [0.0, 1.0, -1.0, 1.0, 1.0 + 7.0 / 17.0 * 2.0])
    np.testing.assert_array_equal(d.gap, [False, True, True, False, False])
    np.testing.assert_allclose(d.thrust, [0.0, 3.0, -3.0, 3.0, 10.0])
    f = np.concatenate([np.linspace(-20, -3, 50), np.linspace(3, 20, 50)])
    np.testing.assert_allclose(command_to_thrust(cmap, thrust_to_command(cmap, f)), f,
                               atol=1e-9)
    # a flat part without a declared deadband: thrust 0 maps to command 0
    flat = CommandMap("table", "V", (-3.0, 3.0), (-3.0, -0.5, 0.5, 3.0),
                      (-20.0, 0.0, 0.0, 20.0))
    assert thrust_to_command(flat, 0.0) == 0.0
    assert thrust_to_command(flat, 8.0) == pytest.approx(0.5 + 1.0)
    # a polynomial with a deadband
    poly = CommandMap("polynomial", "normalised", (-1.0, 1.0), coefficients=(0.0, 10.0),
                      deadband=(-0.1, 0.1))
    np.testing.assert_allclose(thrust_to_command(poly, [0.5, 2.0, -5.0]), [0.1, 0.2, -0.5],
                               atol=1e-12)


def test_non_monotonic_polynomial_is_refused():
    bad = CommandMap("polynomial", "normalised", (-1.0, 1.0), coefficients=(0.0, 1.0, 0.0, -3.0))
    with pytest.raises(InputError, match="coefficients: expected thrust non-decreasing"):
        thrust_to_command(bad, 0.1)


def test_pwm_from_normalised():
    np.testing.assert_array_equal(pwm_from_normalised([-1.0, 0.0, 1.0]), [1100, 1500, 1900])
    np.testing.assert_array_equal(pwm_from_normalised([-2.0, 0.25, 2.0]), [1100, 1600, 1900])
    np.testing.assert_array_equal(pwm_from_normalised([0.05, -0.05, 0.5], deadband_us=25),
                                  [1500, 1500, 1700])
    np.testing.assert_allclose(
        pwm_from_normalised([0.0, 0.01, -1.0], deadband_us=25, deadband_mode="skip"),
        [1500, 1525 + 3.75, 1100])
    np.testing.assert_allclose(normalised_from_pwm([1100, 1500, 1900, 1600]), [-1, 0, 1, 0.25])


def test_ardusub_mapping_matches_the_preset_geometry():
    assert derive_ardusub_mapping(ROV) == ARDUSUB_VECTORED6DOF
    assert set(ARDUSUB_VECTORED6DOF_FACTORS) == set(range(1, 9))
    u = np.zeros(8)
    u[0] = 0.5   # T1 pushes along (+1, −1, 0)/√2; ArduSub motor 1 is the opposite sense
    u[4] = -0.25
    pwm = ardusub_pwm(ROV, u)
    assert pwm[0] == 1300.0 and pwm[4] == 1600.0
    np.testing.assert_array_equal(pwm[[1, 2, 3, 5, 6, 7]], 1500.0)
    swapped = (ArduSubMotor(1, "T2", 1),)
    assert ardusub_pwm(ROV, u, swapped).tolist() == [1500.0]


# ---------------------------------------------------------------------------
# schedules
# ---------------------------------------------------------------------------
def test_discretise_mean_of_a_ramp_is_the_midpoint_value():
    t = np.linspace(0.0, 4.0, 9)
    w = np.column_stack([2.0 * t + 1.0, -t, np.zeros_like(t), t * 0.5, np.ones_like(t), t])
    grid, values = discretise(t, w, 1.0, "mean")
    np.testing.assert_allclose(grid, [0.0, 1.0, 2.0, 3.0])
    mid = grid + 0.5
    np.testing.assert_allclose(values[:, 0], 2.0 * mid + 1.0, rtol=1e-14)
    np.testing.assert_allclose(values[:, 5], mid, rtol=1e-14)
    grid, held = discretise(t, w, 1.0, "hold")
    np.testing.assert_allclose(held[:, 0], 2.0 * grid + 1.0)
    # a step that does not divide the span: last interval shorter, impulse preserved
    s = np.sin(t)
    grid, v = discretise(t, s, 1.5)
    np.testing.assert_allclose(grid, [0.0, 1.5, 3.0])
    widths = np.diff(np.append(grid, 4.0))
    trapezoid = np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(t))
    assert np.sum(v * widths) == pytest.approx(trapezoid, rel=1e-13)
    with pytest.raises(ScheduleError, match="mode"):
        discretise(t, w, 1.0, "median")


def _wave(duration=6.0, n=61):
    t = np.linspace(0.0, duration, n)
    w = np.zeros((n, 6))
    w[:, 2] = 30.0 * np.sin(2 * np.pi * t / 3.0)
    w[:, 5] = 5.0 * np.cos(2 * np.pi * t / 3.0)
    return t, w


def test_choose_step_keeps_the_error_under_the_bound():
    t, w = _wave()
    choice = choose_step(SampledFlight(ODIN, t, w, dt=0.05), bound_position=1e-3,
                         bound_attitude_deg=0.5, candidates=(1.5, 0.1))
    assert choice.candidates == (0.1, 1.5)
    assert choice.step == 0.1
    assert choice.error is not None and choice.error.within(1e-3, 0.5)
    big = choice.errors[1]
    assert big.step == 1.5
    assert big.position_error > 1e-3 or big.attitude_error_deg > 0.5
    json.dumps(choice.to_json(), allow_nan=False)
    none = choose_step(SampledFlight(ODIN, t, w, dt=0.05), bound_position=0.0,
                       bound_attitude_deg=0.0, candidates=(1.5,))
    assert none.step is None and not none.feasible
    assert (none.status, none.ok, choice.status, choice.ok) == ("infeasible", False,
                                                                "success", True)


def test_discretisation_error_against_a_goal():
    t, w = _wave(3.0, 31)
    goal = (np.eye(3), np.zeros(3))
    err = discretisation_error(SampledFlight(ODIN, t, w, goal=goal, dt=0.05), 0.5, "hold")
    assert err.continuous.success and err.stepped.success
    assert err.goal_position_error is not None and err.goal_attitude_error_deg is not None
    cont, step = err.goal_position_error
    assert cont == pytest.approx(np.linalg.norm(err.continuous.positions[-1]))
    assert step == pytest.approx(np.linalg.norm(err.stepped.positions[-1]))
    assert err.position_error == pytest.approx(
        np.linalg.norm(err.continuous.positions[-1] - err.stepped.positions[-1]))
    assert err.grid_times.size == 6 and err.step_values.shape == (6, 6)


# ---------------------------------------------------------------------------
# effort and export
# ---------------------------------------------------------------------------
def test_energy_of_a_constant_thrust():
    t = [0.0, 1.0, 2.0, 3.0]
    forces = np.zeros((4, 3))
    forces[:, 1] = 2.0
    per, total = thrust_squared_integral(t, forces)
    np.testing.assert_allclose(per, [0.0, 12.0, 0.0])
    assert total == pytest.approx(12.0)
    per_hold, _ = thrust_squared_integral([0.0], [[0.0, 2.0, 0.0]], hold=True, end=3.0)
    assert per_hold[1] == pytest.approx(12.0)
    rep = actuation_energy(t, forces, power=[1.0, 0.0, 3.0])  # P = 1 + 3 u² W
    np.testing.assert_allclose(rep.energy_wh, [3.0 / 3600, 39.0 / 3600, 3.0 / 3600])
    assert rep.total_energy_wh == pytest.approx(45.0 / 3600)
    rep2 = actuation_energy(t, forces, power=lambda u: 10.0 * np.abs(u))
    assert rep2.energy_wh is not None and rep2.energy_wh[1] == pytest.approx(60.0 / 3600)


def test_command_schedule_export_csv_and_json(tmp_path):
    t = np.array([0.0, 0.5, 1.0])
    a = allocate(ROV, np.array([[20.0, 0, 0, 0, 0, 0], [0, 0, -40.0, 0, 0, 0],
                                [0, 0, 0, 0, 0, 0]]), times=t)
    sched = command_schedule(ROV, a.t, a.forces)
    np.testing.assert_allclose(
        [command_to_thrust(ROV.thrusters[k].command_map, sched.command[:, k])
         for k in range(8)], a.forces.T, atol=1e-9)
    np.testing.assert_allclose(sched.pwm_us, 1500.0 + 400.0 * sched.command)
    path = write_command_csv(tmp_path / "out" / "rov.csv", sched, ardusub=ARDUSUB_VECTORED6DOF)
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:4] == ["t", "T1_thrust_N", "T1_command_normalised", "T1_pwm_us"]
    assert rows[0][-1] == "ardusub_mot8_pwm_us"
    assert len(rows) == 4 and float(rows[2][0]) == 0.5
    assert float(rows[1][1]) == a.forces[0, 0]
    i1 = rows[0].index("ardusub_mot1_pwm_us")
    assert float(rows[1][i1]) == pytest.approx(1500.0 - 400.0 * sched.command[0, 0])
    jpath = write_command_json(tmp_path / "rov.json", sched)
    doc = json.loads(jpath.read_text())
    assert doc["thrusters"][0] == {"number": 1, "name": "T1", "unit": "normalised",
                                   "command_range": [-0.9716, 0.9716],
                                   "clipped_samples": 0, "gap_samples": 0}
    assert np.shape(doc["thrust"]) == (3, 8) and np.shape(doc["pwm_us"]) == (3, 8)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["out", "rov.csv", "rov.json"]
    # ODIN: volts, no PWM
    odin = command_schedule(ODIN, [0.0], np.full((1, 8), 5.0))
    doc = odin.to_json()
    assert doc["pwm_us"] is None and doc["thrusters"][0]["unit"] == "V"
    np.testing.assert_allclose(odin.command, 1.5)
    header = write_command_csv(tmp_path / "odin.csv", odin).read_text().splitlines()[0]
    assert header.split(",")[:3] == ["t", "T1_thrust_N", "T1_command_V"]
    assert "pwm" not in header


def test_discretise_restarts_its_steps_at_breaks():
    """A control that jumps at t_b: with the samples and the steps restarting at t_b the
    held value after the break is the right-hand one, and the schedule moves
    continuously with t_b (docs/planning.md)."""
    def schedule(tb):
        t = np.unique(np.concatenate([np.arange(0.0, tb, 0.05), [tb],
                                      tb + np.arange(0.05, 1.0 - tb, 0.05), [1.0]]))
        v = np.where(t < tb, 1.0, -1.0)
        return discretise(t, v, 0.05, "hold", breaks=[tb])
    grid, held = schedule(0.5 + 1e-6)
    k = int(np.flatnonzero(np.abs(grid - (0.5 + 1e-6)) < 1e-12)[0])
    assert held[k] == -1.0 and held[k - 1] == 1.0
    assert grid[k] - grid[k - 1] == pytest.approx(1e-6)   # the short step before it
    # the impulse of the schedule is continuous in the break time
    def impulse(tb):
        g, h = schedule(tb)
        return float(np.sum(h * np.diff(np.append(g, 1.0))))
    for tb in (0.5 - 1e-6, 0.5, 0.5 + 1e-6, 0.37, 0.37 + 1e-7):
        assert impulse(tb) == pytest.approx(tb - (1.0 - tb), abs=1e-9)


def test_an_out_of_span_wrench_within_the_bounds_keeps_its_minimum_norm_forces():
    """Step 1's shortcut outside the span: when B_w⁺ w is within the bounds it is the
    least-norm force of the best unweighted fit, exactly what the bounded solver gives
    (the refinement flies such wrenches by the thousand)."""
    from geoauv.actuation.allocation import _Solver
    rov = load_vehicle("bluerov2-heavy")
    working = [1, 3, 4, 5, 6, 7]                    # T1 and T3 failed: rank 5
    rng = np.random.default_rng(4)
    w = rng.normal(scale=2.0, size=(40, 6))
    fast = allocate(rov, w, working=working, times=np.arange(40.0))
    b = rov.thruster_matrix[:, working]
    lo, hi = (np.asarray(x)[working] for x in rov.thrust_limits)
    solver = _Solver(b, lo, hi, None)
    for i in range(40):
        slow = solver.solve(w[i], 1e-9)
        np.testing.assert_allclose(fast.forces[i][working], slow, atol=1e-9)
    assert np.abs(np.asarray(fast.forces)[:, [0, 2]]).max() == 0.0


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["odin", "bluerov2-heavy"]), st.integers(0, 2**31 - 1),
       st.floats(0.1, 3.0), st.sampled_from([(), (0,), (1, 4)]))
def test_minimum_norm_saturates_is_allocates_saturation(name, seed, frac, failed):
    """The one-product test says a saturation exactly where allocate reports one: the
    same minimum-norm forces and bound tolerance (the segment check relies on it)."""
    from geoauv.actuation.allocation import minimum_norm_saturates

    v = load_vehicle(name)
    working = [k for k in range(v.n_thrusters) if k not in failed]
    lo, hi = v.thrust_limits
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(7, 6)) * frac * float(np.max(hi))
    limits = (0.98 * np.asarray(lo), 0.98 * np.asarray(hi))
    for rows in (w, w[:1], w[0]):
        got = minimum_norm_saturates(v, rows, working=working, limits=limits)
        want = bool(allocate(v, rows, working=working, limits=limits).saturations)
        assert got == want
    edge = allocate(v, w[0], working=working, method="pinv").forces[0]
    hi_w = np.where(np.isin(np.arange(v.n_thrusters), working), np.abs(edge), 1.0)
    assert not minimum_norm_saturates(v, w[0], working=working, limits=(-hi_w, hi_w))
    with pytest.raises(InputError, match="wrench"):
        minimum_norm_saturates(v, np.zeros(5))
