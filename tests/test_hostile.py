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
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geoauv.cli import main  # noqa: E402
from geoauv.io import MANIFEST, is_geoauv_output  # noqa: E402
from geoauv.report.contents import RUN_FILES, run_files  # noqa: E402
from hostile_corpus import GOOD_MISSION, GOOD_VEHICLE, build  # noqa: E402


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under root (hidden ones too) with a digest of its content."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames:
            out[os.path.relpath(os.path.join(dirpath, name), root)] = "dir"
        for name in filenames:
            p = os.path.join(dirpath, name)
            if os.path.islink(p):
                out[os.path.relpath(p, root)] = "link to " + os.readlink(p)
                continue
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


def _leftover(path: Path, files: dict[str, str], state: str = "complete") -> None:
    """A hidden folder as a killed run leaves it (the manifest lists its files)."""
    path.mkdir()
    (path / MANIFEST).write_text(json.dumps({"written_by": "geoauv", "state": state,
                                             "files": sorted(files)}))
    for name, text in files.items():
        (path / name).write_text(text)


def test_out_replaces_only_what_geoauv_wrote(tmp_path, capsys, monkeypatch, fast_figures):
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "out", "--figures", "all"], capsys)[0] == 0
    assert is_geoauv_output(tmp_path / "out")
    doc = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert doc["command"] == "run" and doc["written_by"] == "geoauv"
    assert set(doc["files"]) == set(RUN_FILES)
    # leftovers of a run killed by SIGTERM: removed by the next run into the same place
    for kind in ("new", "old"):
        _leftover(tmp_path / f".out.{kind}-abc123", {"summary.json": "{}"})
    (tmp_path / ".out.new-empty").mkdir()
    lookalike = tmp_path / ".out.old-mine"            # not geoauv's: kept
    lookalike.mkdir()
    (lookalike / "notes.txt").write_text("mine")
    # a stale file geoauv wrote goes; the user's files in the folder stay
    (tmp_path / "out" / "stale.png").write_text("old")
    manifest = json.loads((tmp_path / "out" / MANIFEST).read_text())
    manifest["files"].append("stale.png")
    (tmp_path / "out" / MANIFEST).write_text(json.dumps(manifest))
    (tmp_path / "out" / "my-notes.txt").write_text("mine")
    (tmp_path / "out" / "data").mkdir()
    (tmp_path / "out" / "data" / "log.csv").write_text("a,b\n")
    (tmp_path / "out" / "empty-folder").mkdir()
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    assert not (tmp_path / "out" / "stale.png").exists()
    # the PNGs of the first run were geoauv's: a run without figures (the default) removes
    # them with the rest of its old files
    assert not list((tmp_path / "out").glob("*.png"))
    assert set(json.loads((tmp_path / "out" / MANIFEST).read_text())["files"]) == set(
        run_files())
    assert (tmp_path / "out" / "my-notes.txt").read_text() == "mine"
    assert (tmp_path / "out" / "data" / "log.csv").read_text() == "a,b\n"
    assert (tmp_path / "out" / "empty-folder").is_dir()
    assert "my-notes.txt" not in json.loads((tmp_path / "out" / MANIFEST).read_text())["files"]
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [".out.old-mine", "in", "out"], names
    # --force writes into a user's folder: its files are kept, same-named ones replaced
    user = tmp_path / "mine"
    user.mkdir()
    (user / "a.txt").write_text("x")
    (user / "summary.json").write_text("my summary")
    code, _, err = run_cli(["run", mission, "--out", "mine"], capsys)
    assert_refused(code, err, "user folder")
    assert (user / "a.txt").exists() and not is_geoauv_output(user)
    assert run_cli(["run", mission, "--out", "mine", "--force"], capsys)[0] == 0
    assert (user / "a.txt").read_text() == "x" and is_geoauv_output(user)
    assert json.loads((user / "summary.json").read_text())["mission"] == "heave"
    # an empty folder holds nothing to lose
    (tmp_path / "empty").mkdir()
    assert run_cli(["run", mission, "--out", "empty"], capsys)[0] == 0


