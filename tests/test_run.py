"""End-to-end mission runs: geoauv.report.run, .demo and .figures, and geoauv.cli.run."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("matplotlib")

from geoauv.cli import build_parser  # noqa: E402
from geoauv.cli.run import command as cmd_run  # noqa: E402
from geoauv.errors import MissionError  # noqa: E402
from geoauv.io import MANIFEST, is_geoauv_output  # noqa: E402
from geoauv.mission import load_mission  # noqa: E402
from geoauv.report import figures  # noqa: E402
from geoauv.report.browser import browser_unavailable_reason, check_page_in_chromium  # noqa: E402
from geoauv.report.demo import example_missions, run_demo  # noqa: E402
from geoauv.report.run import POSITION_TOLERANCE, RUN_FILES, run_mission  # noqa: E402
from geoauv.simulation import simulate, thruster_input  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
POSE_HEADER = ["t", "x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg", "qw", "qx", "qy", "qz",
               "nu1", "nu2", "nu3", "omega1_deg_s", "omega2_deg_s", "omega3_deg_s"]
SUMMARY_KEYS = ("mission", "vehicle", "feasible", "reason", "segments", "total_time",
                "final_position_error", "final_attitude_error", "max_tracking_deviation",
                "saturations", "unattainable", "thrust_squared_integral",
                "planner_final_pose_error", "ok", "verdict", "final_pose", "final_error_per_axis",
                "tolerance")
FAST_DT = 0.05        # integrator step for the tests (the missions use 0.01 s)


def fast_copy(src: Path, folder: Path, dt: float = FAST_DT) -> Path:
    """A copy of a mission file with a coarser integrator step."""
    text = src.read_text()
    assert "[simulation]" not in text
    dst = folder / src.name
    dst.write_text(text + f"\n[simulation]\ndt = {dt}\n")
    return dst


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every example mission run once (fast integrator step): {stem: (mission path, out)}."""
    base = tmp_path_factory.mktemp("runs")
    missions = example_missions()
    assert {p.stem for p in missions} >= {"odin-heave", "odin-pitch-heave",
                                          "bluerov2-return-home"}
    out = {}
    for src in missions:
        path = fast_copy(src, base)
        target = base / "out" / src.stem
        summary = run_mission(path, target, figures="all")
        out[src.stem] = (path, target, summary)
    return out


def previous_results(out, text):
    """A folder like one an earlier run wrote (manifest) holding marker.txt."""
    out.mkdir()
    (out / MANIFEST).write_text('{"written_by": "geoauv", "command": "run"}\n')
    (out / "marker.txt").write_text(text)
    return out


def test_every_example_writes_every_file(runs):
    for stem, (path, out, _summary) in runs.items():
        names = sorted(p.name for p in out.iterdir() if p.name != MANIFEST)
        assert names == sorted(RUN_FILES), stem
        assert is_geoauv_output(out), stem
        disk = json.loads((out / "summary.json").read_text())
        for key in SUMMARY_KEYS:
            assert key in disk, (stem, key)
        assert disk["mission"] == load_mission(path).name
        assert disk["feasible"] is True
        assert disk["segments"] and disk["total_time"] > 0
        assert disk["final_position_error"] >= 0 and disk["max_tracking_deviation"] >= 0
        assert disk["max_tracking_deviation"] >= disk["final_position_error"] - 1e-12
        assert 0 <= disk["final_attitude_error"] <= 180
        assert disk["thrust_squared_integral"]["total"] == pytest.approx(
            sum(disk["thrust_squared_integral"]["per_thruster"].values()))
        # the verdict rules (geoauv.mission.verdict): tolerance, or the stated expectation
        kinds = {c["kind"] for c in disk["verdict"]["causes"]}
        if disk["expect"] is None:
            within = (disk["final_position_error"] <= disk["tolerance"]["position"]
                      and disk["final_attitude_error"] <= disk["tolerance"]["attitude_deg"])
        else:
            lo, hi = disk["expect"]["final_position_error"]
            within = lo <= disk["final_position_error"] <= hi
        assert disk["ok"] == disk["verdict"]["ok"] == (
            within and "saturation" not in kinds and "surfacing" not in kinds
            and disk["simulation"]["status"] == "success"), stem
        assert disk["ok"], (stem, disk["verdict"]["cause"])     # every shipped mission
        for name in ("planned.csv", "simulated.csv"):
            header, data = read_csv(out / name)
            assert header == POSE_HEADER
            assert data[0, 0] == 0.0
            assert data[-1, 0] == pytest.approx(disk["total_time"] + disk["extra_time"])
            assert np.allclose(np.linalg.norm(data[:, 7:11], axis=1), 1.0)
        for name in ("wrench.png", "pose.png", "thrusters.png", "path3d.png"):
            assert (out / name).read_bytes().startswith(PNG)
        doc = json.loads((out / "thrusters.json").read_text())
        assert len(doc["thrusters"]) == len(doc["thrust"][0])
        html = (out / "report.html").read_text()
        for text in (disk["mission"], disk["vehicle"], "Sources", "Controllability",
                     "Decoupling vector fields", "geoauv-data", "geoauv-charts",
                     "data:image/png;base64"):
            assert text in html, (stem, text)


