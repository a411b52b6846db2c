"""Hostile and careless input through every command (issue 14): exit 2, exactly one line
on stderr, no traceback, no warning, nothing deleted.  The corpus is written by
tests/hostile_corpus.py; most commands run in-process (geoauv.cli.main), a few as real
processes to check the real stderr and exit code."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geoauv.cli import main  # noqa: E402
from geoauv.io import MANIFEST, is_geoauv_output  # noqa: E402
from hostile_corpus import GOOD_MISSION, GOOD_VEHICLE, build  # noqa: E402


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under root (hidden ones too) with a digest of its content."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames:
            out[os.path.relpath(os.path.join(dirpath, name), root)] = "dir"
        for name in filenames:
            p = os.path.join(dirpath, name)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, root)] = hashlib.sha1(fh.read()).hexdigest()
    return out


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    return d, build(d)


def run_cli(argv, capsys):
    code = main(["-q", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(code, err, label):
    lines = err.splitlines()
    assert code == 2, (label, code, err)
    assert len(lines) == 1, (label, err)
    assert lines[0].startswith("geoauv: error: "), (label, err)
    assert "Traceback" not in err and "Warning" not in err, (label, err)
    assert "internal error" not in err, (label, err)


VEHICLE_COMMANDS = {
    "show": lambda v, m: ["show", v],
    "show-json": lambda v, m: ["show", v, "--json"],
    "simulate": lambda v, m: ["simulate", v, "--duration", "0.1"],
    "connection": lambda v, m: ["connection", v],
    "connection-symbolic": lambda v, m: ["connection", v, "--symbolic", "--json"],
    "simulate-json": lambda v, m: ["simulate", v, "--duration", "0.1", "--json", "--method",
                                   "RK45"],
    "analyze": lambda v, m: ["analyze", v, "--axes", "3,4,5"],
    "plan": lambda v, m: ["plan", "--vehicle", v, "--axes", "3,4,5", "--goal", "0,0,1,0,0,0"],
    "plan-mission": lambda v, m: ["plan", m],
    "run": lambda v, m: ["run", m, "--out", "results"],
    "montecarlo": lambda v, m: ["montecarlo", m, "--samples", "2"],
    "atlas": lambda v, m: ["atlas", v, "--out", "results", "--case", "none", "--workers", "1"],
}


def test_every_command_refuses_every_bad_vehicle_file(corpus, capsys, monkeypatch):
    d, cases = corpus
    monkeypatch.chdir(d)
    before = snapshot(d)
    for name, path in cases["vehicles"]:
        mission = str(d / f"mission-{name}.toml")
        for command, argv in VEHICLE_COMMANDS.items():
            code, _, err = run_cli(argv(path, mission), capsys)
            assert_refused(code, err, (name, command))
            if command in ("show", "simulate", "analyze"):
                assert name in err or "vehicle" in err, (name, command, err)
    assert snapshot(d) == before


def test_every_mission_command_refuses_every_bad_mission(corpus, capsys, monkeypatch):
    d, cases = corpus
    monkeypatch.chdir(d)
    before = snapshot(d)
    for name, path in cases["missions"]:
        commands = [["plan", path], ["run", path, "--out", "results"],
                    ["montecarlo", path, "--samples", "2"]]
        if name.startswith(("samples", "seed", "mc-")):
            commands = [["montecarlo", path]]    # the [montecarlo] table: montecarlo reads it
        for argv in commands:
            code, _, err = run_cli(argv, capsys)
            assert_refused(code, err, (name, argv[0]))
            field = {"extra-time": "extra_time", "method": "simulation.method",
                     "samples": "samples", "seed": "seed"}
            for prefix, word in field.items():
                if name.startswith(prefix):
                    assert word in err, (name, err)
            if name.startswith("method"):
                assert "rkmk4, RK45" in err, err
    assert snapshot(d) == before


def test_bad_arguments_are_refused_before_any_work(corpus, capsys, monkeypatch):
    d, cases = corpus
    monkeypatch.chdir(d)
    monkeypatch.setenv("HOME", str(d / "user-folder"))
    before = snapshot(d)
    for name, argv in cases["arguments"] + [("home", ["run", str(d / "missions" / "good.toml"),
                                                       "--out", str(d / "user-folder"),
                                                       "--force"])]:
        code, _, err = run_cli(argv, capsys)
        assert_refused(code, err, name)
        if "-out-" in name:
            assert "--out" in err, (name, err)
        for word in ("samples", "seed", "duration", "record-dt", "method", "tolerance"):
            if word in name:
                assert word in err, (name, err)
    assert snapshot(d) == before


def test_size_refusals_give_the_estimate(corpus, capsys):
    d, _ = corpus
    good = str(d / "good.toml")
    code, _, err = run_cli(["simulate", good, "--duration", "1e12"], capsys)
    assert code == 2 and "1e+13 samples" in err and "PiB" in err
    code, _, err = run_cli(["montecarlo", str(d / "missions" / "good.toml"), "--samples",
                            "1000000000000"], capsys)
    assert code == 2 and "1,000,000,000,000" in err and "TiB" in err


def test_relative_vehicle_path_without_toml_is_relative_to_the_mission(corpus, capsys,
                                                                        tmp_path, monkeypatch):
    d, _ = corpus
    monkeypatch.chdir(tmp_path)          # somewhere else: the path must not depend on it
    code, out, err = run_cli(["plan", str(d / "missions" / "good.toml"), "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["feasible"] is True


@pytest.fixture
def fast_figures(monkeypatch):
    """Runs whose figures are a stub PNG: these tests are about the files, not the plots."""
    from geoauv.report import figures

    for name in ("wrench_figure", "pose_figure", "thruster_figure", "path3d_figure"):
        monkeypatch.setattr(figures, name, lambda *a, **k: b"\x89PNG\r\n\x1a\n")


def mission_in(folder: Path, extra: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "rov.toml").write_text(GOOD_VEHICLE)
    path = folder / "m.toml"
    path.write_text(GOOD_MISSION.format(vehicle="rov.toml", extra=extra))
    return path


def test_out_replaces_only_what_geoauv_wrote(tmp_path, capsys, monkeypatch, fast_figures):
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    assert is_geoauv_output(tmp_path / "out")
    doc = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert doc["command"] == "run" and doc["written_by"] == "geoauv"
    # leftovers of a run killed by SIGTERM: removed by the next run into the same place
    for kind in ("new", "old"):
        left = tmp_path / f".out.{kind}-abc123"
        left.mkdir()
        (left / MANIFEST).write_text('{"written_by": "geoauv"}')
        (left / "summary.json").write_text("{}")
    (tmp_path / ".out.new-empty").mkdir()
    lookalike = tmp_path / ".out.old-mine"            # not geoauv's: kept
    lookalike.mkdir()
    (lookalike / "notes.txt").write_text("mine")
    (tmp_path / "out" / "stale.txt").write_text("old")
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    assert not (tmp_path / "out" / "stale.txt").exists()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [".out.old-mine", "in", "out"], names
    # --force replaces a user's folder (never the current folder or a file)
    user = tmp_path / "mine"
    user.mkdir()
    (user / "a.txt").write_text("x")
    assert run_cli(["run", mission, "--out", "mine"], capsys)[0] == 2
    assert (user / "a.txt").exists()
    assert run_cli(["run", mission, "--out", "mine", "--force"], capsys)[0] == 0
    assert not (user / "a.txt").exists() and is_geoauv_output(user)


def test_simulate_out_file_rule(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("t.csv", "t.json"):
        assert run_cli(["simulate", "odin", "--duration", "0.2", "--out", name], capsys)[0] == 0
        first = (tmp_path / name).read_bytes()
        assert run_cli(["simulate", "odin", "--duration", "0.3", "--out", name], capsys)[0] == 0
        assert (tmp_path / name).read_bytes() != first        # geoauv's own file: replaced
    (tmp_path / "data.csv").write_text("mine\n")
    code, _, err = run_cli(["simulate", "odin", "--duration", "0.2", "--out", "data.csv"],
                           capsys)
    assert_refused(code, err, "user csv")
    assert (tmp_path / "data.csv").read_text() == "mine\n"
    assert run_cli(["simulate", "odin", "--duration", "0.2", "--out", "data.csv",
                    "--force"], capsys)[0] == 0
    assert (tmp_path / "data.csv").read_text().startswith("t,")


def test_montecarlo_without_spread_reports_it(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    code, out, err = run_cli(["montecarlo", mission, "--samples", "4", "--perturb",
                              "added_mass=constant(0.1)", "--out", "mc", "--json"], capsys)
    assert code in (0, 1), err
    doc = json.loads(out)
    pe = doc["position_error"]
    assert pe["max"] == pytest.approx(pe["p50"], rel=1e-9, abs=1e-15)
    assert (tmp_path / "mc" / "report.html").is_file()
    assert json.loads((tmp_path / "mc" / MANIFEST).read_text())["command"] == "montecarlo"


def test_help_of_every_writing_command_states_the_out_rule(capsys):
    for command in ("run", "demo", "montecarlo", "simulate", "atlas"):
        assert main([command, "--help"]) == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "--force" in text and "geoauv wrote" in text, command
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    assert MANIFEST in readme and "--force" in readme


def _real(argv, cwd, env=None):
    src = str(Path(__file__).parents[1] / "src")
    full_env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", ""),
                "PYTHONWARNINGS": "default", **(env or {})}
    return subprocess.run([sys.executable, "-m", "geoauv.cli", *argv], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=120, check=False)


def test_real_processes_exit_2_with_one_line(corpus):
    d, _ = corpus
    before = snapshot(d)
    huge = d / "missions" / "huge-displacement.toml"
    huge.write_text('[mission]\nname = "huge"\nvehicle = "odin"\n[inputs]\naxes = [3, 4, 5]\n'
                    '[[segments]]\nfield = [0, 0, 1, 0, 0, 0]\ndisplacement = 1e308\n'
                    'duration = 1e308\n')
    cases = [["show", str(d / "latin-1.toml")],
             ["simulate", "odin", "--duration", "1e12"],
             ["run", str(d / "missions" / "good.toml"), "--out", "."],
             ["montecarlo", str(d / "missions" / "good.toml"), "--seed=-1"],
             ["plan", str(huge)]]
    for argv in cases:
        proc = _real(argv, d)
        assert proc.returncode in (1, 2) if argv[0] == "plan" else proc.returncode == 2, \
            (argv, proc.returncode, proc.stderr)
        assert len(proc.stderr.splitlines()) == 1, (argv, proc.stderr)
        assert "Warning" not in proc.stderr and "Traceback" not in proc.stderr
    huge.unlink()
    assert snapshot(d) == before
    proc = _real([], d)
    assert proc.returncode == 2 and "usage: geoauv" in proc.stderr and proc.stdout == ""


def test_histogram_of_errors_one_ulp_apart():
    """Errors that differ by one ulp used to fail ("Too many bins for data range")."""
    import numpy as np

    from geoauv.report.figures import montecarlo_figure

    x = np.full(4, 0.0721)
    x[1:] = np.nextafter(x[1:], 1.0)
    table = {"position_error": x, "attitude_error": np.full(4, 1e-14)}
    stats = {"position_error": {"p95": 0.0721}, "attitude_error": {}, "sensitivity": {}}
    assert montecarlo_figure(table, stats).startswith(b"\x89PNG")


_SLOW_FIGURES = """
import sys, time
import geoauv.report.figures as figures
original = figures.pose_figure
def slow(*args, **kwargs):
    time.sleep(60)
    return original(*args, **kwargs)
