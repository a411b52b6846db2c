"""The command line: outputs, exit codes, one-line errors, atomic files."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from geoauv.cli import main


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_vehicles_lists_presets(capsys):
    code, out, _ = run(["vehicles", "--json"], capsys)
    names = {p["name"] for p in json.loads(out)}
    assert code == 0 and {"odin", "bluerov2-heavy"} <= names


def test_show_json_has_required_keys(capsys):
    code, out, _ = run(["show", "bluerov2-heavy", "--json"], capsys)
    data = json.loads(out)
    assert code == 0
    for key in ("name", "mass", "weight", "buoyancy", "cg", "cb", "metric", "linear_damping",
                "quadratic_damping", "thrusters", "thruster_matrix"):
        assert key in data
    assert len(data["metric"]) == 6 and len(data["thruster_matrix"][0]) == 8
    assert set(data["thrusters"][0]) >= {"name", "position", "direction", "min", "max"}


def test_show_text_marks_estimates(capsys):
    code, out, _ = run(["show", "odin"], capsys)
    assert code == 0 and "ESTIMATED" in out and "Eq. 5.46" in out


def test_simulate_default_prints_a_summary(capsys):
    code, out, _ = run(["simulate", "odin", "--duration", "5"], capsys)
    assert code == 0 and "final pose" in out and "start pose" in out


def test_simulate_writes_csv_and_json(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    code, out, _ = run(["simulate", "odin", "--duration", "2", "--wrench", "0,0,10,0,0,0",
                        "--out", str(csv), "--json"], capsys)
    summary = json.loads(out)
    assert code == 0 and summary["status"] == "success"
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t", "x", "y", "z"]
    assert summary["final_position"][2] > 0  # pushed down (NED)
    js = tmp_path / "run.json"
    assert run(["simulate", "odin", "--duration", "1", "--out", str(js)], capsys)[0] == 0
    assert json.loads(js.read_text())["columns"][0] == "t"


def test_simulate_thrust_and_schedule(tmp_path, capsys):
    sched = tmp_path / "s.csv"
    sched.write_text("t,f1,f2,f3,m1,m2,m3\n0,0,0,20,0,0,0\n1,0,0,0,0,0,0\n")
    code, out, _ = run(["simulate", "odin", "--duration", "2", "--schedule", str(sched),
                        "--json"], capsys)
    assert code == 0 and json.loads(out)["final_twist"][2] > 0
    code, out, _ = run(["simulate", "bluerov2-heavy", "--duration", "1", "--thrust",
                        "10,10,-10,-10,0,0,0,0", "--json"], capsys)
    assert code == 0 and json.loads(out)["final_twist"][0] > 0  # T1..T4 this way: surge


@pytest.mark.parametrize("args, fragment", [
    (["show", "no-such-vehicle"], "no-such-vehicle"),
    (["simulate", "odin", "--wrench", "1,2,3"], "--wrench"),
    (["simulate", "odin", "--wrench", "nan,0,0,0,0,0"], "finite"),
    (["simulate", "odin", "--duration", "-1"], "duration"),
    (["simulate", "odin", "--thrust", "1,2"], "--thrust"),
    (["simulate", "odin", "--out", "x.txt", "--duration", "1"], "--out"),
    (["simulate", "odin", "--method", "nope", "--duration", "1"], "method"),
    (["bogus-command"], "invalid choice"),
])
def test_bad_input_exits_2_with_one_line(args, fragment, capsys):
    code, out, err = run(args, capsys)
    assert code == 2
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err


def test_bad_vehicle_file_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[vehicle]\nname = "x"\n[rigid_body]\nmass = -1\ncb = [0,0,0]\n'
                   'buoyancy = 10\ninertia = [1,1,1]\n')
    code, _, err = run(["show", str(bad)], capsys)
    assert code == 2 and "mass" in err and err.count("\n") == 1


def test_console_script_entry_point():
    for module in ("geoauv.cli", "geoauv"):
        proc = subprocess.run([sys.executable, "-m", module, "--version"],
                              capture_output=True, text=True, check=False)
        assert proc.returncode == 0 and proc.stdout.startswith("geoauv "), module


def test_negative_values_are_joined_to_their_option():
    from geoauv.cli.common import joined_negative_values

    words = ["plan", "--goal", "-1,0,2.5e-1,0,0,-90", "--start", "0,0,0,0,0,0", "--dt", "-.5",
             "--goal", "-x", "--", "--goal", "-1"]
    assert joined_negative_values(words) == [
        "plan", "--goal=-1,0,2.5e-1,0,0,-90", "--start", "0,0,0,0,0,0", "--dt=-.5",
        "--goal", "-x", "--", "--goal", "-1"]


def test_the_cli_uses_only_public_argparse():
    """No command module reaches into private attributes (argparse's or any other's)."""
    import ast
    from pathlib import Path

    import geoauv.cli

    folder = Path(geoauv.cli.__file__).parent
    private = [f"{path.name}:{node.lineno} .{node.attr}"
               for path in sorted(folder.glob("*.py"))
               for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
               if isinstance(node, ast.Attribute) and node.attr.startswith("_")
               and not node.attr.startswith("__")]
    assert not private, private


def test_failed_write_leaves_previous_file(tmp_path):
    from geoauv.io import write_atomically

    target = tmp_path / "keep.csv"
    target.write_text("old")

    def boom(path):
        path.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomically(target, boom)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.csv"]


def test_core_never_imports_plotting():
    code = ("import sys, geoauv, geoauv.cli, geoauv.planning, geoauv.actuation, "
            "geoauv.analysis, geoauv.simulation; geoauv.cli.build_parser(); "
            "print('matplotlib' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert proc.stdout.strip() == "False"


def test_every_command_has_help_with_examples(capsys):
    for cmd in ("vehicles", "show", "simulate", "connection", "analyze", "plan", "run", "demo",
                "montecarlo"):
        code = main([cmd, "--help"])
        out = capsys.readouterr().out
        assert code == 0 and "Examples" in out, cmd


def test_packaged_demo_missions_are_the_examples():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    packaged = sorted((root / "src" / "geoauv" / "report" / "missions").glob("*.toml"))
    assert packaged
    for p in packaged:
        assert p.read_text() == (root / "examples" / "missions" / p.name).read_text(), p.name
