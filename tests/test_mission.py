"""The mission pipeline (issue: missions that arrive): deterministic, dynamics-aware
planning, refinement against the flown execution, and verdicts with their causes."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import geoauv.planning.planner as planner_module
from geoauv.dynamics.equations import parameters_of, restoring_wrench
from geoauv.dynamics.stability import attitude_margin, divergence_rate, level_margin
from geoauv.geometry.rotations import rotation_from_euler
from geoauv.mission import execute, load_mission, mission_from_dict
from geoauv.planning import PlanOptions, plan
from geoauv.planning.planner import PathLimits
from geoauv.simulation import simulate
from geoauv.vehicle import load_vehicle

MISSIONS = Path(__file__).resolve().parents[1] / "examples" / "missions"
FAST = {"dt": 0.05}


def mission(name: str, **tables):
    """An example mission as a dict, with tables replaced or added, loaded."""
    data = tomllib.loads((MISSIONS / f"{name}.toml").read_text())
    data.setdefault("simulation", {}).update(FAST)
    for key, value in tables.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    return mission_from_dict(data, where=f"{name}.toml", base_dir=MISSIONS)


# --------------------------------------------------------------------- stability
def test_attitude_margin_is_the_pendulum_of_the_seed_values():
    """ODIN (seed Table 2: CB 7 mm above the CG, B = 1215.8 N): μ = B z_B cos φ / J."""
    odin = load_vehicle("odin")
    p = parameters_of(odin)
    j = float(odin.metric[3, 3])
    for phi in (0.0, 30.0, 60.0, 120.0, 151.0):
        r = rotation_from_euler(np.radians(phi), 0.0, 0.0)
        expected = 1215.8 * 0.007 * np.cos(np.radians(phi)) / j
        assert attitude_margin(p, r) == pytest.approx(expected, rel=1e-9)
    assert level_margin(p) == pytest.approx(1215.8 * 0.007 / j, rel=1e-9)


def test_attitude_margin_equals_the_eigenvalues_of_the_linearised_stiffness():
    """Independent route for any vehicle and attitude: build K₆ from finite differences
    of the one model's restoring wrench, take the eigenvalues of (G⁻¹ K₆) on the
    attitude block numerically, and compare the smaller nonzero one with the compiled
    closed form."""
    from scipy.spatial.transform import Rotation

    for name in ("odin", "bluerov2-heavy"):
        p = parameters_of(load_vehicle(name))
        rots = Rotation.random(25, random_state=3).as_matrix()
        mu = attitude_margin(p, rots)
        assert mu.shape == (25,)
        for r, m in zip(rots, mu, strict=True):
            h = 1e-6
            cols = []
            for e in np.eye(3):
                plus = restoring_wrench(p, r @ rotation_from_euler(*(h * e)))
                minus = restoring_wrench(p, r @ rotation_from_euler(*(-h * e)))
                cols.append((plus - minus) / (2 * h))
            k6 = -np.column_stack(cols)              # wrench change per attitude error
            block = (np.asarray(p.metric_inv) @ k6)[3:]
            lam = np.linalg.eigvals(block)
            lam = lam[np.argsort(np.abs(lam))][1:]      # drop the zero (turn about down)
            ref = min(float(np.real(x)) - abs(float(np.imag(x))) for x in lam)
            assert m == pytest.approx(ref, abs=1e-5 * max(1.0, abs(ref)))


def test_divergence_rate_matches_the_simulated_growth():
    """Independent check on the one model: hold ODIN at 150° roll with the wrench that
    balances gravity and buoyancy there, tilt it by 1e-4 rad, and measure how fast the
    error grows in the simulator."""
    odin = load_vehicle("odin")
    p = parameters_of(odin)
    r0 = rotation_from_euler(np.radians(150.0), 0.0, 0.0)
    hold = -restoring_wrench(p, r0)
    rate = float(divergence_rate(p, r0))
    assert rate > 1.0
    start = r0 @ rotation_from_euler(1e-4, 0.0, 0.0)
    run = simulate(odin, 3.0, hold, initial_pose=(start, np.array([0.0, 0.0, 5.0])), dt=0.01)
    err = np.array([np.arccos(np.clip((np.trace(r0.T @ r) - 1) / 2, -1, 1))
                    for r in run.rotations])
    k1, k2 = np.searchsorted(run.t, [1.5, 3.0])
    measured = np.log(err[k2] / err[k1]) / (run.t[k2] - run.t[k1])
    # drag slows the growth a little; the open-loop pendulum rate is an upper bound
    assert 0.8 * rate < measured <= rate * 1.01


# --------------------------------------------------------------------- determinism
class _JumpingClock:
    """A clock that jumps 1000 s per call: any budget on the clock would cut the search."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        self.now += 1000.0
        return self.now


