"""Planning: time scalings, the seed's missions (Eqs. 5.45, 5.46), the planner."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.analysis import input_set
from geoauv.dynamics import ModelParameters, restoring_wrench
from geoauv.geometry.rotations import rotation_from_euler
from geoauv.geometry.se3 import log_error
from geoauv.mission import load_mission, plan_mission
from geoauv.planning import (
    PlanOptions,
    cubic,
    custom,
    duration_for_limits,
    plan,
    quintic,
)
from geoauv.simulation import simulate, wrench_function

MISSIONS = Path(__file__).resolve().parents[1] / "examples" / "missions"


def test_cubic_is_the_seed_mission_1_scaling():
    sc = cubic(2.5, 8.0)
    t = np.linspace(0, 8, 81)
    np.testing.assert_allclose(sc.ds(t), 15 * t * (8 - t) / 512, atol=1e-14)
    np.testing.assert_allclose(sc.dds(t), 15 * (4 - t) / 256, atol=1e-14)
    assert sc.s(0) == 0 and sc.s(8.0) == pytest.approx(2.5)
    assert sc.ds(0) == 0 and sc.ds(8.0) == pytest.approx(0, abs=1e-15)


def test_quintic_is_the_seed_pitch_scaling():
    sc = quintic(np.pi / 6, 5.0)
    t = np.linspace(0, 5, 51)
    np.testing.assert_allclose(sc.s(t), np.pi * t**3 * (6 * t**2 - 75 * t + 250) / 18750,
                               atol=1e-14)
    for f in (sc.ds, sc.dds):
        assert f(0.0) == pytest.approx(0, abs=1e-15)
        assert f(5.0) == pytest.approx(0, abs=1e-13)
    # derivatives are consistent (central differences)
    h = 1e-6
    mid = t[1:-1]
    np.testing.assert_allclose((sc.s(mid + h) - sc.s(mid - h)) / (2 * h), sc.ds(mid), atol=1e-8)


def test_durations_from_limits_and_custom_scaling_checks():
    T = duration_for_limits("cubic", 2.5, max_speed=0.3)
    assert cubic(2.5, T).peak_speed == pytest.approx(0.3, rel=1e-4)
    T = duration_for_limits("quintic", 1.0, max_acceleration=0.1)
    assert quintic(1.0, T).peak_acceleration == pytest.approx(0.1, rel=1e-3)
    ok = custom(lambda t: 1 - np.cos(np.pi * t / 4), lambda t: np.pi / 4 * np.sin(np.pi * t / 4),
                lambda t: (np.pi / 4) ** 2 * np.cos(np.pi * t / 4), 4.0)
    assert ok.displacement == pytest.approx(2.0)
    with pytest.raises(ValueError, match="zero speed"):
        custom(lambda t: t, lambda t: np.ones_like(t), lambda t: np.zeros_like(t), 1.0)


def test_mission_1_controls_equal_eq_5_45_sample_by_sample():
    m = load_mission(MISSIONS / "odin-heave.toml")
    p = plan_mission(m)
    t = np.linspace(0, 8, 161)
    c = p.controls(t=t, potential="off", drag="mean")
    eq_5_45 = 115 * (15 * t * (8 - t) / 512) ** 2 + 196 * (15 * (4 - t) / 256)
    np.testing.assert_allclose(c.wrench[:, 2], eq_5_45, atol=1e-9)
    np.testing.assert_allclose(c.wrench[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-12)
    assert c.max_unattainable < 1e-12


def test_eq_5_46_potential_vector_at_30_degrees():
    odin = load_vehicle("odin")
    r = rotation_from_euler(0.0, np.radians(30.0), 0.0)
    p = restoring_wrench(ModelParameters.from_vehicle(odin), r)
    np.testing.assert_allclose(p, [0.65, 0, -1.126, 0, -4.2553, 0], atol=6e-4)


def test_pitch_heave_mission_reports_the_surge_it_cannot_apply():
    m = load_mission(MISSIONS / "odin-pitch-heave.toml")
    p = plan_mission(m)
    assert p.feasible and p.final_pose_error < 1e-9
    t = np.array([9.0])  # mid-heave, pitched 30 degrees, at rest in pitch
    full = p.controls(t=t, potential="full")
    # compensation = −P of Eq. 5.46; its surge part (−0.65 N) is outside {I3, I4, I5}
    np.testing.assert_allclose(full.compensation[0], [-0.65, 0, 1.126, 0, 4.2553, 0], atol=6e-4)
    np.testing.assert_allclose(full.unattainable[0], [-0.65, 0, 0, 0, 0, 0], atol=6e-4)
    spanned = p.controls(t=t, potential="in-span")
    assert spanned.max_unattainable < 1e-9
    np.testing.assert_allclose(spanned.dropped[0], [-0.65, 0, 0, 0, 0, 0], atol=6e-4)


@pytest.mark.parametrize("potential, bound", [("full", 1e-5), ("in-span", 0.5)])
def test_simulated_pitch_heave_ends_near_the_goal(potential, bound):
    """Continuous planned wrench, nominal model: with the full compensation the run ends
    within 1e-5 (SE(3) log norm) of η_f; dropping the 0.65 N surge costs a drift."""
    m = load_mission(MISSIONS / "odin-pitch-heave.toml")
    p = plan_mission(m)
    c = p.controls(sample_dt=0.01, potential=potential)

    def w(t):
        return np.array([np.interp(t, c.t, c.wrench[:, i]) for i in range(6)])

    # evaluate the plan's wrench exactly at the integrator's stages
    exact = p.controls(t=np.array([0.0]), potential=potential)  # warm the cache
    assert exact.t.size == 1

    def w_exact(t):
        return p.controls(t=np.array([t]), potential=potential).wrench[0]

    res = simulate(m.vehicle, p.total_time, wrench_function(w_exact if potential == "full" else w),
                   initial_pose=p.start, dt=0.02, record_dt=p.total_time)
    err = np.linalg.norm(log_error(p.goal[0], p.goal[1], res.rotations[-1], res.positions[-1]))
    assert err < bound
    if potential == "in-span":
        assert err > 1e-3  # the dropped surge has a visible effect


@pytest.mark.parametrize("goal", [
    [1.25, 0, 2.2, 0, 0, 90],
    [-1.0, 0.5, 0.3, 0, 0, 0],
    [0.0, 0.0, -1.0, 20, 0, 0],
])
def test_planner_reaches_goals_with_vertical_thrusters_only(goal):
    odin = load_vehicle("odin")
    p = plan(odin, [0, 0, 0, 0, 0, 0], goal, axes=[3, 4, 5],
             options=PlanOptions())
    assert p.feasible, p.reason
    assert p.final_pose_error < 1e-7
    end = p.trajectory.end_pose()
    r_goal = rotation_from_euler(*np.radians(goal[3:]))
    np.testing.assert_allclose(end[1], goal[:3], atol=1e-6)
    np.testing.assert_allclose(end[0], r_goal, atol=1e-6)
    for seg in p.segments:
        assert p.decoupling.is_decoupling(seg.field)


def test_goal_equal_to_start_and_fully_actuated_failure():
    rov = load_vehicle("bluerov2-heavy")
    same = plan(rov, [1, 2, 3, 0, 0, 10], [1, 2, 3, 0, 0, 10], failed=[3])
    assert same.feasible and same.segments == () and same.total_time == 0
    home = plan(rov, [3, -2, 1.5, 0, 0, 60], [0, 0, 0, 0, 0, 0], failed=[3])
    assert home.feasible and len(home.segments) == 1 and home.final_pose_error < 1e-7


def test_infeasible_inputs_name_the_missing_directions():
    odin = load_vehicle("odin")
    # ODIN's metric is spherical (estimate): forces alone never rotate it
    p = plan(odin, [0] * 6, [0, 0, 0, 0, 0, 45], axes=[1, 2, 3])
    assert not p.feasible
    assert "roll" in p.reason and "pitch" in p.reason and "yaw" in p.reason
    rov = load_vehicle("bluerov2-heavy")
    q = plan(rov, [0] * 6, [0, 0, 1, 0, 0, 0], failed=[5, 6, 7, 8])
    # only pure yaw is decoupling without the vertical thrusters: heave is out of reach
    assert not q.feasible and "not reachable" in q.reason and "heave" in q.reason


def test_explicit_segment_that_is_not_decoupling_is_rejected(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((MISSIONS / "odin-heave.toml").read_text().replace(
        "field = [0, 0, 1, 0, 0, 0]", "field = [1, 0, 0, 0, 0, 0]"))
    m = load_mission(bad)
    with pytest.raises(ValueError, match="decoupling"):
        plan_mission(m)


def test_mission_errors_name_the_field(tmp_path):
    from geoauv.errors import MissionError

    text = (MISSIONS / "odin-heave.toml").read_text()
    cases = {
        "vehicle": text.replace('vehicle = "odin"', 'vehicle = "nope"'),
        "goal.position": text.replace("position = [0.0, 0.0, 2.5]", "position = [nan, 0.0, 2.5]"),
        "unit": text.replace("position = [0.0, 0.0, 2.5]",
                             'position = {value = [0.0, 0.0, 2.5], unit = "ft"}'),
        "inputs": text.replace("axes = [3, 4, 5]", "axes = [3, 4, 9]"),
        "duratoin": text.replace("duration = 8.0", "duratoin = 8.0"),
    }
    for fragment, body in cases.items():
        f = tmp_path / f"{fragment}.toml"
        f.write_text(body)
        with pytest.raises(MissionError, match=fragment.split(".")[0]):
            load_mission(f)


def test_input_set_labels():
    rov = load_vehicle("bluerov2-heavy")
    s = input_set(rov, failed=[5, 6, 7, 8])
    # horizontal thrusters at one height: roll and pitch moments follow sway and surge
    assert s.rank == 3 and "T5" in s.label


def test_plans_are_stretched_until_the_thrusters_can_give_the_wrench():
    """Every wrench a plan asks for is attainable within the thrusters' limits."""
    from geoauv.actuation import allocate

    odin = load_vehicle("odin")
    fast = PlanOptions(max_speed=3.0, max_angular_speed=3.0)
    unfit = plan(odin, [0] * 6, [0.8, 0, 1.5, 0, 0, 0], axes=[3, 4, 5],
                 options=PlanOptions(max_speed=3.0, max_angular_speed=3.0,
                                     fit_to_limits=False))
    fitted = plan(odin, [0] * 6, [0.8, 0, 1.5, 0, 0, 0], axes=[3, 4, 5], options=fast)
    assert fitted.feasible and fitted.notes
    c0 = unfit.controls(sample_dt=0.02, potential="in-span")
    assert allocate(odin, c0.wrench, times=c0.t).saturations  # too fast as planned
    c = fitted.controls(sample_dt=0.02, potential="in-span")
    alloc = allocate(odin, c.wrench, times=c.t)
    assert not alloc.saturations and alloc.status == "ok"
    assert fitted.final_pose_error < 1e-7