def test_planned_csv_follows_the_plan_and_starts_at_the_start(runs):
    path, out, summary = runs["odin-pitch-heave"]
    _, plan = read_csv(out / "planned.csv")
    _, sim = read_csv(out / "simulated.csv")
    assert np.allclose(plan[0, 1:4], [0, 0, 1.5]) and np.allclose(sim[0, 1:4], [0, 0, 1.5])
    assert np.allclose(plan[-1, 1:4], [1.25, 0, 3.665063509461097], atol=1e-9)
    assert plan[:, 5].max() == pytest.approx(30.0, abs=1e-6)          # pitch 30°
    dev = np.linalg.norm(plan[:, 1:4] - sim[:, 1:4], axis=1)
    assert dev.max() == pytest.approx(summary["max_tracking_deviation"])
    assert summary["final_position_error"] == pytest.approx(
        np.linalg.norm(sim[-1, 1:4] - [1.25, 0, 3.665063509461097]))


def test_final_error_matches_an_independent_simulation_of_the_export(runs):
    for stem in ("odin-heave", "bluerov2-return-home"):
        path, out, summary = runs[stem]
        mission = load_mission(path)
        v = mission.vehicle
        header, data = read_csv(out / "thrusters.csv")
        cols = [header.index(f"{th.name}_thrust_N") for th in v.thrusters]
        t, forces = data[:, 0], data[:, cols]
        duration = summary["total_time"] + summary["extra_time"]
        run = simulate(v, duration, thruster_input(v.thruster_matrix, forces, t,
                                                   limits=v.thrust_limits),
                       initial_pose=mission.start, dt=mission.simulation.dt)
        goal_r, goal_b = load_mission(path).goal
        err = float(np.linalg.norm(run.positions[-1] - goal_b))
        assert abs(err - summary["final_position_error"]) < 1e-6, stem
        assert np.allclose(run.positions[-1], summary["final_position"], atol=1e-6)


def test_failed_thruster_gets_no_thrust(runs):
    path, out, summary = runs["bluerov2-return-home"]
    header, data = read_csv(out / "thrusters.csv")
    assert np.all(data[:, header.index("T3_thrust_N")] == 0.0)
    assert summary["thrust_squared_integral"]["per_thruster"]["T3"] == 0.0
    assert summary["ok"] and summary["final_position_error"] < POSITION_TOLERANCE


BAD = {
    "unknown-vehicle": ('vehicle = "no-such-rov"', "[goal]\nposition = [1.0, 0, 0]"),
    "nan-goal": ('vehicle = "odin"', "[goal]\nposition = [nan, 0, 0]"),
    "unit": ('vehicle = "odin"', '[goal]\nposition = {value = [1, 0, 0], unit = "ft"}'),
    "thruster-range": ('vehicle = "bluerov2-heavy"',
                       "[inputs]\nfailed = [9]\n[goal]\nposition = [1.0, 0, 0]"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_mission_raises_and_leaves_the_folder_untouched(tmp_path, case):
    vehicle, rest = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(f'[mission]\nname = "bad"\n{vehicle}\n{rest}\n')
    out = previous_results(tmp_path / "out", "old content")
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(MissionError):
        run_mission(path, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "marker.txt"]
    assert (out / "marker.txt").read_text() == "old content"
    args = argparse.Namespace(mission=str(path), out=str(out), json=True,
                              check_browser=False, quiet=True)
    with pytest.raises(MissionError):
        cmd_run(args)


def test_failure_while_writing_leaves_the_folder_untouched(tmp_path, monkeypatch):
    """A failure of the writing itself (the disk, not a stage of the report) leaves the
    previous folder as it was and nothing beside it."""
    from geoauv.report import run as report_run

    path = fast_copy(example_missions()[0], tmp_path, dt=0.1)
    out = previous_results(tmp_path / "out", "old")

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(report_run, "write_bytes", broken)
    with pytest.raises(OSError, match="No space left"):
        run_mission(path, out, figures="all")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, "out"])
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "marker.txt"]