GOAL = [0.6, 0.0, 2.6, 0.0, 0.0, 0.0]
START = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0]


def test_the_plan_does_not_depend_on_the_clock(monkeypatch):
    odin = load_vehicle("odin")
    a = plan(odin, START, GOAL, axes=[3, 4, 5])
    monkeypatch.setattr(planner_module.time, "perf_counter", _JumpingClock())
    b = plan(odin, START, GOAL, axes=[3, 4, 5])
    assert a.feasible and b.feasible
    assert json.dumps(a.to_json()) == json.dumps(b.to_json())
    assert "search_time" not in a.to_json()["search"]


def test_an_opt_in_time_limit_says_when_it_cut_the_search(monkeypatch):
    odin = load_vehicle("odin")
    monkeypatch.setattr(planner_module.time, "perf_counter", _JumpingClock())
    p = plan(odin, START, GOAL, axes=[3, 4, 5], options=PlanOptions(time_limit=1.0))
    assert p.search is not None and p.search.cut_by_time
    assert not p.feasible and "time limit" in p.reason


def test_time_budget_is_accepted_and_ignored():
    odin = load_vehicle("odin")
    p = plan(odin, START, GOAL, axes=[3, 4, 5], options=PlanOptions(time_budget=0.001))
    assert p.feasible
    assert any("time_budget is deprecated" in n for n in p.notes)


# --------------------------------------------------------------------- path limits
def test_a_chain_through_an_inverted_attitude_is_rejected():
    """A goal whose attitude is an inverted pendulum for ODIN cannot be held open loop:
    with the stability limit the planner refuses it; without, it plans it."""
    odin = load_vehicle("odin")
    goal = [0.0, 0.0, 2.0, 150.0, 0.0, 0.0]
    guarded = plan(odin, START, goal, axes=[3, 4, 5],
                   options=PlanOptions(max_segments=3))
    assert not guarded.feasible
    assert "stable open loop" in guarded.reason
    free = plan(odin, START, goal, axes=[3, 4, 5],
                options=PlanOptions(max_segments=3, stability_ratio=None))
    assert free.feasible
    assert free.assessment is not None and free.assessment.unstable
    assert free.assessment.max_divergence_rate > 1.0


def test_accepted_chains_keep_the_stability_and_depth_limits():
    odin = load_vehicle("odin")
    p = plan(odin, [0, 0, 0.3, 0, 0, 0], [0.5, 0.0, 0.5, 0.0, 0.0, 30.0], axes=[3, 4, 5])
    assert p.feasible, p.reason
    mu0 = level_margin(parameters_of(odin))
    ass = p.assessment
    assert ass is not None
    assert ass.min_margin >= (0.5 - 0.02) * mu0
    assert ass.max_tilt_deg <= 61.0
    assert ass.min_depth >= -0.01
    assert not ass.unstable


