"""What a newcomer trips on (issue 21 items 5–10): units people type and read, a surfacing
`simulate`, the flags where users put them, figures whose labels do not overlap, and
short reports (verdict, pose table and figures first; sources cited once)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from geoauv.cli import main
from geoauv.cli.montecarlo import _EPILOG
from geoauv.report import figures
from geoauv.report.html import Section, render_report
from geoauv.vehicle import load_vehicle
from geoauv.vehicle.describe import vehicle_hull

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "examples" / "missions"


def cli(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------- units, surfacing
def test_simulate_twist_is_typed_in_degrees_per_second(capsys):
    code, out, _ = cli(["simulate", "odin", "--duration", "0.01", "--dt", "0.001",
                        "--record-dt", "0.01", "--twist", "0,0,0,0,0,10", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0
    # a yaw rate of 10 °/s, barely slowed by the drag in 0.01 s
    assert doc["final_angular_velocity_deg_s"][2] == pytest.approx(10.0, rel=0.05)
    assert doc["final_twist"][5] == pytest.approx(np.radians(10.0), rel=0.05)
    assert doc["units"]["final_twist"] == "m/s ×3, rad/s ×3"
    assert doc["units"]["max_angular_speed_deg_s"] == "deg/s"


def test_simulate_warns_when_the_vehicle_breaks_the_surface(capsys, tmp_path):
    code, out, err = cli(["simulate", "odin", "--duration", "10", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["surfaced"] is True
    assert doc["min_depth"] == pytest.approx(-0.312, abs=2e-3)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("geoauv: warning: the vehicle breaks the "
                                                   "surface: its origin rises 0.312 m")
    code, out, err = cli(["simulate", "odin", "--duration", "10", "--start", "0,0,5,0,0,0",
                          "--json"], capsys)
    assert json.loads(out)["surfaced"] is False and err == ""
    csv = tmp_path / "t.csv"
    assert cli(["simulate", "odin", "--duration", "1", "--out", str(csv)], capsys)[0] == 0
    header = csv.read_text().splitlines()[0].split(",")
    assert "omega1_deg_s" in header and "omega1" not in header


def test_plan_shows_metres_and_degrees_apart_and_no_round_off(capsys):
    code, out, _ = cli(["plan", "--vehicle", "odin", "--axes", "3,4,5", "--start",
                        "0,0,2,0,0,0", "--goal", "-1,0,1,0,0,0"], capsys)
    assert code == 0
    assert "SE(3) log norm" not in out and "m and rad" not in out
    assert re.search(r"the chain ends \S+ m and \S+° from the goal", out)
    fields = re.findall(r"field \(([^)]*)\)", out)
    assert fields and all("e-" not in f for f in fields), fields
    code, out, _ = cli(["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal",
                        "-1,0,1,0,0,0", "--json"], capsys)
    doc = json.loads(out)
    assert {"final_position_error", "final_attitude_error_deg"} <= set(doc)
    assert {"translation_m", "rotation_deg"} <= set(doc["segments"][0])


def test_planner_angular_speed_in_degrees(tmp_path):
    from geoauv.errors import MissionError
    from geoauv.mission import load_mission

    text = (MISSIONS / "odin-plan-yaw.toml").read_text()
    deg = tmp_path / "deg.toml"
    deg.write_text(text.replace("max_angular_speed = 0.2", "max_angular_speed_deg_s = 10"))
    assert load_mission(deg).planner.max_angular_speed == pytest.approx(np.radians(10))
    both = tmp_path / "both.toml"
    both.write_text(text.replace("max_angular_speed = 0.2",
                                 "max_angular_speed = 0.2\nmax_angular_speed_deg_s = 10"))
    with pytest.raises(MissionError, match="max_angular_speed_deg_s"):
        load_mission(both)


# ---------------------------------------------------------------- flags where users put them
def test_quiet_and_verbose_after_the_command(capsys):
    args = ["analyze", "odin", "--axes", "3,4,5"]
    assert cli([*args, "-q"], capsys)[0] == 0
    assert cli(["-q", *args], capsys)[0] == 0
    from geoauv.cli import build_parser

    ns = build_parser().parse_args(["run", "m.toml", "--out", "o", "-q", "-v"])
    assert ns.quiet is True and ns.verbose == 1
    ns = build_parser().parse_args(["-v", "run", "m.toml", "--out", "o"])
    assert ns.verbose == 1 and ns.quiet is False        # not reset by the command's parser


def test_verbose_progress_lines_carry_times(capsys):
    import argparse

    from geoauv.cli.common import progress_printer

    progress_printer(argparse.Namespace(quiet=False, verbose=1))("planning")
    err = capsys.readouterr().err
    assert re.match(r"geoauv: \[\s*[\d.]+ s, CPU\s+[\d.]+ s\] planning", err)
    progress_printer(argparse.Namespace(quiet=False, verbose=0))("planning")
    assert capsys.readouterr().err == "geoauv: planning\n"


def test_method_in_any_letter_case(capsys):
    code, out, _ = cli(["simulate", "odin", "--duration", "1", "--method", "rk45"], capsys)
    assert code == 0 and "method RK45" in out
    code, _, err = cli(["simulate", "odin", "--method", "rk46"], capsys)
    assert code == 2 and "did you mean 'RK45'" in err
    from geoauv.mission import mission_from_dict

    m = mission_from_dict({"mission": {"name": "m", "vehicle": "odin"},
                           "goal": {"position": [0, 0, 1]},
                           "simulation": {"method": "rk45"}}, where="m")
    assert m.simulation.method == "RK45"


def test_an_empty_folder_is_a_fine_output(tmp_path):
    from geoauv.io import OutputError, build_then_replace, check_output_dir

    out = tmp_path / "out"
    out.mkdir()                                  # `mkdir out && geoauv run m.toml --out out`
    assert check_output_dir(out) == out.absolute()
    build_then_replace(out, lambda tmp: (tmp / "a.txt").write_text("x"))
    assert (out / "a.txt").read_text() == "x"
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(OutputError):
        check_output_dir(mine)


def test_montecarlo_help_examples_are_valid_shell():
    lines = _EPILOG.split("\n", 1)[1].replace("\\\n", " ").splitlines()
    commands = [line.strip() for line in lines if line.strip()]
    assert len(commands) >= 3
    for command in commands:
        proc = subprocess.run(["bash", "-n", "-c", command], capture_output=True, text=True)
        assert proc.returncode == 0, (command, proc.stderr)


# ---------------------------------------------------------------- figures without overlaps
def _overlaps(fig, texts):
    renderer = fig.canvas.get_renderer()
    boxes = [t.get_window_extent(renderer) for t in texts if t.get_text().strip()]
    return [(i, j) for i in range(len(boxes)) for j in range(i + 1, len(boxes))
            if boxes[i].overlaps(boxes[j])]


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_layout_labels_never_overlap(name):
    v = load_vehicle(name)
    n = v.n_thrusters
    for failed in [[], *[[k] for k in range(n)], list(range(n // 2))]:
        fig = figures._layout_figure([t.position for t in v.thrusters],
                                     [t.direction for t in v.thrusters],
                                     [t.name for t in v.thrusters], failed=failed,
                                     hull=vehicle_hull(v))
        fig.canvas.draw()
        for ax in fig.axes:
            labels = [t for t in ax.texts if re.match(r"T\d", t.get_text())]
            assert sum(t.get_text().count("T") for t in labels) == n
            assert not _overlaps(fig, labels), (name, failed)


def test_path3d_legend_covers_no_axis_label():
    p = np.column_stack([np.linspace(0, 1, 30), np.zeros(30), np.linspace(1.5, 3, 30)])
    figures.path3d_figure(p, p, goal=[1.0, 0.0, 3.0])
    fig = figures._POOL["path3d"][0]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    ax = fig.axes[0]
    for label in (ax.xaxis.label, ax.yaxis.label, ax.zaxis.label):
        assert not legend.overlaps(label.get_window_extent(renderer)), label.get_text()
    assert legend.y0 >= ax.get_tightbbox(renderer).y1 - 40      # above the axes box


def test_montecarlo_scatter_has_units_and_a_title_inside_the_figure():
    rng = np.random.default_rng(3)
    gain = rng.normal(0, 0.05, 200)
    table = {"position_error": np.abs(0.05 + gain), "attitude_error": np.full(200, 7e-15),
             "thruster_gain_3": gain}
    stats = {"position_error": {"p95": 0.1}, "attitude_error": {"p95": 7e-15},
             "sensitivity": {"most_influential": "thruster_gain_3",
                             "rho": {"thruster_gain_3": 0.97}}}
    fig = figures._montecarlo_fig(table, stats)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    whole = fig.bbox
    for ax in fig.axes:
        bb = ax.title.get_window_extent(renderer)
        assert whole.x0 <= bb.x0 and bb.x1 <= whole.x1 and bb.y1 <= whole.y1, ax.get_title()
    assert fig.axes[2].get_xlabel() == "thruster_gain_3 (relative, 0.1 = +10 %)"
    texts = " ".join(t.get_text().replace("\n", " ") for t in fig.axes[1].texts)
    assert "no spread (all 200 within 1e-06° of 0°)" in texts
    assert not fig.axes[1].get_xticks().size                   # no axis at 1e-15


# ---------------------------------------------------------------- short pages
def test_collapsed_section_is_details():
    page = render_report([Section("Results", ["r"]),
                          Section("Vehicle", ["v"], collapsed=True, summary="odin: 8")],
                         None, title="t", lead=["first"])
    assert "<details><summary><h2>Vehicle</h2>" in page and "odin: 8" in page
    assert page.index("first") < page.index('<nav class="toc"')