def test_a_figure_failing_keeps_the_rest_of_the_run(tmp_path, monkeypatch):
    """issue 19 item 3: a stage failing late (a figure) is named by the verdict and the
    rest of the run is written; the previous results give way to it."""
    path = fast_copy(example_missions()[0], tmp_path, dt=0.1)
    out = previous_results(tmp_path / "out", "old")

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(figures, "pose_figure", broken)
    summary = run_mission(path, out, figures="all")
    assert summary["ok"] is False and summary["verdict"]["status"] == "incomplete"
    assert "the figure pose.png failed (RuntimeError: figure failed)" in \
        summary["verdict"]["cause"]
    assert not (out / "pose.png").exists() and (out / "wrench.png").is_file()
    assert json.loads((out / "summary.json").read_text())["failures"] == summary["failures"]
    assert (out / "marker.txt").read_text() == "old"     # not geoauv's (no file list): kept


def test_rerun_replaces_old_content(tmp_path):
    src = next(p for p in example_missions() if p.stem == "odin-heave")
    path = fast_copy(src, tmp_path, dt=0.1)
    out = tmp_path / "out"
    run_mission(path, out)
    (out / "mine.txt").write_text("mine")       # not geoauv's: kept
    (out / "stale.png").write_text("old")       # listed as geoauv's: replaced
    doc = json.loads((out / MANIFEST).read_text())
    (out / MANIFEST).write_text(json.dumps({**doc, "files": [*doc["files"], "stale.png"]}))
    run_mission(path, out)
    assert not (out / "stale.png").exists() and (out / "summary.json").is_file()
    assert (out / "mine.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, "out"])


def test_infeasible_missions_write_a_summary_and_report_that_say_why(tmp_path, capsys):
    src = next(p for p in example_missions() if p.stem == "odin-heave")
    text = src.read_text().replace("position = [0.0, 0.0, 2.5]", "position = [0.0, 0.0, 3.0]")
    assert "3.0]" in text
    path = tmp_path / "short.toml"
    path.write_text(text + "\n[simulation]\ndt = 0.1\n")
    summary = run_mission(path, tmp_path / "a")
    assert summary["feasible"] is False and not summary["ok"] and summary["reason"]
    assert summary["reason"] in (tmp_path / "a" / "report.html").read_text()

    no_path = tmp_path / "heave-only.toml"
    no_path.write_text('[mission]\nname = "heave-only"\nvehicle = "odin"\n[inputs]\n'
                       'axes = [3]\n[goal]\nposition = [1.0, 0, 0]\n[planner]\n'
                       'time_budget = 1.0\n')
    out = tmp_path / "b"
    args = argparse.Namespace(mission=str(no_path), out=str(out), json=True,
                              check_browser=False, quiet=False)
    assert cmd_run(args) == 1
    captured = capsys.readouterr()
    doc = json.loads(captured.out)                      # stdout is only the JSON
    assert doc["feasible"] is False and doc["reason"]
    assert "planning" in captured.err
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "report.html", "summary.json"]
    assert doc["reason"] in (out / "report.html").read_text()


def test_cmd_run_exit_code_and_parsers(tmp_path, capsys):
    parser = build_parser()
    src = next(p for p in example_missions() if p.stem == "bluerov2-return-home")
    path = fast_copy(src, tmp_path, dt=0.1)
    args = parser.parse_args(["run", str(path), "--out", str(tmp_path / "o"), "--json"])
    assert args.func is cmd_run
    code = args.func(args)
    doc = json.loads(capsys.readouterr().out)
    assert code == (0 if doc["ok"] else 1)
    demo = parser.parse_args(["demo"])
    assert demo.out == "geoauv-demo"


def test_demo_writes_an_index(tmp_path):
    srcs = [p for p in example_missions() if p.stem in ("odin-heave", "odin-pitch")]
    paths = [fast_copy(p, tmp_path, dt=0.1) for p in srcs]
    result = run_demo(tmp_path / "demo", missions=paths)
    index = (tmp_path / "demo" / "index.html").read_text()
    for p in paths:
        assert f'href="{p.stem}/report.html"' in index
        assert (tmp_path / "demo" / p.stem / "summary.json").is_file()
    assert result["ok"] == all(s["ok"] for s in result["missions"])