figures.pose_figure = slow
from geoauv.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_interrupted_run_keeps_the_previous_results(tmp_path, capsys, monkeypatch,
                                                     fast_figures):
    """Interrupted while writing its figures, a run leaves the previous folder intact: SIGINT
    exits 130 and cleans up; SIGTERM kills it, and the next run into the same place removes
    the half-built sibling it left."""
    import signal

    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    before = snapshot(tmp_path / "out")
    src = str(Path(__file__).parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = subprocess.Popen([sys.executable, "-c", _SLOW_FIGURES, "run", mission,
                                 "--out", "out"], cwd=tmp_path, env=env,
                                stderr=subprocess.PIPE, text=True)
        assert proc.stderr is not None
        for line in proc.stderr:
            if line.startswith("geoauv: figures"):
                break
        proc.send_signal(sig)
        proc.wait(timeout=60)
        assert snapshot(tmp_path / "out") == before
        left = sorted(p.name for p in tmp_path.glob(".out.*"))
        if sig == signal.SIGINT:
            assert proc.returncode == 130 and left == [], (proc.returncode, left)
    assert proc.returncode == -signal.SIGTERM and len(left) == 1, left
    assert left[0].startswith(".out.new-") and is_geoauv_output(tmp_path / left[0])
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    assert sorted(p.name for p in tmp_path.glob(".out.*")) == []
