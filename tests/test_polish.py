"""The direct method in the pipeline (issue 22): the polish of a geometric plan, the
fallback when no chain arrives, and the optional extra they need.

The optimisation tests use short BlueROV2 Heavy motions (IPOPT converges in tens of
iterations there); the two tests that solve still take ~35 CPU-s together and are
marked slow.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np
import pytest

from geoauv.cli import main
from geoauv.errors import MissionError
from geoauv.geometry import se3
from geoauv.mission import load_mission, mission_from_dict

MISSION = """
[mission]
name = "short polish"
vehicle = "bluerov2-heavy"
[inputs]
failed = [5]
[start]
position = [0, 0, 2]
[goal]
position = [1.0, 0.5, 2.5]
euler_deg = [0, 0, 30]
[planner]
scaling = "time-optimal"
{extra}
[controls]
potential = "in-span"
"""


def _mission_file(tmp_path, extra='polish = "time"'):
    path = tmp_path / "m.toml"
    path.write_text(MISSION.format(extra=extra))
    return path


# ------------------------------------------------------------------ without the extra
@pytest.mark.parametrize("argv", [
    ["run", "{m}", "--out", "{out}", "--polish", "time"],
    ["run", "{m}", "--out", "{out}", "--fallback"],
    ["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal", "0,0,1,0,0,0",
     "--polish", "effort"],
    # a mission file asking for the polish (-q: no progress line before the error)
    ["-q", "run", "{mp}", "--out", "{out}"],
    ["-q", "plan", "{mp}"],
])
def test_polish_without_the_extra_exits_2_with_one_line(argv, tmp_path, monkeypatch,
                                                        capsys):
    plain = _mission_file(tmp_path, extra="")
    polished = tmp_path / "p.toml"
    polished.write_text(MISSION.format(extra='polish = "time"'))
    out = tmp_path / "out"
    monkeypatch.setitem(sys.modules, "casadi", None)   # import casadi raises ImportError
    args = [a.format(m=plain, mp=polished, out=out) for a in argv]
    code = main(args)
    stdout, err = capsys.readouterr()
    assert code == 2, (stdout, err)
    assert err.count("\n") == 1 and "geoauv[optimal]" in err and "Traceback" not in err
    assert not out.exists()                            # nothing written


def test_polish_options_are_checked(tmp_path):
    base = load_mission(_mission_file(tmp_path, extra=""))
    assert base.polish == "off" and base.fallback is False
    on = load_mission(_mission_file(tmp_path))
    assert on.polish == "time" and on.fallback is True      # fallback follows the polish
    off = load_mission(_mission_file(tmp_path, extra='polish = "effort"\nfallback = false'))
    assert off.polish == "effort" and off.fallback is False
    with pytest.raises(MissionError, match="planner.polish"):
        load_mission(_mission_file(tmp_path, extra='polish = "fast"'))
    with pytest.raises(MissionError, match="planner.fallback"):
        load_mission(_mission_file(tmp_path, extra='fallback = "yes"'))
    segments = {"mission": {"vehicle": "odin"}, "inputs": {"axes": [3]},
                "segments": [{"field": [0, 0, 1, 0, 0, 0], "displacement": 1.0,
                              "duration": 5.0}],
                "planner": {"polish": "time"}}
    with pytest.raises(MissionError, match="planner mission"):
        mission_from_dict(segments)


# ------------------------------------------------------------------ the geodesic guess
def test_geodesic_guess_is_the_geodesic_with_its_twists_and_least_squares_thrust():
    from geoauv import load_vehicle
    from geoauv.dynamics import inverse_dynamics
    from geoauv.geometry.rotations import rotation_from_euler, rotation_from_quaternion
    from geoauv.planning.direct import geodesic_guess

    v = load_vehicle("bluerov2-heavy")
    working = [0, 1, 2, 3, 5, 6, 7]
    start = (rotation_from_euler(0.1, -0.2, 0.3), np.array([0.0, 0.5, 2.0]))
    goal = (rotation_from_euler(-0.4, 0.3, 2.0), np.array([2.0, -1.0, 4.0]))
    g = geodesic_guess(v, working, start, goal, intervals=40, duration=12.0)
    assert g.states.shape == (13, 41) and g.forces.shape == (7, 40)
    rot = rotation_from_quaternion(g.states[3:7].T)
    np.testing.assert_allclose(rot[0], start[0], atol=1e-12)
    np.testing.assert_allclose(rot[-1], goal[0], atol=1e-10)
    np.testing.assert_allclose(g.states[0:3, -1], goal[1], atol=1e-10)
    np.testing.assert_allclose(g.states[7:, [0, -1]], 0.0, atol=1e-12)   # rest to rest
    # every node lies on g0 · exp(s ξ), ξ = log(g0⁻¹ g1); the twist is the derivative
    xi = se3.log(*se3.compose(*se3.inverse(*start), *goal))
    h = 12.0 / 40
    for k in range(1, 40):
        rel = se3.log(*se3.compose(*se3.inverse(*start), rot[k], g.states[0:3, k]))
        along = (rel @ xi) / (xi @ xi)
        np.testing.assert_allclose(rel, along * xi, atol=1e-9)
        ahead = se3.log(*se3.compose(*se3.inverse(rot[k], g.states[0:3, k]), rot[k + 1],
                                     g.states[0:3, k + 1]))
        behind = se3.log(*se3.compose(*se3.inverse(rot[k - 1], g.states[0:3, k - 1]),
                                      rot[k], g.states[0:3, k]))
        np.testing.assert_allclose((ahead + behind) / (2 * h), g.states[7:, k],
                                   atol=2e-3 * np.linalg.norm(xi))
    # the thrust: least squares of the model's wrench at the middle of an interval
    lo, hi = v.thrust_limits
    assert np.all(g.forces >= lo[working, None]) and np.all(g.forces <= hi[working, None])
    mid, s = 0.5 / 40, 3 * (0.5 / 40) ** 2 - 2 * (0.5 / 40) ** 3
    sd, sdd = 6 * mid * (1 - mid) / 12.0, (6 - 12 * mid) / 144.0
    r_mid = start[0] @ se3.exp(s * xi)[0]
    w = inverse_dynamics(v, r_mid, sd * xi, sdd * xi)
    u = np.linalg.lstsq(v.thruster_matrix[:, working], w, rcond=None)[0]
    np.testing.assert_allclose(g.forces[:, 0], np.clip(u, lo[working], hi[working]),
                               atol=1e-9)


# ------------------------------------------------------------------ with CasADi
@pytest.fixture(scope="module")
def rov(tmp_path_factory):
    pytest.importorskip("casadi")
    from geoauv.mission import fly_schedule, judge, mission_schedule, plan_mission

    path = _mission_file(tmp_path_factory.mktemp("rov"))
    mission = load_mission(path)
    plan = plan_mission(mission)
    flight = fly_schedule(mission, plan, mission_schedule(mission, plan))
    return mission, plan, flight, judge(mission, plan, flight)


@pytest.mark.slow   # ~25 CPU-s: three optimisations, two IPOPT solves each
def test_polish_is_kept_only_when_it_arrives(rov, monkeypatch):
    from geoauv.mission import polish as polish_mod

    mission, plan, flight, verdict = rov
    assert verdict.ok
    opt = polish_mod.optimise(mission, plan, flight, verdict)
    # two starts, the geometric plan's flight and the SE(3) geodesic; the shortest that
    # arrives is kept
    assert opt.polished is not None and opt.direct is not None and opt.fallback is None
    assert opt.polished.solution.options.warm and not opt.direct.solution.options.warm
    assert opt.kept is not None and opt.method == opt.kept.method
    assert opt.kept.verdict.ok and opt.kept.arrives             # it flies to the goal
    assert opt.kept.duration < plan.total_time
    assert opt.kept.duration == min(c.duration for c in opt.candidates if c.arrives)
    assert opt.sentence.startswith("geometric ") and opt.sentence.endswith("all arrive")
    assert opt.moved is not None and opt.moved["duration"] < 0
    # the summary and the report show both plans, the chain it started from and how far
    # the polish moved it
    from geoauv.mission import MissionRun
    from geoauv.report.mission_page import mission_page
    from geoauv.report.run import summarise

    run = MissionRun(mission, plan, plan, None, opt.kept.schedule, opt.kept.flight,
                     polish_mod.method_verdict(opt, verdict), optimisation=opt)
    summary = summarise(run)
    assert summary["method"] == opt.method and summary["ok"]
    assert summary["total_time"] == pytest.approx(opt.kept.duration)
    assert summary["optimisation"]["geometric"]["duration"] == pytest.approx(plan.total_time)
    assert "(minimum time): geometric" in summary["verdict"]["cause"]
    summary["files"] = []
    html = mission_page(run, summary, {}, viewer=None, failed=[])
    for text in ("Direct optimisation", "How far the flown plan is from the geometric motion",
                 "Kinematic motions of the geometric chain", "Decoupling vector fields",
                 opt.kept.solution.return_status, ", flown"):
        assert text in html, text
    # the same input gives the same answer, to the bit
    again = polish_mod.optimise(mission, plan, flight, verdict)
    assert again.to_json() == opt.to_json()
    np.testing.assert_array_equal(again.kept.schedule.forces, opt.kept.schedule.forces)

    # a polish whose answer does not fly to the goal is never kept (IPOPT's answer with
    # its forces halved stands in for one that converged somewhere useless)
    spoiled = replace(opt.kept.solution, forces=0.5 * opt.kept.solution.forces)
    monkeypatch.setattr(polish_mod, "solve_direct", lambda *a, **k: spoiled)
    bad = polish_mod.optimise(mission, plan, flight, verdict)
    assert bad.polished is not None and not bad.polished.arrives
    assert bad.direct is not None and not bad.direct.arrives
    assert bad.method == "geometric" and bad.kept is None
    assert "does not arrive" in bad.notes[0]
    run_verdict = polish_mod.method_verdict(bad, verdict)
    assert run_verdict.ok and "geometric plan" in run_verdict.summary


@pytest.mark.slow   # ~10 CPU-s
def test_fallback_when_no_chain_arrives(rov, monkeypatch):
    from geoauv.mission import execute
    from geoauv.mission import polish as polish_mod
    from geoauv.mission.verdict import judge_infeasible

    mission, plan, _, _ = rov
    # no chain: the direct method from the SE(3) geodesic is tried and kept if it arrives
    infeasible = replace(plan, feasible=False, reason="no chain found (test)")
    opt = polish_mod.optimise(mission, infeasible, None, judge_infeasible("no chain"))
    assert opt.method == "direct" and opt.fallback is not None and opt.fallback.arrives
    assert opt.kept is opt.fallback and opt.polished is None and opt.direct is None
    assert opt.fallback.solution.guess == "SE(3) geodesic" and opt.fallback.solution.ok
    # IPOPT's answer on the CasADi model ends where geoauv's simulator flies it: the
    # symbolic model and the simulator are one model
    flown = opt.fallback.flight.simulation
    np.testing.assert_allclose(flown.positions[-1], opt.fallback.solution.states[0:3, -1],
                               atol=5e-3)
    assert opt.fallback.flight.final_position_error < 5e-3
    assert opt.fallback.flight.final_attitude_error_deg < 0.2
    summary = polish_mod.method_verdict(opt, judge_infeasible("no chain")).summary
    assert "direct method from the SE(3) geodesic" in summary and "no chain" in summary
    # through the pipeline: a run whose planner finds no chain is flown by the direct plan
    import geoauv.mission.pipeline as pipeline

    monkeypatch.setattr(pipeline, "kinematic_plan", lambda m: infeasible)
    run = execute(replace(mission, polish="off", fallback=True))
    assert run.ok and run.method == "direct" and run.flight is not None
    assert "direct method" in run.verdict.headline
    assert run.schedule.allocation.method == "direct (IPOPT)"
    assert run.optimisation is not None and run.optimisation.fallback is not None
    np.testing.assert_array_equal(run.schedule.forces, opt.fallback.schedule.forces)
    # ... never kept when it does not arrive: the run stays NOT OK
    spoiled = replace(opt.fallback.solution, forces=0.0 * opt.fallback.solution.forces)
    monkeypatch.setattr(polish_mod, "solve_direct", lambda *a, **k: spoiled)
    none = polish_mod.optimise(mission, infeasible, None, judge_infeasible("no chain"))
    assert none.method == "geometric" and none.kept is None
    assert "does not arrive" in none.notes[-1]
    run = execute(replace(mission, polish="off", fallback=True))
    assert not run.ok and run.method == "geometric" and run.flight is None
    assert run.verdict.status == "infeasible"
    assert "the direct method did not arrive either" in run.verdict.cause