def test_path_limit_residuals_vanish_inside_and_grow_outside():
    odin = load_vehicle("odin")
    params = parameters_of(odin)
    opts = PlanOptions()
    start = (np.eye(3), np.array([0.0, 0.0, 1.0]))
    lim = PathLimits.for_plan(params, opts, start, start)
    level = np.zeros((1, 6))
    tilt = np.array([[0, 0, 0, np.radians(80.0), 0, 0]])
    rise = np.array([[0, 0, -2.0, 0, 0, 0]])
    assert np.all(lim.residuals(start, level) == 0)
    assert lim.residuals(start, tilt).max() > 0.2          # cos 80° < 0.5
    assert lim.residuals(start, rise).max() == pytest.approx(1.0)   # 1 m above the surface
    assert lim.accepts(start, list(level)) and not lim.accepts(start, list(tilt))


# --------------------------------------------------------------------- refinement
def test_the_refinement_absorbs_the_dropped_surge():
    """Seed pitch–heave (Eq. 5.46 without its 0.65 N of surge): flown as the seed
    computed it, ODIN misses by about a third of a metre; refined, it arrives."""
    seed = execute(mission("odin-pitch-heave"))
    assert 0.25 <= seed.flight.final_position_error <= 0.45
    assert seed.verdict.ok and seed.verdict.reproduction
    refined = execute(mission("odin-pitch-heave-refined"))
    assert refined.verdict.ok, refined.verdict.cause
    assert refined.flight.final_position_error <= 0.02 + 1e-9
    assert refined.refinement is not None and refined.refinement.converged
    # the chain moved off the goal by the drift it absorbs
    kin_end = np.asarray(refined.refinement.kinematic_end[:3])
    assert np.linalg.norm(kin_end - np.asarray(refined.plan.goal[1])) > 0.1
    # the same three decoupling motions, only their displacements changed
    for a, b in zip(seed.plan.segments, refined.plan.segments, strict=True):
        np.testing.assert_allclose(a.field, b.field, atol=1e-12)


# --------------------------------------------------------------------- verdicts
def test_a_miss_names_the_axis_the_inputs_could_not_give():
    run = execute(mission("odin-pitch-heave", expect=None))
    assert not run.verdict.ok
    first = run.verdict.headline
    assert first.startswith("NOT OK: final position")
    assert "surge" in first and "N·s" in first and "0.65 N" in first


def test_an_expectation_outside_its_range_is_not_ok():
    run = execute(mission("odin-pitch-heave", expect={"final_position_error": [0.0, 0.1]}))
    assert not run.verdict.ok and run.verdict.reproduction is False
    assert "expected 0–0.1 m" in run.verdict.cause


def test_surfacing_fails_unless_allowed():
    rise = {"field": [0, 0, -1, 0, 0, 0], "displacement": 1.5, "duration": 10.0,
            "scaling": "cubic", "name": "rise"}
    goal = {"position": [0.0, 0.0, -0.5]}
    run = execute(mission("odin-heave", segments=[rise], goal=goal,
                          start={"position": [0.0, 0.0, 1.0]}, expect=None,
                          controls={"potential": "full"}))
    assert not run.verdict.ok
    assert any(c.kind == "surfacing" for c in run.verdict.causes)
    allowed = execute(mission("odin-heave", segments=[rise], goal=goal,
                              start={"position": [0.0, 0.0, 1.0]}, expect=None,
                              controls={"potential": "full"},
                              tolerance={"allow_surface": True}))
    assert not any(c.kind == "surfacing" for c in allowed.verdict.causes)


def test_the_attitude_counts_too():
    """Pitch 30° without compensating the righting moment: the attitude falls back —
    NOT OK on attitude (the position tolerance is opened so that it is the only rule)."""
    run = execute(mission("odin-pitch", controls={"potential": "off"},
                          simulation={"dt": 0.05, "extra_time": 5.0},
                          tolerance={"position": 5.0}))
    kinds = [c.kind for c in run.verdict.causes
             if c.kind not in ("unattainable", "unstable", "unholdable")]
    assert kinds == ["attitude"], run.verdict.cause
    assert run.verdict.headline.startswith("NOT OK: final attitude")