def test_figures_return_png():
    t = np.linspace(0.0, 2.0, 21)
    w = np.outer(np.sin(t), np.arange(1.0, 7.0))
    lim = (-np.ones(3), np.array([1.0, np.inf, 2.0]))
    rot = np.broadcast_to(np.eye(3), (21, 3, 3))
    for png in (figures.wrench_figure(t, w, w),
                figures.pose_figure(t, w, t, w),
                figures.thruster_figure(t, w[:, :3], lim, ["a", "b", "c"], commands=w[:, :3]),
                figures.path3d_figure(w[:, :3], w[:, :3], rot, 5)):
        assert png.startswith(PNG)
    with pytest.raises(ValueError):
        figures.thruster_figure(t, w[:, :3], lim, ["a"])


@pytest.mark.browser
def test_report_passes_the_browser_check(runs):
    reason = browser_unavailable_reason()
    if reason:
        pytest.skip(f"headless Chromium check unavailable: {reason}")
    path, out, summary = runs["odin-pitch-heave"]
    check = check_page_in_chromium(out / "report.html")
    if not check.available:
        pytest.skip(check.message)
    assert check.ok, check.message
    # the pose, wrench and thruster charts drawn by the page, the pose's readout under
    # the pointer naming both lines with their unit
    assert check.charts == check.charts_ready == 3, check.message
    assert check.chart_ink > 0.005
    assert check.chart_readout.startswith("t ") and "planned" in check.chart_readout
    assert "simulated" in check.chart_readout and " m" in check.chart_readout


def test_auto_step_and_energy_in_wh(tmp_path):
    """[actuation] step = "auto" picks the largest step within the error bound; thrusters
    with a power model give the energy in Wh."""
    import json

    from geoauv.report.run import run_mission

    veh = tmp_path / "odin-p.toml"
    veh.write_text('[vehicle]\nname = "odin-p"\nbase = "odin"\n' + "".join(
        f'[[thrusters]]\nname = "T{k}"\npower = [1.0, 0.0, 0.5]\n' for k in range(1, 9)))
    mission = tmp_path / "m.toml"
    mission.write_text(
        '[mission]\nname = "auto"\nvehicle = "odin-p.toml"\n[inputs]\naxes = [3, 4, 5]\n'
        '[goal]\nposition = [0.0, 0.0, 2.5]\n[[segments]]\nfield = [0, 0, 1, 0, 0, 0]\n'
        'displacement = 2.5\nduration = 8.0\n[simulation]\ndt = 0.05\n'
        '[actuation]\nstep = "auto"\nstep_mode = "mean"\nstep_bound_position = 0.05\n')
    run_mission(mission, tmp_path / "out")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["schedule"]["mode"] == "mean" and s["schedule"]["step"] > 0.05
    assert s["energy_wh"]["total"] > 0


def test_few_switch_mission_is_flown_as_its_thrust_schedule(tmp_path):
    """scaling = "few-switch": the run simulates the piecewise-constant thrust schedule
    (at most k switchings per motion) and ends at the goal."""
    import json

    from geoauv.report.run import run_mission

    m = tmp_path / "fs.toml"
    m.write_text('[mission]\nname = "fs"\nvehicle = "odin"\n[inputs]\naxes = [3, 4, 5]\n'
                 '[goal]\nposition = [0.0, 0.0, 2.0]\n[planner]\nscaling = "few-switch"\n'
                 'switches = 1\n[simulation]\ndt = 0.02\n')
    run_mission(m, tmp_path / "out")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["schedule"]["mode"] == "few-switch (k = 1)" and s["schedule"]["step"] is None
    assert s["schedule"]["steps"] <= 3  # 2 arcs + the rest row
    assert s["final_position_error"] < 1e-3 and s["ok"]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.none(),
                          st.integers(-5, 5)), max_size=12))
def test_rounded_rows_equal_the_per_value_rule(row):
    """The JSON rounding of a row of floats at once (the fast path) writes each value as
    the per-value rule does: 10 significant digits, |x| < 1e-12 as 0."""
    from geoauv.report.run import _round_doc

    def one(v):
        if isinstance(v, float):
            return 0.0 if abs(v) < 1e-12 else float(f"{v:.10g}")
        return v

    floats = [float(v) for v in row if v is not None]
    assert _round_doc({"r": floats}) == {"r": [one(v) for v in floats]}
    assert _round_doc([row, floats]) == [[one(v) for v in row], [one(v) for v in floats]]
