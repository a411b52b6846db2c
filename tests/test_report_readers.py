"""What a reader of the CLI and the reports sees (issue 12): negative vector values, the
verdict and its cause, units, noise-free numbers and figures, the vehicle section, the 3D
view's vehicle, and the smaller points (start pose, thruster names, the 6 × 6 connection
table, sample_dt, the infeasible reason once, the preset's citation)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from geoauv.cli import main  # noqa: E402
from geoauv.cli.run import text_summary  # noqa: E402
from geoauv.report import demo, figures  # noqa: E402
from geoauv.report.html import displacement_text, fmt, named_thrusters  # noqa: E402
from geoauv.report.run import run_mission  # noqa: E402
from geoauv.report.vehicle import cited_works, short_provenance  # noqa: E402
from geoauv.vehicle import load_vehicle  # noqa: E402
from geoauv.vehicle.describe import vehicle_hull  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "src" / "geoauv" / "report" / "missions"

NAMED_ROV = """
[vehicle]
name = "named-rov"
base = "odin"
""" + "".join(f'[[thrusters]]\nname = "T{k}"\nremove = true\n\n' for k in range(1, 9)) + """
[[thrusters]]
name = "HP"
position = [0.0, -0.3, 0.0]
direction = [1.0, 0.0, 0.0]
min = -20.0
max = 20.0

[[thrusters]]
name = "HS"
position = [0.0, 0.3, 0.0]
direction = [1.0, 0.0, 0.0]
min = -20.0
max = 20.0