def test_time_optimal_scaling_is_faster_and_within_limits():
    from geoauv.actuation import allocate
    from geoauv.planning.controls import dynamic_controls
    from geoauv.planning.limits import time_optimal_trajectory

    odin = load_vehicle("odin")
    goal = [0.8, 0, 1.5, 0, 0, 0]
    fitted = plan(odin, [0] * 6, goal, axes=[3, 4, 5],
                  options=PlanOptions(max_speed=5, max_angular_speed=5))
    assert fitted.feasible
    # the same chain, re-timed: time-optimal is never slower than the fitted cubic
    fast, notes = time_optimal_trajectory(odin, fitted.trajectory, fitted.inputs)
    assert all(s.scaling.kind == "time-optimal" for s in fast.segments), notes
    assert fast.duration < fitted.total_time
    end = fast.end_pose()
    np.testing.assert_allclose(end[1], goal[:3], atol=1e-8)
    c = dynamic_controls(odin, fast, fitted.inputs, sample_dt=0.01, potential="in-span")
    working = fitted.inputs.working_thrusters(odin.thruster_matrix)
    alloc = allocate(odin, c.wrench, working=working, times=c.t)
    # the bounded allocation reproduces the wrench up to a small excess (between profile
    # nodes s̈ is constant, so the profile grazes the limits by a fraction of a newton)
    assert alloc.max_residual < 1e-9
    # and plan() with scaling = "time-optimal" returns time-optimal segments
    p = plan(odin, [0] * 6, goal, axes=[3, 4, 5],
             options=PlanOptions(scaling="time-optimal"))
    assert p.feasible and all(s.scaling.kind == "time-optimal" for s in p.segments)