def test_a_mission_kept_in_the_results_folder_reruns_in_place(tmp_path, capsys, monkeypatch,
                                                              fast_figures):
    """issue 23: `geoauv run res/my-mission.toml --out res` keeps the mission, its vehicle
    and the user's notes."""
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "res"], capsys)[0] == 0
    mission_in(tmp_path / "res")                      # res/m.toml and res/rov.toml
    (tmp_path / "res" / "my-notes.txt").write_text("notes")
    before = {n: (tmp_path / "res" / n).read_text() for n in ("m.toml", "rov.toml",
                                                             "my-notes.txt")}
    for _ in range(2):
        code, _, err = run_cli(["run", "res/m.toml", "--out", "res"], capsys)
        assert code == 0, err
        for name, text in before.items():
            assert (tmp_path / "res" / name).read_text() == text, name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "res"]


def test_a_user_file_with_the_name_of_a_result_is_refused_before_the_work(
        tmp_path, capsys, monkeypatch, fast_figures):
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    figs = ["--figures", "all"]
    assert run_cli(["run", mission, "--out", "res", *figs], capsys)[0] == 0
    manifest = json.loads((tmp_path / "res" / MANIFEST).read_text())
    manifest["files"].remove("pose.png")              # as if a run had not drawn it
    (tmp_path / "res" / MANIFEST).write_text(json.dumps(manifest))
    (tmp_path / "res" / "pose.png").write_bytes(b"my own figure")
    code, _, err = run_cli(["run", mission, "--out", "res", *figs], capsys)
    assert_refused(code, err, "clash")
    assert "pose.png" in err and "--force" in err
    assert (tmp_path / "res" / "pose.png").read_bytes() == b"my own figure"
    # a run that draws no pose.png (the default) leaves the user's file alone
    assert run_cli(["run", mission, "--out", "res"], capsys)[0] == 0
    assert (tmp_path / "res" / "pose.png").read_bytes() == b"my own figure"
    assert run_cli(["run", mission, "--out", "res", "--force", *figs], capsys)[0] == 0
    assert (tmp_path / "res" / "pose.png").read_bytes().startswith(b"\x89PNG")


def test_force_never_replaces_a_folder_holding_home(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    home = tmp_path / "users" / "me"
    home.mkdir(parents=True)
    (home / "thesis.tex").write_text("mine")
    monkeypatch.setenv("HOME", str(home))
    for out in (str(tmp_path / "users"), str(home)):
        code, _, err = run_cli(["run", mission, "--out", out, "--force"], capsys)
        assert_refused(code, err, out)
        assert "home folder" in err, err
    assert (home / "thesis.tex").read_text() == "mine"


def test_the_output_location_is_checked_before_the_work(tmp_path, capsys, monkeypatch):
    """A location that cannot be written, or lacks room, is refused before any work (the
    mission is never loaded: it does not even exist)."""
    import shutil

    from geoauv import io

    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    (tmp_path / "file").write_text("x")
    code, _, err = run_cli(["run", mission, "--out", "file/sub/out"], capsys)
    assert_refused(code, err, "under a file")
    assert "not a folder" in err
    real_access = os.access
    monkeypatch.setattr(io.os, "access", lambda p, mode: False if Path(p) == tmp_path
                        else real_access(p, mode))
    code, _, err = run_cli(["run", mission, "--out", "res"], capsys)
    assert_refused(code, err, "not writable")
    assert "not writable" in err and str(tmp_path) in err
    monkeypatch.setattr(io.os, "access", real_access)
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(io.shutil, "disk_usage",
                        lambda p: usage._replace(free=100_000))
    for argv in (["run", mission, "--out", "res"],
                 ["simulate", "odin", "--duration", "1000", "--record-dt", "0.01", "--out",
                  "t.csv"]):
        code, _, err = run_cli(argv, capsys)
        assert_refused(code, err, argv[0])
        assert "free" in err and "needs about" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "in"]