[[thrusters]]
name = "VF"
position = [0.3, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
min = -20.0
max = 20.0

[[thrusters]]
name = "VA"
position = [-0.3, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
min = -20.0
max = 20.0
"""


def cli(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.fixture(scope="module")
def pitch_heave(tmp_path_factory):
    """The seed's pitch–heave mission (coarse integrator step): NOT OK, 0.36 m short."""
    base = tmp_path_factory.mktemp("ph")
    # without its [expect] table: judged against the tolerance, as an ordinary mission
    src = (MISSIONS / "odin-pitch-heave.toml").read_text().split("\n[expect]")[0]
    path = base / "odin-pitch-heave.toml"
    path.write_text(src + "\n[simulation]\ndt = 0.05\n")
    out = base / "out"
    return path, out, run_mission(path, out, figures="all")


# ---------------------------------------------------------------- 1. negative numbers
@pytest.mark.parametrize("args", [
    ["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal", "-1,0,2,0,0,0", "--json"],
    ["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal=-1,0,2,0,0,0", "--json"],
    ["plan", "--vehicle", "odin", "--axes", "3,4,5", "--start", "-0.5,0,1,0,0,0",
     "--goal", "-1.5,0,-2e-1,0,0,-90", "--json"],
    ["simulate", "odin", "--duration", "0.2", "--wrench", "-1,0,-2.5,0,0,0", "--json"],
    ["simulate", "odin", "--duration", "0.2", "--start", "-1,-2,3,0,-5,0", "--json"],
    ["simulate", "bluerov2-heavy", "--duration", "0.2", "--thrust", "-1,1,-1,1,0,0,0,0",
     "--json"],
    ["analyze", "odin", "--axes", "3,4,5", "--check", "-0,0,-1,0,0,0", "--json"],
])
def test_vector_options_take_a_leading_minus(args, capsys):
    code, out, err = cli(args, capsys)
    assert code == 0, err
    doc = json.loads(out)
    if args[0] == "simulate" and "--start" in args:
        assert doc["start_pose"] == [-1.0, -2.0, 3.0, 0.0, -5.0, 0.0]
    if args[0] == "analyze":
        assert doc["check"]["twist"] == [-0.0, 0.0, -1.0, 0.0, 0.0, 0.0]


def test_an_unknown_dash_option_is_still_an_error(capsys):
    code, _, err = cli(["plan", "--vehicle", "odin", "--goal", "-x"], capsys)
    assert code == 2 and "--goal" in err


# ---------------------------------------------------------------- 2. the cause, first
def test_not_ok_names_its_cause_in_report_index_and_cli(pitch_heave):
    _, out, summary = pitch_heave
    verdict = summary["verdict"]
    assert verdict["ok"] is False and summary["ok"] is False
    cause = verdict["cause"]
    assert re.search(r"final position 0\.3\d+ m from the goal \(tolerance 0\.1 m\)", cause)
    assert "surge 0.65 N" in cause                          # the seed's Eq. 5.46 surge
    html = (out / "report.html").read_text()
    first = re.search(r'<p class="verdict fail">(.*?)</p>', html).group(1)
    assert first.startswith("NOT OK: final position") and "surge 0.65 N" in first
    assert html.index('class="verdict fail"') < html.index("<table")   # the first line
    assert demo._status(summary).startswith("NOT OK: " + cause)
    assert text_summary(summary)[0] == f"{summary['mission']}: NOT OK: {cause}"


def test_final_pose_is_beside_the_goal(pitch_heave):
    _, out, s = pitch_heave
    assert len(s["final_pose"]) == 6 and len(s["goal"]) == 6
    err = s["final_error_per_axis"]
    assert set(err) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert np.hypot(np.hypot(err["x"], err["y"]), err["z"]) == pytest.approx(
        s["final_position_error"], rel=1e-9)
    assert s["tolerance"]["position"] == 0.1
    html = (out / "report.html").read_text()
    assert "Final pose beside the start and the goal" in html and "final (simulated)" in html


def test_infeasible_report_gives_its_reason_once(tmp_path):
    m = tmp_path / "m.toml"
    m.write_text('[mission]\nname = "nope"\nvehicle = "bluerov2-heavy"\n[inputs]\n'
                 'failed = [5, 6, 7, 8]\n[goal]\nposition = [1.0, 0.0, 0.0]\n')
    s = run_mission(m, tmp_path / "out")
    assert not s["feasible"] and s["verdict"]["cause"].startswith("infeasible")
    html = (tmp_path / "out" / "report.html").read_text()
    reason = s["reason"][:60]
    assert html.count(reason) == 1, reason


# ---------------------------------------------------------------- 3. noise, spans, yaw
def test_printed_noise_rounds_to_zero():
    assert fmt(2.503e-16) == "0" and fmt(7.79e-15, "°") == "0°" and fmt(-3e-13, "m") == "0 m"
    assert fmt(1.2345e-7) == "1.235e-07"                     # small but real stays


def test_still_axes_get_a_minimum_span(monkeypatch):
    grabbed = []
    monkeypatch.setattr(figures, "_png", lambda fig: grabbed.append(fig) or b"\x89PNG")
    t = np.linspace(0.0, 10.0, 101)
    pose = np.zeros((101, 6))
    pose[:, 1] = 1e-16 * np.sin(t)                  # y: round-off only
    pose[:, 2] = 1.5                                # z: still at 1.5 m
    pose[:, 4] = np.linspace(0.0, 30.0, 101)        # pitch moves
    pose[:, 5] = ((np.linspace(0, 400, 101) + 180) % 360) - 180   # yaw through ±180°
    figures.pose_figure(t, pose, t, pose, segments=[0.0, 5.0, 10.0], goal=[0, 0, 1.5, 0, 30, 40])
    axes = grabbed[0].axes
    by_label = {ax.get_ylabel(): ax for ax in axes}
    lo, hi = by_label["y east (m)"].get_ylim()
    assert hi - lo == pytest.approx(figures.MIN_SPAN_POSITION) and lo < 0 < hi
    lo, hi = by_label["z down (m)"].get_ylim()
    assert hi - lo == pytest.approx(0.01) and lo < 1.5 < hi
    lo, hi = by_label["φ roll (°)"].get_ylim()
    assert hi - lo == pytest.approx(figures.MIN_SPAN_ANGLE)
    yaw = by_label["ψ yaw (°)"].lines[1].get_ydata()
    assert np.max(np.abs(np.diff(yaw))) < 10 and yaw[-1] == pytest.approx(400.0)
    # the motion boundaries on every panel
    for ax in axes:
        xs = sorted({float(line.get_xdata()[0]) for line in ax.lines
                     if line.get_linestyle() == ":" and len(line.get_xdata()) == 2})
        assert xs == [0.0, 5.0, 10.0]


def test_unwrap_degrees():
    assert np.allclose(figures.unwrap_degrees([170, 179, -179, -170]), [170, 179, 181, 190])


# ---------------------------------------------------------------- 4. figure content
def test_thruster_figure_marks_failed_and_idle_and_shows_use_of_limit(monkeypatch):
    grabbed = []
    monkeypatch.setattr(figures, "_png", lambda fig: grabbed.append(fig) or b"\x89PNG")
    t = np.arange(0.0, 5.0, 0.5)
    u = np.zeros((t.size, 4))
    u[:, 0] = 10.0                  # half of +20 N
    u[:, 1] = -15.0                 # 3/4 of -20 N
    figures.thruster_figure(t, u, (-20.0 * np.ones(4), 20.0 * np.ones(4)),
                            ["HP", "HS", "VF", "VA"], failed=[2], segments=[0.0, 5.0],
                            t_end=6.0)
    fig = grabbed[0]
    use = fig.axes[0]
    texts = [x.get_text() for x in fig.legends[0].get_texts()]
    assert "HP (peak 10 N, 50 %)" in texts and "HS (peak 15 N, 75 %)" in texts
    assert "VF failed" in texts and any(x.startswith("idle (0 N): VA") for x in texts)
    assert len(fig.axes) == 2                   # use of limit, thrust (N): all thrusters
    assert len([ln for ln in fig.axes[1].lines if ln.get_linestyle() == "-"]) == 2
    hp = use.lines[0]
    assert hp.get_xdata()[-1] == 6.0 and hp.get_ydata()[-1] == pytest.approx(50.0)


def test_traces_do_not_drop_to_a_zero_length_last_step(monkeypatch):
    grabbed = []
    monkeypatch.setattr(figures, "_png", lambda fig: grabbed.append(fig) or b"\x89PNG")
    t = np.array([0.0, 1.0, 2.0])
    u = np.array([[5.0], [4.0], [0.0]])            # the rest row starts at the end
    figures.thruster_figure(t, u, (-10.0, 10.0), ["T1"], t_end=2.0)
    line = grabbed[0].axes[1].lines[0]
    assert list(line.get_xdata()) == [0.0, 1.0, 2.0]
    assert list(line.get_ydata()) == [5.0, 4.0, 4.0]


def test_wrench_figure_draws_the_unattainable_part(monkeypatch):
    grabbed = []
    monkeypatch.setattr(figures, "_png", lambda fig: grabbed.append(fig) or b"\x89PNG")
    t = np.linspace(0, 1, 11)
    w = np.zeros((11, 6))
    un = np.zeros((11, 6))
    un[:, 0] = -0.65
    figures.wrench_figure(t, w, w, unattainable=un)
    labels = [x.get_text() for x in grabbed[0].legends[0].get_texts()]
    assert "not producible by the inputs" in labels
    surge = grabbed[0].axes[0]
    assert any(np.allclose(line.get_ydata(), -0.65) for line in surge.lines)


def test_path3d_has_goal_and_sea_surface(monkeypatch):
    grabbed = []
    monkeypatch.setattr(figures, "_png", lambda fig: grabbed.append(fig) or b"\x89PNG")
    p = np.column_stack([np.linspace(0, 1, 20), np.zeros(20), np.linspace(1.5, 3, 20)])
    figures.path3d_figure(p, p, goal=[1.0, 0.0, 3.0])
    ax = grabbed[0].axes[0]
    labels = [x.get_text() for x in grabbed[0].legends[0].get_texts()]
    assert "goal" in labels
    assert any("sea surface" in x.get_text() for x in ax.texts)
    z0, z1 = ax.get_zlim()
    assert z1 <= 0.0 < z0                        # z down, the surface inside the view


def test_report_has_every_figure_and_the_thruster_layout(pitch_heave):
    _, out, s = pitch_heave
    for name in ("wrench.png", "pose.png", "thrusters.png", "path3d.png", "layout.png"):
        assert (out / name).read_bytes().startswith(b"\x89PNG"), name
        assert name in s["files"]


# ---------------------------------------------------------------- 5. units
def test_units_in_cli_and_summary(pitch_heave, capsys):
    code, out, _ = cli(["plan", str(MISSIONS / "odin-pitch-heave.toml")], capsys)
    assert code == 0
    assert "30° in 5 s" in out and "2.5 m in 8 s" in out and "surge 0.65 N" in out
    assert not re.search(r"displacement 0\.52", out)
    code, out, _ = cli(["analyze", "odin", "--axes", "3,4,5", "--check", "0,0,1,0,1,0"], capsys)
    assert "N or N·m" in out
    _, folder, s = pitch_heave
    disk = json.loads((folder / "summary.json").read_text())
    assert "energy" not in disk and disk["thrust_squared_integral"]["unit"] == "N^2 s"
    html = (folder / "report.html").read_text()
    assert "(m or rad)" not in html and "N²·s" in html


def test_displacement_text():
    assert displacement_text([0, 0, 0, 0, 1, 0], np.radians(30)) == "30°"
    assert displacement_text([0, 0, 1, 0, 0, 0], 2.5) == "2.5 m"
    assert displacement_text([1, 0, 0, 0, 0, 1], 1.0) == "1 m and 57.3°"


# ---------------------------------------------------------------- 6. vehicle section
def test_vehicle_section_is_one_table_with_footnoted_sources(pitch_heave):
    _, out, _ = pitch_heave
    html = (out / "report.html").read_text()
    v = load_vehicle("odin")
    works = cited_works(v.provenance)
    notes = re.findall(r"<li>(.*?)</li>", html.split('<ol class="notes">')[1].split("</ol>")[0])
    assert len(notes) == len(set(notes)) == len(
        {short_provenance(p, works) for p in v.provenance.values()})
    pos_text = short_provenance(v.provenance["thrusters.T1.position"], works)
    import html as h
    visible = re.sub(r'title="[^"]*"', "", html)
    assert visible.count(h.escape(pos_text, quote=True)) == 1     # once, not once a thruster
    assert "Parameters (SI" in html and ">123.8<" in html


# ---------------------------------------------------------------- 7. the 3D vehicle
def test_viewer_draws_the_vehicle_at_its_size_with_thrust(pitch_heave):
    _, out, _ = pitch_heave
    html = (out / "report.html").read_text()
    data = json.loads(re.search(r'id="geoauv-data">(.*?)</script>', html, re.S).group(1))
    kind, dims = vehicle_hull(load_vehicle("odin"))
    assert kind == "sphere" and data["vehicle"]["shape"] == "sphere"
    assert data["vehicle"]["size"][0] == pytest.approx(2 * dims[0]) == pytest.approx(0.619, 1e-3)
    th = data["thrust"]
    assert len(th["names"]) == 8 and len(th["forces"]) == len(th["t"])
    assert max(abs(f) for row in th["forces"] for f in row) > 1.0
    assert data["goal"]["position"] == pytest.approx([1.25, 0.0, 3.665063509], abs=1e-6)


def test_bluerov2_is_a_box_from_its_mass_and_inertia():
    kind, dims = vehicle_hull(load_vehicle("bluerov2-heavy"))
    assert kind == "box"
    assert dims == pytest.approx((0.389, 0.422, 0.231), abs=2e-3)


# ---------------------------------------------------------------- 8. smaller things
def test_simulate_starts_level_and_prints_the_start(capsys):
    code, out, _ = cli(["simulate", "odin", "--duration", "1"], capsys)
    assert code == 0
    assert "start pose:  x 0 m, y 0 m, z 0 m; attitude roll 0°, pitch 0°, yaw 0°" in out
    code, out, _ = cli(["simulate", "odin", "--duration", "1", "--json"], capsys)
    assert json.loads(out)["start_pose"] == [0.0] * 6


def test_analyze_uses_thruster_names(tmp_path, capsys):
    f = tmp_path / "named.toml"
    f.write_text(NAMED_ROV)
    code, out, _ = cli(["analyze", str(f), "--thrusters", "1,3,4"], capsys)
    assert code == 0
    assert "input fields: HP (thruster 1), VF (thruster 3), VA (thruster 4)" in out
    products = [line for line in out.splitlines() if "bad symmetric product" in line]
    assert products and all(re.search(r"\bT\d\b", line) is None for line in products)
    assert named_thrusters("<T1 : T3>", ["HP", "HS", "VF"]) == "<HP : VF>"


def test_connection_prints_a_6x6_table(capsys):
    code, out, _ = cli(["connection", "odin"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[1].split("|")[0].strip() == "i \\ j"
    rows = [line for line in lines if re.match(r"X\d\s+\|", line)]
    assert len(rows) == 6 and all(len(r.split("|")) == 7 for r in rows)
    assert rows[3].split("|")[2].strip() == "+1 X3"          # (4, 2) = X3, seed Table 4


def test_plan_mission_honours_its_sample_dt(tmp_path, capsys):
    m = tmp_path / "m.toml"
    m.write_text('[mission]\nname = "dt"\nvehicle = "odin"\n[inputs]\naxes = [3, 4, 5]\n'
                 '[goal]\nposition = [0.0, 0.0, 1.0]\n[[segments]]\nfield = [0, 0, 1, 0, 0, 0]\n'
                 'displacement = 1.0\nduration = 2.0\n[controls]\nsample_dt = 0.25\n')
    code, out, _ = cli(["plan", str(m), "--json"], capsys)
    assert code == 0
    t = json.loads(out)["controls"]["t"]
    assert np.allclose(np.diff(t), 0.25)


def test_odin_preset_cites_the_seed_by_title():
    text = (ROOT / "src" / "geoauv" / "vehicle" / "presets" / "odin.toml").read_text()
    header = text.split("[vehicle]")[0]
    assert "/work/" not in header and "Geometric Control Theory and its" in header


def test_a_mission_folder_stays_small(pitch_heave):
    _, out, _ = pitch_heave
    total = sum(p.stat().st_size for p in out.iterdir())
    assert total < 1_500_000, total