def test_saturation_is_a_cause():
    fast = {"field": [0, 0, 1, 0, 0, 0], "displacement": 2.5, "duration": 1.0,
            "scaling": "cubic", "name": "heave too fast"}
    run = execute(mission("odin-heave", segments=[fast], expect=None))
    sat = [c for c in run.verdict.causes if c.kind == "saturation"]
    assert sat and "saturates" in sat[0].text and "N" in sat[0].text
    assert not run.verdict.ok
    # ranked by what it did to the flight: the saturation leads the headline, measured by
    # a flight without it (issue 21: it was buried behind the uncompensated potential)
    head, potential = run.verdict.headline, run.verdict.headline.find("potential")
    assert "saturates" in head and (potential < 0 or head.index("saturates") < potential)
    assert run.verdict.shares[0].kind == "saturation" and run.verdict.shares[0].share > 0


def test_a_planned_chain_too_long_to_fly_is_a_verdict_not_bad_input(monkeypatch):
    """The planner's chain beyond the memory bound: NOT OK (infeasible, with the size),
    so that the run writes its summary and a fallback may still be tried; the user's own
    segments beyond it stay bad input."""
    import geoauv.mission.pipeline as pipeline
    from geoauv.errors import MissionError

    def refuse(mission, duration, dt=None):
        raise MissionError(f"simulation.dt: a flight of {duration:g} s needs 3 GiB of memory")

    monkeypatch.setattr(pipeline, "check_flight", refuse)
    d = {"mission": {"name": "long", "vehicle": "odin"}, "inputs": {"axes": [3, 4, 5]},
         "start": {"position": [0, 0, 2]}, "goal": {"position": [0, 0, 2.5]}}
    run = execute(mission_from_dict(d, where="t"))
    assert not run.ok and run.verdict.status == "infeasible" and run.flight is None
    assert "the planned chain cannot be flown: simulation.dt: a flight of" in run.verdict.cause
    with pytest.raises(MissionError, match="3 GiB"):
        execute(mission("odin-heave", expect=None))


def test_a_refinement_that_stopped_short_is_a_cause():
    from dataclasses import replace

    from geoauv.mission.refine import RefineReport
    from geoauv.mission.verdict import Cause, Verdict, note_refinement

    miss = Verdict(False, (Cause("position", "final position 0.2 m from the goal"),),
                   "final position 0.2 m from the goal")
    stopped = RefineReport(40, False, ((0.3, 1.0), (0.2, 1.0)), [0.0] * 6, [0.0] * 6,
                           "stopped after 39 refinement flights")
    v = note_refinement(miss, stopped)
    assert v.causes[-1].kind == "refinement" and v.causes[-1].values["flights"] == 40
    assert v.summary.endswith("the refinement stopped short of the goal: stopped after 39 "
                              "refinement flights")
    assert note_refinement(miss, replace(stopped, converged=True)) is miss
    assert note_refinement(miss, None) is miss


def test_every_shipped_mission_loads_its_new_tables():
    for path in sorted(MISSIONS.glob("*.toml")):
        m = load_mission(path)
        assert m.tolerance.position == pytest.approx(0.1)
        if m.expect is not None:           # a seed reproduction flies the seed's controls
            assert not m.refine.enabled
        if "refined" in m.name or not m.segments:
            assert m.refine.enabled


def test_demo_exits_1_when_a_mission_is_not_ok(tmp_path, monkeypatch):
    """`geoauv demo` fails when any shipped mission is not ok (here: the seed's
    pitch–heave judged against the tolerance instead of its expectation)."""
    import argparse

    import geoauv.report.demo as demo
    from geoauv.cli.demo import command as cmd_demo

    text = (MISSIONS / "odin-pitch-heave.toml").read_text().split("\n[expect]")[0]
    bad = tmp_path / "odin-pitch-heave.toml"
    bad.write_text(text + "\n[simulation]\ndt = 0.05\n")
    good = tmp_path / "odin-pitch.toml"
    good.write_text((MISSIONS / "odin-pitch.toml").read_text() + "\n[simulation]\ndt = 0.05\n")
    args = argparse.Namespace(out=str(tmp_path / "out"), force=False, json=False, quiet=True,
                              verbose=0)
    monkeypatch.setattr(demo, "example_missions", lambda: [good])
    assert cmd_demo(args) == 0
    monkeypatch.setattr(demo, "example_missions", lambda: [good, bad])
    assert cmd_demo(args) == 1
    index = (tmp_path / "out" / "index.html").read_text()
    assert "NOT OK: final position" in index and "with feedback" in index