def test_a_killed_swap_is_restored_before_the_work(tmp_path, capsys, monkeypatch,
                                                   fast_figures):
    """issue 23 item 6: killed between the two renames of the swap, a run leaves DIR
    missing and the previous results in .DIR.old-*; the next run restores them first (so
    that interrupting it too loses nothing) and says so."""
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "res"], capsys)[0] == 0
    (tmp_path / "res" / "notes.txt").write_text("mine")
    before = snapshot(tmp_path / "res")
    (tmp_path / "res").rename(tmp_path / ".res.old-k1ll3d")
    bad = tmp_path / "in" / "bad.toml"
    bad.write_text("[mission]\nnam = 1\n")
    code, _, err = run_cli(["run", str(bad), "--out", "res"], capsys)
    assert code == 2                                   # a bad mission, found after the restore
    assert "restored" in err and ".res.old-k1ll3d" in err, err
    assert snapshot(tmp_path / "res") == before
    (tmp_path / "res").rename(tmp_path / ".res.old-k1ll3d")
    code, _, err = run_cli(["run", mission, "--out", "res"], capsys)
    assert code == 0 and "restored" in err
    assert (tmp_path / "res" / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "res"]
    # killed after the swap, before the old folder was emptied: the next run cleans it
    # but keeps what it cannot tell is geoauv's
    _leftover(tmp_path / ".res.old-late", {"summary.json": "{}", "report.html": "x"})
    (tmp_path / ".res.old-late" / "someone-elses.txt").write_text("keep")
    assert run_cli(["run", mission, "--out", "res"], capsys)[0] == 0
    assert sorted(p.name for p in (tmp_path / ".res.old-late").iterdir()) == [
        MANIFEST, "someone-elses.txt"]


def test_stage_lines_name_the_users_folder(tmp_path, capsys, monkeypatch, fast_figures):
    monkeypatch.chdir(tmp_path)
    mission = mission_in(tmp_path / "in")
    from geoauv.report.demo import run_demo

    lines: list[str] = []
    run_demo(tmp_path / "demo", missions=[mission], progress=lines.append)
    done = [x for x in lines if x.startswith("done:")]
    assert done and all(".new-" not in x for x in done), done
    assert any(str(tmp_path / "demo" / "m") in x for x in done), done


def test_one_writer_per_folder(tmp_path, capsys, monkeypatch):
    """A folder another geoauv is writing is refused before any work, naming the folder and
    the process; the lock is gone afterwards."""
    from geoauv.io import LOCK_SUFFIX, output_lock

    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time\n"
                               "from geoauv.io import output_lock\n"
                               "with output_lock('res'):\n"
                               "    print('locked', flush=True); time.sleep(60)\n"],
                              cwd=tmp_path, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "locked\n"
        code, _, err = run_cli(["run", mission, "--out", "res"], capsys)
        assert_refused(code, err, "locked")
        assert f"another geoauv (pid {holder.pid}) is writing" in err and "res" in err
    finally:
        holder.kill()
        holder.wait()
    # the killed holder's lock file is stale: the kernel released its lock
    assert (tmp_path / f".res{LOCK_SUFFIX}").exists()
    with output_lock(tmp_path / "res"):
        with output_lock(tmp_path / "res"):          # the same process may nest it
            pass
    assert not (tmp_path / f".res{LOCK_SUFFIX}").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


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
import signal, sys, time