def test_axis_input_sets_map_to_the_thrusters_that_make_them():
    odin = load_vehicle("odin")
    assert input_set(odin, axes=[3, 4, 5]).working_thrusters(odin.thruster_matrix) == (
        4, 5, 6, 7)


def test_rank_by_effort_orders_solutions_by_control_effort():
    odin = load_vehicle("odin")
    p = plan(odin, [0] * 6, [1.25, 0, 2.2, 0, 0, 0], axes=[3, 4, 5],
             options=PlanOptions(rank_by="effort"))
    assert p.feasible
    costs = p.search.costs
    assert list(costs) == sorted(costs)


def test_few_switch_mission_reports_schedules_against_time_optimal(tmp_path, capsys):
    import json

    from geoauv.cli import main

    f = tmp_path / "fs.toml"
    f.write_text('[mission]\nname = "fs"\nvehicle = "odin"\n[inputs]\naxes = [3, 4, 5]\n'
                 '[goal]\nposition = [0.0, 0.0, 2.0]\n[planner]\nscaling = "few-switch"\n'
                 'switches = 1\n')
    assert main(["plan", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (fs,) = data["few_switch"]
    assert fs["switchings"] <= 1
    # the time-optimal duration is accurate to ~1e-5 (phase-plane grid): allow that much
    assert fs["duration"] >= fs["t_optimal"] * (1 - 1e-4)
    assert fs["gap_to_optimal"] == pytest.approx(fs["duration"] / fs["t_optimal"] - 1, abs=1e-9)
    assert data["segments"][0]["scaling"] == "time-optimal"
    bad = tmp_path / "bad.toml"
    bad.write_text(f.read_text().replace('scaling = "few-switch"\n', ""))
    assert main(["plan", str(bad)]) == 2
    assert "switches" in capsys.readouterr().err


@pytest.mark.parametrize("failed", [(1, 2), (5, 6)])
def test_bluerov2_double_failure_with_drag_outside_the_inputs(failed):
    """Drag acts outside the inputs: every segment must still be a trajectory of the
    under-actuated vehicle — its controls (no potential forces) stay in the input span."""
    rov = load_vehicle("bluerov2-heavy")
    p = plan(rov, [0, 0, 2, 0, 0, 0], [1, 0.5, 2.3, 0, 0, 20], failed=list(failed),
             options=PlanOptions())
    assert p.feasible, p.reason
    assert p.final_pose_error < 1e-7
    c = p.controls(sample_dt=0.05, potential="off")
    assert c.max_unattainable < 1e-6 * max(1.0, float(np.abs(c.wrench).max()))


def test_json_controls_are_sampled_every_sample_dt(capsys):
    import json

    from geoauv.cli import main

    assert main(["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal", "0,0,2.5,0,0,0",
                 "--sample-dt", "0.25", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    t = np.array(d["controls"]["t"])
    np.testing.assert_allclose(np.diff(t[:-1]), 0.25, atol=1e-12)
    assert t[0] == 0 and t[-1] == pytest.approx(d["total_time"])
    assert len(d["controls"]["wrench"]) == t.size and len(d["controls"]["wrench"][0]) == 6
    assert d["goal"] == [0, 0, 2.5, 0, 0, 0]


def _numpy_residual(families, p, start, goal, limits):
    """The chain residuals written with the numpy maps: log(g_f⁻¹ g0 Π exp ξ_i), the
    free family's decoupling condition through the one steady-motion wrench, the path
    limits' hinges through PathLimits.residuals."""
    from geoauv.geometry.se3 import compose, inverse
    from geoauv.geometry.se3 import exp as se3_exp
    from geoauv.geometry.se3 import log as se3_log
    from geoauv.planning.planner import chain_twists

    xis = chain_twists(families, p)
    r, b = start
    for x in xis:
        r, b = compose(r, b, *se3_exp(x))
    out = [se3_log(*compose(*inverse(*goal), r, b))]
    out += [f.condition.residual(x) for f, x in zip(families, xis, strict=True)
            if f.condition is not None]
    if limits is not None and limits.active:
        out.append(limits.residuals(start, np.array(xis)))
    return np.concatenate(out)


@pytest.mark.parametrize("vehicle, inputs", [("odin", {"axes": [3, 4, 5]}),
                                             ("bluerov2-heavy", {"failed": [1, 2]})])
def test_compiled_chain_residuals_equal_the_numpy_maps(vehicle, inputs):
    """The compiled residuals and Jacobian (geoauv.planning.compiled) against the numpy
    maps and central differences of them, on linear, quadric and free (constrained)
    families, with the path limits active."""
    from geoauv.dynamics import parameters_of
    from geoauv.planning.api import analysis_of
    from geoauv.planning.planner import (
        PathLimits,
        PlanOptions,
        component_parametrisations,
        free_field_family,
        residual_and_jacobian,
    )

    v = load_vehicle(vehicle)
    dec, _ = analysis_of(v, input_set(v, **inputs))
    fams = component_parametrisations(dec, np.random.default_rng(0))
    free = free_field_family(dec) if dec.drag_relevant else None
    kinds = {f.linear for f in fams} | ({"free"} if free is not None else set())
    if vehicle == "bluerov2-heavy":
        assert False in kinds and "free" in kinds      # quadric and constrained covered
        fams = [free, *fams]
    start = (np.eye(3), np.array([0.0, 0.0, 2.0]))
    goal = (rotation_from_euler(*np.radians([20.0, -10.0, 40.0])), np.array([1.0, 0.5, 3.0]))
    # a tight limit so that hinge residuals are active
    limits = PathLimits.for_plan(parameters_of(v), PlanOptions(stability_ratio=0.9,
                                                               min_depth=1.5), start, goal)
    rng = np.random.default_rng(5)
    for _ in range(6):
        seq = [fams[i] for i in rng.integers(0, len(fams), size=4)]
        p = rng.normal(size=sum(f.dim for f in seq)) * 0.7
        res, jac = residual_and_jacobian(seq, p, goal, start, limits)
        ref = _numpy_residual(seq, p, start, goal, limits)
        assert res.shape == ref.shape
        assert np.allclose(res, ref, atol=1e-12)
        # the pose and condition rows against central differences; the hinge rows
        # are forward differences by design (step 1e-7·max(1, ‖p‖)), checked as such
        h = 1e-7
        fd = np.column_stack([(_numpy_residual(seq, p + h * e, start, goal, limits)
                               - _numpy_residual(seq, p - h * e, start, goal, limits)) / (2 * h)
                              for e in np.eye(p.size)])
        n_hinge = limits.residuals(start, np.zeros((len(seq), 6))).size
        hf = 1e-7 * max(1.0, float(np.linalg.norm(p)))
        fwd = np.column_stack([(_numpy_residual(seq, p + hf * e, start, goal, limits) - ref)
                               / hf for e in np.eye(p.size)])
        fd[-n_hinge:] = fwd[-n_hinge:]
        smooth = np.abs(res) > 1e-3      # hinges at their kink have one-sided derivatives
        smooth[:res.size - n_hinge] = True
        bad = ~np.isclose(jac, fd, atol=1e-5, rtol=1e-4) & smooth[:, None]
        assert not bad.any(), (np.argwhere(bad), jac[bad], fd[bad])


def test_compiled_motion_samples_equal_the_numpy_maps():
    from geoauv.geometry.se3 import compose
    from geoauv.geometry.se3 import exp as se3_exp
    from geoauv.planning.motion import motion_pose

    rng = np.random.default_rng(4)
    for _ in range(4):
        r0 = rotation_from_euler(*rng.uniform(-3, 3, size=3))
        b0, v = rng.normal(size=3), rng.normal(size=6)
        s = np.concatenate([np.linspace(0.0, 3.0, 40), [1e-9, 1e-4]])
        r, b = motion_pose(r0, b0, v, s)
        rr, bb = compose(r0, b0, *se3_exp(s[:, None] * v))
        assert np.abs(r - rr).max() < 1e-14 and np.abs(b - bb).max() < 1e-14


def test_control_grid_restarts_at_every_segment_boundary():
    from geoauv.planning.controls import control_grid
    from geoauv.planning.motion import Segment, Trajectory
    segs, t0 = [], 0.0
    for dur in (1.03, 0.52, 0.7):
        segs.append(Segment(np.array([1.0, 0, 0, 0, 0, 0]), 0.5, cubic(0.5, dur), t0, "x"))
        t0 += dur
    traj = Trajectory(np.eye(3), np.zeros(3), tuple(segs))
    grid = control_grid(traj, 0.25)
    for b in traj.boundaries:
        assert np.min(np.abs(grid - b)) == 0.0
    # each segment's samples are its start + k · dt
    np.testing.assert_allclose(grid[(grid > 1.03) & (grid < 1.55)], 1.03 + 0.25 * np.arange(1, 3))
    assert np.all(np.diff(grid) > 0)
