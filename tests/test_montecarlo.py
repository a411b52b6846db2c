"""Monte-Carlo robustness studies: perturbations, chunking, Dask, feedback, CLI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from geoauv.dynamics.parameters import ModelParameters
from geoauv.errors import InputError, MissingDependencyError
from geoauv.mission import load_mission, mission_schedule, plan_mission
from geoauv.simulation import simulate, simulate_batch, thruster_input
from geoauv.simulation.inputs import ControlInput
from geoauv.study.montecarlo import montecarlo_options, run_montecarlo
from geoauv.study.perturbations import (
    apply,
    draw,
    parse_distribution,
    parse_perturbation,
    perturbations_from,
)

ROOT = Path(__file__).resolve().parents[1]
HEAVE = ROOT / "examples" / "missions" / "odin-heave.toml"
DT = 0.05
ALL = ["added_mass=normal(0,0.1)", "drag=uniform(-0.2,0.2)", "buoyancy=normal(0,2)",
       "cb_z=normal(0,0.002)", "thruster_gain=normal(0,0.05)",
       "thruster_deadband=uniform(0,0.5)", "current=normal(0,0.05)",
       "initial_position=normal(0,0.05)", "initial_attitude=normal(0,1)"]


@pytest.fixture(scope="module")
def heave():
    m = load_mission(HEAVE)
    plan = plan_mission(m)
    return m, plan, mission_schedule(m, plan)


def test_parse_distributions_and_errors():
    assert parse_distribution("normal(0, 0.1)").args == (0.0, 0.1)
    assert parse_distribution("uniform(-0.2,0.2)").kind == "uniform"
    assert parse_distribution(0.3).kind == "constant"
    p = parse_perturbation("current=normal(0,0.05)")
    assert p.name == "current" and str(p) == "current=normal(0, 0.05)"
    for bad in ("normal(0)", "gauss(0,1)", "normal(0,-1)", "uniform(1,0)", "normal(a,b)"):
        with pytest.raises(InputError):
            parse_distribution(bad)
    with pytest.raises(InputError, match="did you mean 'current'"):
        parse_perturbation("curent=normal(0,1)")
    with pytest.raises(InputError):
        parse_perturbation("current")
    # mission table then CLI overrides; canonical order whatever the declaration order
    ps = perturbations_from({"current": "normal(0, 1)", "drag": "uniform(0, 1)"},
                            ["current=constant(0.2)"])
    assert [q.name for q in ps] == ["drag", "current"]
    assert ps[1].distribution.kind == "constant"


def test_draws_independent_of_chunking_and_order():
    a = draw(perturbations_from(None, ALL), 50, 8, seed=3)
    b = draw(perturbations_from(None, list(reversed(ALL))), 50, 8, seed=3)
    for k in a.values:
        assert np.array_equal(a.values[k], b.values[k])
    part = a.take(10, 20)
    assert np.array_equal(part.values["current"], a.values["current"][10:20])
    cols = a.columns()
    assert "thruster_gain_8" in cols and "initial_attitude_yaw" in cols and "drag" in cols


def test_apply_perturbs_the_model(heave):
    m, plan, _ = heave
    p = ModelParameters.from_vehicle(m.vehicle)
    d = draw(perturbations_from(None, ["added_mass=constant(0.1)", "buoyancy=constant(2)",
                                       "cb_z=constant(0.01)", "current=constant(0.05)",
                                       "drag=constant(-0.5)"]), 4, 8)
    b = apply(p, d, plan.start)
    assert b.params.batch_shape == (4,)
    assert np.allclose(b.params.added_mass[2], 1.1 * p.added_mass)
    assert np.allclose(np.linalg.inv(b.params.metric[1]), b.params.metric_inv[1])
    assert np.allclose(b.params.buoyancy, float(p.buoyancy) + 2)
    assert np.allclose(b.params.cb[:, 2], p.cb[2] + 0.01)
    assert np.allclose(b.params.current, 0.05) and b.params.has_current
    assert np.allclose(b.params.quadratic, 0.5 * p.quadratic)
    assert np.allclose(b.gain, 1.0) and np.allclose(b.deadband, 0.0)


def test_zero_perturbation_gives_the_nominal_run(heave):
    m, plan, s = heave
    v = m.vehicle
    sim = simulate(v, s.duration, thruster_input(v.thruster_matrix, s.forces, s.t,
                                                 limits=v.thrust_limits),
                   initial_pose=plan.start, dt=DT)
    nominal = float(np.linalg.norm(sim.positions[-1] - plan.goal[1]))
    r = run_montecarlo(m, 64, perturbations=[], dt=DT, chunk_size=40)
    assert r.n_samples == 64
    assert np.allclose(r.table["position_error"], nominal, rtol=0, atol=1e-10)
    assert np.all(r.table["status"] == "success")
    assert not r.table["saturated"].any()
    st = r.statistics["position_error"]
    assert st["p95"] == pytest.approx(nominal, abs=1e-10)
    assert r.table["max_tracking_deviation"].min() >= nominal - 1e-10
    # the mission's [montecarlo] defaults: nothing declared
    assert montecarlo_options(m) == {}


def test_same_seed_same_table_for_any_chunk_size(tmp_path):
    a = run_montecarlo(HEAVE, 80, seed=7, perturbations=ALL, dt=DT, chunk_size=16)
    b = run_montecarlo(HEAVE, 80, seed=7, perturbations=ALL, dt=DT, chunk_size=64)
    assert a.columns == b.columns
    for k in a.table:
        assert np.array_equal(a.table[k], b.table[k]), k
    assert a.statistics == b.statistics
    c = run_montecarlo(HEAVE, 80, seed=8, perturbations=ALL, dt=DT, chunk_size=64)
    assert not np.array_equal(a.table["position_error"], c.table["position_error"])
    sens = a.statistics["sensitivity"]
    assert sens["most_influential"] in a.draw_columns
    assert set(sens["rho"]) == set(a.draw_columns)
    assert sum(a.statistics["histograms"]["position_error"]["counts"]) == 80
    a.to_csv(tmp_path / "t.csv")
    rows = (tmp_path / "t.csv").read_text().splitlines()
    assert len(rows) == 81 and rows[0].split(",")[0] == "sample"


def test_gain_and_deadband_are_applied_per_thruster(heave):
    m, plan, s = heave
    v = m.vehicle
    nt = v.n_thrusters
    used = np.flatnonzero(np.abs(s.forces).max(axis=0) > 1e-9)
    assert used.size >= 2
    k = int(used[0])
    # thruster k alone at half gain, then thruster k alone with a huge deadband
    r_gain = run_montecarlo(m, 2, perturbations=[f"thruster_gain=constant({-0.5})"], dt=DT)
    r_nom = run_montecarlo(m, 2, perturbations=[], dt=DT)
    assert not np.allclose(r_gain.table["position_error"], r_nom.table["position_error"])

    # direct check of the per-thruster law against simulate with the modified schedule
    from geoauv.study.montecarlo import _Job, _prepare, _sim_chunk
    job, _ = _prepare(m, DT, False, 0.5)
    assert isinstance(job, _Job)
    p = ModelParameters.from_vehicle(v)
    d = draw([], 2, nt)
    batch = apply(p, d, plan.start)
    gain = np.ones((2, nt))
    gain[0, k] = 0.5
    dead = np.zeros((2, nt))
    dead[1, k] = 1e6                               # thruster k never gives anything
    batch = type(batch)(batch.params, gain, dead, batch.initial_rotation,
                        batch.initial_position)
    out = _sim_chunk(job, batch, closed=False)
    lo, hi = v.thrust_limits
    for i in range(2):
        f = s.forces * gain[i]
        f = np.where(np.abs(f) < dead[i], 0.0, f)
        sim = simulate(v, s.duration, thruster_input(v.thruster_matrix, f, s.t,
                                                     limits=(lo, hi)),
                       initial_pose=plan.start, dt=DT)
        want = np.linalg.norm(sim.positions[-1] - plan.goal[1])
        assert out["position_error"][i] == pytest.approx(want, abs=1e-9)
    assert out["position_error"][0] != pytest.approx(out["position_error"][1], abs=1e-6)


def test_saturation_flag_from_the_gain(heave):
    m, _, s = heave
    lo, hi = m.vehicle.thrust_limits
    ratio = float(np.max(np.abs(s.forces) / np.maximum(np.abs(np.where(s.forces > 0, hi, lo)),
                                                        1e-12)))
    big = 1.05 / ratio - 1.0                      # the largest command 5 % past its limit
    r = run_montecarlo(m, 3, perturbations=[f"thruster_gain=constant({big})"], dt=DT)
    assert r.table["saturated"].all() and r.probability_of_saturation == 1.0
    r = run_montecarlo(m, 3, perturbations=[], dt=DT)
    assert r.probability_of_saturation == 0.0


def test_feedback_reduces_p95_under_a_current():
    pert = ["current=normal(0,0.05)", "thruster_gain=normal(0,0.05)"]
    r = run_montecarlo(HEAVE, 96, seed=11, perturbations=pert, dt=DT, feedback=True,
                       chunk_size=48)
    open_p95 = r.statistics["position_error"]["p95"]
    closed_p95 = r.statistics["closed_loop"]["position_error"]["p95"]
    assert closed_p95 < 0.8 * open_p95
    assert "feedback_position_error" in r.table and "feedback_saturated" in r.table
    assert np.all(r.table["feedback_status"] == "success")


def test_feedback_controller_in_simulate_matches_zero_error(heave):
    """State feedback in the simulators: zero gain adds nothing; batch == single."""
    m, plan, s = heave
    v = m.vehicle
    ctl = thruster_input(v.thruster_matrix, s.forces, s.t, limits=v.thrust_limits)
    calls = []

    def fb(t, r, b, x):
        calls.append(np.shape(b))
        return np.zeros(np.shape(x))

    with_fb = ControlInput(ctl.wrench, ctl.breakpoints, feedback=fb)
    a = simulate(v, 2.0, ctl, initial_pose=plan.start, dt=DT)
    b = simulate(v, 2.0, with_fb, initial_pose=plan.start, dt=DT)
    # the schedule's wrench B·u is formed in the compiled loop (its ThrusterLaw) for a,
    # by numpy between the stages for b: the same to rounding
    assert np.allclose(a.positions, b.positions, rtol=0, atol=1e-15) and calls[0] == (3,)
    p = ModelParameters.from_vehicle(v).batched(3)
    c = simulate_batch(p, 2.0, with_fb, initial_pose=plan.start, dt=DT, record="final")
    assert calls[-1] == (3, 3)
    assert np.allclose(c.positions[:, -1], a.positions[-1], atol=1e-12)

    # a constant push through feedback == the same push as a wrench
    push = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    d = simulate(v, 2.0, ControlInput(lambda t: push, np.zeros(0)), dt=DT)
    e = simulate(v, 2.0, ControlInput(lambda t: np.zeros(6), np.zeros(0),
                                      feedback=lambda t, r, b, x: push), dt=DT)
    assert np.allclose(d.positions, e.positions, atol=1e-12)
    assert np.allclose(e.wrenches, push)


def test_montecarlo_table_in_the_mission(tmp_path):
    text = HEAVE.read_text() + (
        "\n[montecarlo]\nsamples = 20\nseed = 5\ndt = 0.05\nchunk_size = 8\n"
        "[montecarlo.perturb]\ncurrent = \"normal(0, 0.05)\"\n")
    path = tmp_path / "mc.toml"
    path.write_text(text)
    r = run_montecarlo(path)
    assert r.n_samples == 20 and r.info["seed"] == 5 and r.info["chunks"] == 3
    assert r.info["perturbations"] == {"current": "normal(0, 0.05)"}
    bad = tmp_path / "bad.toml"
    bad.write_text(HEAVE.read_text() + "\n[montecarlo]\nsample = 3\n")
    with pytest.raises(InputError, match="montecarlo.sample"):
        run_montecarlo(bad)


def _ns(**kw):
    base = dict(mission=str(HEAVE), samples=48, seed=2, perturb=["current=normal(0,0.03)"],
                scheduler=None, workers=None, chunk_size=16, dt=DT, feedback=None,
                tolerance=None, out=None, json=True, quiet=False)
    base.update(kw)
    return argparse.Namespace(**base)


def test_cli_json_on_stdout_progress_on_stderr(tmp_path, capsys):
    from geoauv.cli.montecarlo import command as cmd_montecarlo
    from geoauv.report.montecarlo import STATS_FILE, TABLE_FILE

    out = tmp_path / "mc"
    code = cmd_montecarlo(_ns(out=str(out), tolerance=10.0))
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert code == 0 and doc["ok"] and doc["samples"] == 48
    assert "montecarlo" in captured.err or "samples" in captured.err
    assert (out / TABLE_FILE).is_file()
    saved = json.loads((out / STATS_FILE).read_text())
    assert saved["position_error"] == doc["position_error"]
    page = (out / "report.html").read_text()
    assert "Monte-Carlo study" in page and "data:image/png;base64," in page
    assert "Spearman" in page and "https://" not in page
    code = cmd_montecarlo(_ns(tolerance=1e-6, feedback=True))
    doc = json.loads(capsys.readouterr().out)
    assert code == 1 and not doc["ok"] and doc["judged"] == "feedback"
    assert "closed_loop" in doc


def test_report_and_text_show_no_round_off(tmp_path, capsys):
    """A pure heave under added-mass errors keeps the attitude exactly level: its
    attitude errors are round-off (~1e-15°). The page, its histogram and the CLI text say
    0 and "no spread", never a number below the display resolution (issue 21)."""
    from display_scan import below_resolution, page_text
    from geoauv.cli.montecarlo import command as cmd_montecarlo

    out = tmp_path / "mc"
    args = _ns(out=str(out), tolerance=10.0, json=False, feedback=True,
               perturb=["added_mass=normal(0,0.1)"])
    assert cmd_montecarlo(args) == 0
    text = capsys.readouterr().out
    assert "attitude error mean 0°" in text
    page = (out / "report.html").read_text()
    bad = below_resolution(text) + below_resolution(page_text(page))
    assert not bad, bad
    stats = json.loads((out / "montecarlo.json").read_text())
    assert stats["attitude_error"]["max"] < 1e-9        # round-off, kept as it is in the file


def test_cli_parser_and_bad_input():
    from geoauv.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["montecarlo", str(HEAVE), "--samples", "10", "--perturb",
                              "drag=uniform(-0.2,0.2)", "--perturb", "current=normal(0,1)",
                              "--workers", "2", "--feedback"])
    assert args.samples == 10 and len(args.perturb) == 2 and args.workers == 2
    assert args.feedback is True
    with pytest.raises(InputError):
        parser.parse_args(["montecarlo", str(HEAVE), "--workers", "2", "--scheduler", "x"])
    with pytest.raises(InputError):
        run_montecarlo(HEAVE, 4, perturbations=["nope=normal(0,1)"], dt=DT)
    with pytest.raises(InputError):
        run_montecarlo(HEAVE, 4, dt=DT, scheduler="tcp://x:1", workers=2)


def test_missing_dask_is_a_clear_error(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)     # import fails
    with pytest.raises(MissingDependencyError):
        run_montecarlo(HEAVE, 4, dt=DT, workers=1)


@pytest.mark.slow
def test_dask_cluster_gives_identical_results():
    distributed = pytest.importorskip("distributed")
    pert = ALL
    local = run_montecarlo(HEAVE, 64, seed=4, perturbations=pert, dt=DT, chunk_size=16,
                           feedback=True)
    with distributed.LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        remote = run_montecarlo(HEAVE, 64, seed=4, perturbations=pert, dt=DT,
                                chunk_size=16, feedback=True,
                                scheduler=cluster.scheduler_address)
        # a running client's cluster: about 4 tasks per worker thread (2 here), so that
        # no worker waits on the last chunk of another
        with distributed.Client(cluster) as client:
            cut = run_montecarlo(HEAVE, 64, seed=4, perturbations=pert, dt=DT,
                                 scheduler=client)
    assert cut.info["chunks"] == 8 and cut.info["chunk_size"] == 8
    assert np.array_equal(cut.table["position_error"],
                          run_montecarlo(HEAVE, 64, seed=4, perturbations=pert,
                                         dt=DT).table["position_error"])
    assert remote.info["executed"].startswith("dask")
    assert remote.statistics == local.statistics
    for k in local.table:
        assert np.array_equal(local.table[k], remote.table[k]), k


def test_run_with_feedback_reports_both(heave):
    from geoauv.mission import execute
    from geoauv.report.run import summarise

    m, plan, _ = heave
    out = summarise(execute(m, feedback=True))
    fb = out["feedback"]
    assert fb["open_loop"]["final_position_error"] == out["final_position_error"]
    assert fb["closed_loop"]["status"] == "success"
    assert fb["final_position_error"] < fb["open_loop"]["final_position_error"]
    assert "feedback" not in summarise(execute(m))


ROBUSTNESS = ROOT / "examples" / "missions" / "odin-pitch-heave-robustness.toml"


def test_lqr_feedback_corrects_the_surge_no_input_pushes_on():
    """Issue 10 item 5: ODIN with vertical thrusters only cannot push in surge; the
    finite-horizon LQR corrects a surge error by heaving while pitched, constant PD gains
    on the input span never do.  The robustness example's p95 final position error with
    feedback: within its 0.1 m tolerance with LQR (0.057 m at 1000 samples), not with PD
    (0.28 m)."""
    lqr = run_montecarlo(ROBUSTNESS, 64, seed=5, feedback=True, feedback_law="lqr")
    pd = run_montecarlo(ROBUSTNESS, 64, seed=5, feedback=True, feedback_law="pd")
    p95 = {name: r.statistics["closed_loop"]["position_error"]["p95"]
           for name, r in (("lqr", lqr), ("pd", pd))}
    assert p95["lqr"] < 0.1 < p95["pd"]
    assert lqr.statistics["closed_loop"]["probability_of_saturation"] == 0.0
    assert lqr.info["feedback_law"] == "lqr" and lqr.info["bandwidth"] is None
    with pytest.raises(InputError, match="feedback_law"):
        run_montecarlo(ROBUSTNESS, 4, feedback=True, feedback_law="bang-bang")


def test_lqr_gains_lie_in_the_input_span_and_follow_the_grid(heave):
    from geoauv.mission.lqr import schedule_gains
    from geoauv.mission.tracking import flown_reference, integrator_times
    m, plan, s = heave
    grid, stages = integrator_times(s.duration, DT, s.t[1:])
    ref = flown_reference(m, plan, s, DT, stages)
    times, kp, kd = schedule_gains(m, s, ref, DT)
    np.testing.assert_allclose(times, grid[:-1])
    proj = m.inputs.basis @ m.inputs.basis.T
    for k in (kp, kd):
        assert k.shape == (times.size, 6, 6)
        np.testing.assert_allclose(np.einsum("ij,kjl->kil", proj, k), k, atol=1e-9)
    # the final pose error is weighed hardest: the position gain grows toward the end
    assert np.abs(kp[-1]).max() > np.abs(kp[0]).max()


@pytest.mark.parametrize("law", ["lqr", "pd"])
def test_compiled_tracking_law_equals_its_python_feedback(heave, law):
    """The tracking controller flown by the compiled stepping loop (its ThrusterLaw)
    equals the same controller called from Python between the stages, one vehicle and a
    batch with perturbed thrusters (gains and deadbands)."""
    from dataclasses import replace

    from geoauv.mission.tracking import (
        TrackingController,
        feedback_input,
        integrator_times,
        tabulated_reference,
    )
    from geoauv.simulation.inputs import ThrusterLaw

    m, plan, s = heave
    v = m.vehicle
    _, stages = integrator_times(s.duration, DT, s.t[1:])
    ref = tabulated_reference(plan, stages)
    ctl = TrackingController.for_mission(m, s, ref, 2.0, law=law, dt=DT)
    compiled = feedback_input(ctl, v.thruster_matrix)
    assert isinstance(compiled.law, ThrusterLaw)
    from geoauv.geometry.rotations import rotation_from_euler

    start = (plan.start[0] @ rotation_from_euler(0.05, -0.03, 0.02),
             plan.start[1] + [0.05, -0.02, 0.1])    # off the reference: the law works
    a = simulate(v, s.duration, compiled, initial_pose=start, dt=DT)
    b = simulate(v, s.duration, replace(compiled, law=None), initial_pose=start, dt=DT)
    # to round-off (measured 4e-16 m, 3e-14 N over a 2.4 m flight)
    assert np.abs(a.positions - b.positions).max() < 1e-12
    assert np.abs(a.rotations - b.rotations).max() < 1e-12
    assert np.abs(a.wrenches - b.wrenches).max() < 1e-10
    # the recorded wrenches, taken at all record times at once (the feedback's
    # ``at_times``), equal the feedback called once per record time
    fb = compiled.feedback
    assert fb is not None and getattr(fb, "at_times", None) is not None
    one_by_one = replace(compiled, feedback=lambda t, r, b_, x: fb(t, r, b_, x))
    c1 = simulate(v, s.duration, one_by_one, initial_pose=start, dt=DT)
    assert np.array_equal(c1.positions, a.positions)
    assert np.abs(c1.wrenches - a.wrenches).max() < 1e-10
    assert np.abs(a.wrenches).max() > 1.0
    # a batch through perturbed thrusters: gain, deadband per member
    rng = np.random.default_rng(2)
    n = 4
    gain = 1 + 0.05 * rng.normal(size=(n, v.n_thrusters))
    dead = rng.uniform(0, 0.5, size=(n, v.n_thrusters))
    lo, hi = v.thrust_limits

    def fb(t, r, b_, x):
        f = gain * ctl.command(t, r, b_, x)
        f = np.where(np.abs(f) < dead, 0.0, f)
        return np.clip(f, lo, hi) @ v.thruster_matrix.T

    p = ModelParameters.from_vehicle(v).batched(n)
    zero = np.zeros((n, 6))
    py = ControlInput(lambda t: zero, s.t[1:].copy(), feedback=fb)
    cl = replace(py, law=ctl.thruster_law(v.thruster_matrix, gain=gain, deadband=dead))
    c = simulate_batch(p, s.duration, cl, initial_pose=start, dt=DT, record="final")
    d = simulate_batch(p, s.duration, py, initial_pose=start, dt=DT, record="final")
    assert np.abs(c.positions - d.positions).max() < 1e-12
    assert np.abs(c.twists - d.twists).max() < 1e-12
    assert c.saturated is not None and d.saturated is None
    # the feedback acts (without it the members end 0.1-0.2 m elsewhere): an ignored or
    # mis-signed law in the loop cannot pass the comparison above
    off = replace(cl, feedback=None, law=replace(cl.law, allocation=None))
    e = simulate_batch(p, s.duration, off, initial_pose=start, dt=DT, record="final")
    assert np.abs(e.positions - c.positions).max() > 0.05


def test_compiled_riccati_recursion_equals_the_numpy_one():
    """The compiled backward recursion (geoauv.mission.riccati) against the textbook
    numpy loop, on random stable-ish steps with m = 2 and m = 6 inputs."""
    from geoauv.mission.riccati import riccati_gains

    rng = np.random.default_rng(11)
    for m in (2, 6):
        k_n, n = 40, 12
        phi = np.eye(n) + 0.05 * rng.normal(size=(k_n, n, n))
        gam = 0.1 * rng.normal(size=(k_n, n, m))
        h = rng.uniform(0.005, 0.02, size=k_n)
        qf = np.diag(rng.uniform(1, 100, size=n))
        q_rate = np.diag(rng.uniform(0.1, 10, size=n))
        r_rate = np.diag(rng.uniform(0.1, 1, size=m))
        got = np.empty((k_n, m, n))
        riccati_gains(phi, gam, h, qf, q_rate, r_rate, got)
        s = qf
        want = np.empty_like(got)
        for k in range(k_n - 1, -1, -1):
            a, b = phi[k], gam[k]
            bs = b.T @ s
            want[k] = np.linalg.solve(r_rate * h[k] + bs @ b, bs @ a)
            s = q_rate * h[k] + a.T @ s @ (a - b @ want[k])
            s = 0.5 * (s + s.T)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_step_each_is_one_step_of_the_simulator():
    """step_each: every state its own step of the grid and its own held wrench, in one
    compiled call, equals simulate() over that one step."""
    from geoauv import load_vehicle
    from geoauv.geometry.se3 import exp
    from geoauv.simulation.simulator import step_each

    v = load_vehicle("bluerov2-heavy")
    rng = np.random.default_rng(4)
    grid = np.concatenate([[0.0], np.cumsum(rng.uniform(0.005, 0.05, size=9))])
    steps = rng.integers(0, 9, size=7)
    rot, pos = exp(rng.normal(scale=0.5, size=(7, 6)))
    xi = rng.normal(scale=0.3, size=(7, 6))
    w = rng.normal(scale=20, size=(7, 6))
    r1, b1, x1, ok = step_each(ModelParameters.from_vehicle(v), grid, steps, rot, pos, xi, w)
    assert ok.all()
    for i, k in enumerate(steps):
        h = grid[k + 1] - grid[k]
        sim = simulate(v, h, w[i], initial_pose=(rot[i], pos[i]), initial_twist=xi[i], dt=h,
                       t0=grid[k])
        np.testing.assert_allclose(b1[i], sim.positions[-1], rtol=0, atol=1e-14)
        np.testing.assert_allclose(x1[i], sim.twists[-1], rtol=0, atol=1e-13)


def test_a_feedback_added_to_a_thruster_input_is_not_dropped(heave):
    """thruster_input carries the law of its open-loop thrusters; a Python feedback put
    beside it later (dataclasses.replace) is still flown, as with no law at all."""
    from dataclasses import replace

    from geoauv.simulation import thruster_input

    m, plan, s = heave
    v = m.vehicle
    ctl = thruster_input(v.thruster_matrix, s.forces, times=s.t)
    assert ctl.law is not None

    def fb(t, r, b, x):
        return -20.0 * np.concatenate([b - plan.start[1], np.zeros(3)])

    a = simulate(v, 2.0, replace(ctl, feedback=fb), initial_pose=plan.start, dt=DT)
    b = simulate(v, 2.0, replace(ctl, feedback=fb, law=None), initial_pose=plan.start, dt=DT)
    c = simulate(v, 2.0, ctl, initial_pose=plan.start, dt=DT)
    assert np.abs(a.positions - b.positions).max() < 1e-12
    assert np.abs(a.positions - c.positions).max() > 1e-3     # the feedback acts