# a terminal gives a program SIGINT unblocked, with its default handling; a suite started
# in the background by a non-interactive shell hands its children SIGINT and SIGQUIT
# ignored (POSIX; measured from /proc/self/status), and the child then rightly ignored
# the test's Ctrl-C, slept its 60 s and finished its run
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
signal.signal(signal.SIGINT, signal.default_int_handler)
import geoauv.report.figures as figures
original = figures.pose_figure
def slow(*args, **kwargs):
    sys.stderr.write("test: drawing the pose figure\\n")
    sys.stderr.flush()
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
    assert run_cli(["run", mission, "--out", "out", "--figures", "all"], capsys)[0] == 0
    before = snapshot(tmp_path / "out")
    src = str(Path(__file__).parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = subprocess.Popen([sys.executable, "-c", _SLOW_FIGURES, "run", mission,
                                 "--out", "out", "--figures", "all"], cwd=tmp_path, env=env,
                                stderr=subprocess.PIPE, text=True)
        assert proc.stderr is not None
        said = []
        # once the figures are being drawn (the pose figure sleeps)
        for line in proc.stderr:
            said.append(line)
            if line.startswith("test: drawing the pose figure"):
                break
        assert any(x.startswith("geoauv: figures") for x in said), said
        sent = time.monotonic()
        proc.send_signal(sig)
        rest = proc.communicate(timeout=300)[1]
        waited = time.monotonic() - sent
        # what the child said and how long it took to end, should it have finished its
        # run instead of stopping
        why = (sig, proc.returncode, f"{waited:.1f} s", "".join(said)[-600:], rest[-600:])
        assert snapshot(tmp_path / "out") == before, why
        left = sorted(p.name for p in tmp_path.glob(".out.*"))
        if sig == signal.SIGINT:
            assert proc.returncode == 130 and left == [], (proc.returncode, left)
    # killed, it leaves its half-built folder and its lock file (which the kernel
    # unlocked): the next run takes the lock over and removes both
    assert proc.returncode == -signal.SIGTERM and len(left) == 2, left
    assert left[0] == ".out.geoauv-lock"
    assert left[1].startswith(".out.new-") and is_geoauv_output(tmp_path / left[1])
    assert run_cli(["run", mission, "--out", "out"], capsys)[0] == 0
    assert sorted(p.name for p in tmp_path.glob(".out.*")) == []


# ---------------------------------------------------------------------------- issue 23
def test_ctrl_c_at_any_instant_says_interrupted(tmp_path, capsys, monkeypatch, fast_figures):
    """Ctrl-C 0.1 s and 0.3 s after the start (and once the work has begun): "geoauv:
    interrupted", exit 130, no traceback, the previous results untouched and nothing left
    beside them.  The signal is sent at that instant, or — on a machine so loaded that
    Python's own start-up takes longer — as soon as geoauv's first line has run (``-X
    importtime`` reports the import of geoauv._console, which installs the handler):
    before that the process is Python's, not geoauv's."""
    import signal
    import threading
    import time

    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    assert run_cli(["run", mission, "--out", "res"], capsys)[0] == 0
    before = snapshot(tmp_path / "res")
    src = str(Path(__file__).parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src, "PYTHONWARNINGS": "default"}
    for delay in (0.1, 0.3, 1.5):
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-X", "importtime", "-m", "geoauv", "-q",
                                 "run", mission, "--out", "res"], cwd=tmp_path, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.stderr is not None
        lines: list[str] = []
        ready = threading.Event()

        def read(stream=proc.stderr, lines=lines, ready=ready) -> None:
            for line in stream:
                lines.append(line)
                if "geoauv._console" in line:
                    ready.set()
            ready.set()

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        assert ready.wait(timeout=60)
        time.sleep(max(0.0, start + delay - time.perf_counter()))
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
        reader.join(timeout=60)
        err = "".join(x for x in lines if not x.startswith("import time:"))
        if proc.returncode == 0:                   # finished first (a fast machine)
            continue
        assert (proc.returncode, err) == (130, "geoauv: interrupted\n"), (delay, err)
        assert snapshot(tmp_path / "res") == before
        assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "res"], delay