def test_dive_first_prepends_a_heave_down_and_still_reaches_the_goal():
    """When a flown path would surface, the refinement can start the chain with a dive
    (a one-sided heave of at least the given depth) and re-solve the rest."""
    from geoauv.mission.pipeline import kinematic_plan
    from geoauv.mission.refine import dive_first

    m = mission("odin-plan-yaw", goal={"position": [0.6, 0.0, 3.4]},
                start={"position": [0.0, 0.0, 3.0]})
    k = kinematic_plan(m)
    d = dive_first(m, k, 1.0)
    assert d is not None
    first = d.segments[0]
    np.testing.assert_allclose(first.field, [0, 0, 1, 0, 0, 0], atol=1e-12)
    assert first.displacement >= 1.0 - 1e-12
    end = d.trajectory.end_pose()
    np.testing.assert_allclose(end[1], [0.6, 0.0, 3.4], atol=1e-6)
    for seg in d.segments:
        assert d.decoupling.is_decoupling(seg.field, tol=1e-7)


def test_a_chain_flown_faster_keeps_its_motions_and_its_thrusters_within_limits():
    """The refinement's last resort (docs/planning.md): the same chain timed with higher
    speed limits, shorter, and still lengthened where a thruster would saturate."""
    from geoauv.mission import kinematic_plan
    from geoauv.mission.refine import faster
    from geoauv.planning.limits import segment_attainable
    m = mission_from_dict({
        "mission": {"name": "fast", "vehicle": "bluerov2-heavy"},
        "inputs": {"failed": [2, 4]},
        "start": {"position": [0.0, 0.0, 2.0]},
        "goal": {"position": [1.0, 0.5, 2.5], "euler_deg": [0.0, 0.0, 30.0]},
    }, where="t")
    plan = kinematic_plan(m)
    quick = faster(m, plan, 5.0 / 3.0)
    assert quick is not None and quick.total_time < plan.total_time
    np.testing.assert_allclose(quick.chain.p, plan.chain.p)
    np.testing.assert_allclose(quick.options.max_speed, 5.0 / 3.0 * plan.options.max_speed)
    for a, b in zip(quick.trajectory.segments, plan.trajectory.segments, strict=True):
        np.testing.assert_allclose(a.field, b.field)
        assert a.displacement == pytest.approx(b.displacement)
        assert a.duration <= b.duration + 1e-12
    starts = quick.trajectory.segment_start_poses()
    assert all(segment_attainable(m.vehicle, seg, pose, m.inputs)
               for seg, pose in zip(quick.trajectory.segments, starts[:-1], strict=True))
    assert faster(m, plan, 1.0) is None


def test_a_motion_that_is_not_exactly_decoupling_is_named_in_the_verdict():
    """A refined chain whose free field the solver left short of its decoupling
    condition asks a wrench outside the inputs; the verdict says so (the thrusters give
    the rest, and the flight shows the effect)."""
    from dataclasses import replace as dc_replace

    from geoauv.mission import judge
    m = load_mission(MISSIONS / "odin-pitch.toml")
    run = execute(m)
    assert not any(c.kind == "not-decoupling" for c in run.verdict.causes)
    c = run.flight.schedule.controls
    leak = np.zeros_like(c.unattainable)
    leak[:, 0] = 0.02                                    # 0.02 N of surge
    controls = dc_replace(c, unattainable=leak)
    flight = dc_replace(run.flight, schedule=dc_replace(run.flight.schedule,
                                                         controls=controls))
    v = judge(m, run.plan, flight)
    kinds = {c.kind: c for c in v.causes}
    assert "not-decoupling" in kinds and "surge 0.02 N" in kinds["not-decoupling"].text