_SLOW_RUN = """
import sys, time
import geoauv.report.figures as figures
original = figures.pose_figure
def slow(*args, **kwargs):
    time.sleep(float(sys.argv[1]))
    return original(*args, **kwargs)
figures.pose_figure = slow
from geoauv.cli import main
sys.exit(main(sys.argv[2:]))
"""


def test_two_runs_into_one_folder(tmp_path, capsys, monkeypatch):
    """Two processes writing the same --out: the second is refused with "another geoauv …
    is writing" while the first holds the folder; started together, one writes and the
    other is refused (or waits its turn by finishing after it) — never two exit 0 with a
    broken folder."""
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    src = str(Path(__file__).parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src}

    def start(sleep: float) -> subprocess.Popen[str]:
        return subprocess.Popen([sys.executable, "-c", _SLOW_RUN, str(sleep), "run", mission,
                                 "--out", "res"], cwd=tmp_path, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    first = start(5.0)
    assert first.stderr is not None
    for line in first.stderr:                      # it holds the folder from here on
        if line.startswith("geoauv: loading mission"):
            break
    second = start(0.0)
    _, err2 = second.communicate(timeout=300)
    _, err1 = first.communicate(timeout=300)
    assert first.returncode == 0, err1
    assert second.returncode == 2, err2
    assert f"another geoauv (pid {first.pid}) is writing" in err2, err2
    assert len(err2.splitlines()) == 1
    files = json.loads((tmp_path / "res" / MANIFEST).read_text())["files"]
    assert set(files) == set(run_files()) and all((tmp_path / "res" / f).is_file()
                                                  for f in files)
    # started at the same instant
    a, b = start(0.0), start(0.0)
    results = [(p.wait(timeout=300), p.communicate()[1]) for p in (a, b)]
    codes = sorted(code for code, _ in results)
    assert codes in ([0, 0], [0, 2]), results
    for code, err in results:
        if code == 2:
            assert "another geoauv" in err, err
    files = json.loads((tmp_path / "res" / MANIFEST).read_text())["files"]
    assert all((tmp_path / "res" / f).is_file() for f in files)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "res"]


_IMPORTS = """
import sys
from geoauv.cli import main
code = main(sys.argv[1:])
heavy = sorted(m for m in ("numpy", "scipy", "numba", "matplotlib") if m in sys.modules)
print(code, " ".join(heavy))
"""


def test_bad_arguments_are_answered_before_the_heavy_imports(corpus):
    """issue 21: a bad argument is answered before numpy, scipy, Numba or matplotlib is
    imported (benchmarks/bench_bad_arguments.py measures the CPU time)."""
    d, cases = corpus
    src = str(Path(__file__).parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    names = ("simulate-duration-negative", "simulate-method-bogus", "run-out-dot",
             "run-mission-missing", "montecarlo-samples-zero", "montecarlo-workers-1e6",
             "montecarlo-scheduler-bogus", "plan-goal-nan", "show-unknown-preset",
             "analyze-axes-bad", "simulate-out-user-file", "unknown-command")
    argv = dict(cases["arguments"])
    for name in names:
        proc = subprocess.run([sys.executable, "-c", _IMPORTS, "-q", *argv[name]], cwd=d,
                              env=env, capture_output=True, text=True, timeout=60, check=False)
        assert proc.stdout.split("\n")[0].strip() == "2", (name, proc.stdout, proc.stderr)
        assert len(proc.stderr.splitlines()) == 1, (name, proc.stderr)


def test_workers_beyond_the_samples_are_cut_with_a_note(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    import tempfile

    monkeypatch.chdir(tmp_path)
    scratch = tmp_path / "tmpdir"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    monkeypatch.setattr(tempfile, "tempdir", None)
    mission = str(mission_in(tmp_path / "in"))
    code, out, err = run_cli(["montecarlo", mission, "--samples", "2", "--workers", "5",
                              "--json"], capsys)
    assert code in (0, 1), err
    assert "--workers 5 is more than the 2 samples; starting 2 worker(s)" in err
    assert json.loads(out)["executed"] == "dask (LocalCluster of 2 workers)"
    assert list(scratch.iterdir()) == []            # its scratch space went with it


def test_ansi_escapes_in_names_never_reach_the_terminal(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "v.toml").write_text('[vehicle]\nname = "red\\u001b[31mROV\\u001b[0m"\n'
                                     'base = "odin"\n')
    code, out, err = run_cli(["show", "v.toml"], capsys)
    assert code == 0, err
    assert "\x1b" not in out and "red\\x1b[31mROV" in out
    code, out, err = run_cli(["show", "v.toml", "--json"], capsys)
    assert code == 0 and "\x1b" not in out
    assert json.loads(out)["name"] == "red\x1b[31mROV\x1b[0m"


# ---------------------------------------------------------------------------- issue 19 item 3
def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


@pytest.mark.parametrize("failing", ["figure", "decoupling", "planning"])
def test_a_run_failing_late_keeps_its_work(tmp_path, capsys, monkeypatch, fast_figures,
                                           failing):
    """Whatever fails late in `run` — a figure, the decoupling's sampling while the report
    is written, the planning itself — the folder gets summary.json and report.html with a
    verdict naming what failed, the run exits 1 (NOT OK), and no "error:" line is printed
    (those are for bad input)."""
    from geoauv.analysis.decoupling import DecouplingComponent
    from geoauv.errors import InfeasibleError
    from geoauv.report import figures
    from geoauv.report import run as report_run

    def boom(*args, **kwargs):
        raise InfeasibleError("could not sample the component 'quadric cone of dimension 2'")

    if failing == "figure":
        monkeypatch.setattr(figures, "pose_figure", boom)
        stage = "the figure pose.png"
    elif failing == "decoupling":
        monkeypatch.setattr(DecouplingComponent, "to_json", boom)
        stage = "the report page"
    else:
        monkeypatch.setattr(report_run, "execute", boom)
        stage = "planning and flight"
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    figs = ["--figures", "all"] if failing == "figure" else []
    code, out, err = run_cli(["run", mission, "--out", "res", *figs], capsys)
    assert code == 1, err
    assert "error" not in err and "Traceback" not in err, err
    s = _summary(tmp_path / "res")
    assert s["ok"] is False and s["verdict"]["status"] == "incomplete"
    assert s["verdict"]["cause"].startswith(f"the run is incomplete: {stage} failed "
                                            "(InfeasibleError: could not sample"), s["verdict"]
    assert s["failures"] == [{"stage": stage, "error": "InfeasibleError: could not sample "
                              "the component 'quadric cone of dimension 2'"}]
    assert f"NOT OK: the run is incomplete: {stage} failed" in out
    assert (tmp_path / "res" / "report.html").is_file() and is_geoauv_output(tmp_path / "res")
    if failing == "planning":
        assert s["flight_ok"] is None and s["mission"] == "heave"
        assert set(s["files"]) == {"summary.json", "report.html"}
    else:
        # the flight itself was fine, and everything else it computed is there
        assert s["flight_ok"] is True and s["verdict"]["cause"].endswith(
            s["flight_verdict"]["cause"])
        assert s["final_position_error"] is not None
        kept = (set(RUN_FILES) - {"pose.png"}) if failing == "figure" else set(run_files())
        assert set(s["files"]) == kept
        assert all((tmp_path / "res" / f).is_file() for f in kept)


def test_dollar_signs_in_names_are_drawn_as_text(tmp_path, capsys, monkeypatch):
    """An invalid mathtext formula in a vehicle's or a thruster's name ("$x^$") used to
    crash the figures stage after the whole run (exit 3); it is drawn as it is written."""
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "rov.toml").write_text('[vehicle]\nname = "ROV $x^$ \\u001b[31m"\nbase = "odin"\n')
    (folder / "m.toml").write_text(GOOD_MISSION.format(vehicle="rov.toml", extra=""))
    code, out, err = run_cli(["run", str(folder / "m.toml"), "--out", "res", "--figures",
                              "all"], capsys)
    assert code in (0, 1) and "error" not in err, err
    s = _summary(tmp_path / "res")
    assert "failures" not in s, s.get("failures")
    assert (tmp_path / "res" / "layout.png").read_bytes().startswith(b"\x89PNG")
    assert "\x1b" not in out + err


def test_a_study_without_spread_says_so(tmp_path, capsys, monkeypatch):
    """issue 23 item 4: added mass alone leaves the attitude error without spread (the
    same to 1e-15°): the histogram is one bin marked no_spread, not exit 3."""
    monkeypatch.chdir(tmp_path)
    mission = str(mission_in(tmp_path / "in"))
    code, out, err = run_cli(["montecarlo", mission, "--samples", "8", "--perturb",
                              "added_mass=normal(0,0.1)", "--out", "mc", "--json"], capsys)
    assert code in (0, 1), err
    hist = json.loads(out)["histograms"]["attitude_error"]
    assert hist["no_spread"] is True and hist["counts"] == [8]
    assert (tmp_path / "mc" / "report.html").is_file()


# ---------------------------------------------------------------------------- long work
def test_long_work_is_announced_with_its_size_and_progress(tmp_path, capsys, monkeypatch):
    """issue 23 item 3: work estimated at more than a few seconds is said before it starts
    (its size and time), and a long simulation says how far it has got.  The rates are
    made 1e5 times slower here so that a short run counts as long."""
    from geoauv.cli import simulate as cli_simulate
    from geoauv.mission import flight

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli_simulate, "STEPS_PER_SECOND", 4.0)
    code = main(["simulate", "odin", "--duration", "2", "--dt", "0.01"])
    err = capsys.readouterr().err
    assert code == 0, err
    lines = err.splitlines()
    assert lines[0] == ("geoauv: simulating 2 s in 200 steps of 0.01 s: about 50 s on this "
                        "machine"), lines
    shares = [x for x in lines if x.startswith("geoauv: simulating odin: ")]
    assert shares[-1].startswith("geoauv: simulating odin: 100 %"), lines
    monkeypatch.setattr(flight, "FLIGHT_STEPS_PER_SECOND", 1.0)
    mission = str(mission_in(tmp_path / "in"))
    code = main(["plan", mission])
    err = capsys.readouterr().err
    assert code in (0, 1), err
    said = [x for x in err.splitlines() if "the refinement flies at most" in x]
    assert len(said) == 1 and "each flight:" in said[0] and "steps (about" in said[0], err
    assert "geoauv: refining the chain against the flown execution" in err.splitlines()


def test_memory_is_bounded_before_the_work(tmp_path, capsys, monkeypatch):
    """The same up-front estimate bounds memory: a flight, a simulation or a chain beyond
    it is refused with its size, before anything is simulated."""
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(["simulate", "odin", "--duration", "1e6", "--record-dt", "1"],
                           capsys)
    assert_refused(code, err, "simulate")
    assert "2 GiB of memory" in err and "GiB)" in err
    mission = mission_in(tmp_path / "in", extra="[[segments]]\nfield = [0, 0, 1, 0, 0, 0]\n"
                                                "displacement = 0.5\nduration = 1e6\n")
    text = mission.read_text().replace("[planner]\ntime_budget = 1.0\n", "")
    mission.write_text(text.replace("[simulation]\ndt = 0.1\n",
                                    "[simulation]\ndt = 0.1\n[controls]\nsample_dt = 1.0\n"))
    code, _, err = run_cli(["run", str(mission), "--out", "res"], capsys)
    assert_refused(code, err, "flight")
    assert "simulation.dt" in err and "a flight of 1e+06 s" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
