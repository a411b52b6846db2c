"""The report page's charts (geoauv.report.charts and charts.js): the data they carry
is the run's, thinned without losing a step, and the page draws them."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoauv.errors import InputError
from geoauv.report import charts as ch
from geoauv.report.browser import browser_unavailable_reason, check_page_in_chromium
from geoauv.report.contents import DEFAULT_FIGURES, FIGURE_SETS, RUN_FILES, run_files
from geoauv.report.html import (
    Chart,
    Section,
    charts_script,
    embed_json,
    render_report,
    write_html,
)


def _series(chart, panel, k):
    """(t, y) of the series of legend entry ``k`` on ``panel`` of a chart (as JSON)."""
    (s,) = [s for s in chart["panels"][panel]["series"] if s["k"] == k]
    return s["t"], s["y"]


def _as_json(charts: ch.ChartSet):
    return json.loads(embed_json(charts.to_json()))


def test_pose_chart_thins_unwraps_and_puts_the_goal_on_the_branch_drawn():
    n = 5001
    t = np.linspace(0.0, 50.0, n)
    pose = np.zeros((n, 6))
    pose[:, 0] = np.sin(t)
    pose[:, 5] = np.linspace(170.0, 190.0, n)          # yaw through +180°
    pose[:, 5] = (pose[:, 5] + 180.0) % 360.0 - 180.0   # as Euler angles give it
    pose[:, 1] = 1e-12                                  # round-off: drawn as 0
    charts = ch.ChartSet()
    assert ch.pose_chart(charts, t, pose, t, pose, segments=[0.0, 20.0, 50.0],
                         goal=[0, 0, 0, 0, 0, -170.0]) == 0
    doc = _as_json(charts)
    (chart,) = doc["charts"]
    assert [p["label"] for p in chart["panels"]] == list(ch.POSE_LABELS)
    assert chart["segments"] == [0.0, 20.0, 50.0] and chart["t_end"] == 50.0
    tk, yaw = _series(chart, 5, 1)
    ts = doc["times"][tk]
    assert len(ts) <= ch.MAX_POINTS + 1 and ts[0] == 0.0 and ts[-1] == 50.0
    assert max(yaw) == pytest.approx(190.0) and min(np.diff(yaw)) > 0   # no jump
    (goal,) = chart["panels"][5]["points"]
    assert goal["y"] == pytest.approx(190.0) and goal["t"] == 50.0      # −170° = 190°
    assert set(_series(chart, 1, 0)[1]) == {0.0}
    x = _series(chart, 0, 1)[1]
    assert np.allclose(x, np.sin(ts), atol=1e-6)


def test_wrench_chart_keeps_every_step_of_the_produced_wrench():
    t = np.linspace(0.0, 10.0, 4001)
    planned = np.column_stack([np.sin(t)] + [np.zeros_like(t)] * 5)
    steps = np.arange(0.0, 10.0, 0.5)                  # 20 steps, each held 0.5 s
    produced = np.repeat(np.arange(20.0)[:, None], 6, axis=1)
    produced = np.repeat(produced, 10, axis=0)         # rows repeated: 200 rows, 20 values
    t_prod = np.linspace(0.0, 10.0, 200, endpoint=False)
    unatt = np.zeros_like(planned)
    unatt[:, 0] = 0.5
    charts = ch.ChartSet()
    ch.wrench_chart(charts, t, planned, produced, t_applied=t_prod, unattainable=unatt)
    doc = _as_json(charts)
    (chart,) = doc["charts"]
    names = [e["name"] for e in chart["legend"]]
    assert names == ["planned", "produced by the thrusters", "not producible by the inputs"]
    assert chart["legend"][1]["step"] is True
    tk, y = _series(chart, 0, 1)
    assert doc["times"][tk][:20] == pytest.approx(list(steps))   # one point per change
    assert y[:20] == list(np.arange(20.0))
    assert set(_series(chart, 0, 2)[1]) == {0.5}
    with pytest.raises(InputError, match="planned_wrench"):
        ch.wrench_chart(charts, t, planned[:, :5])


def test_thruster_chart_lists_failed_and_idle_and_draws_the_limits():
    t = np.linspace(0.0, 4.0, 5)
    forces = np.zeros((5, 4))
    forces[:, 0] = [0, 10, 20, -30, 0]
    forces[:, 1] = [0, 1, 2, 3, 3]
    cmd = forces / 40.0
    cmd[:, 1] = np.nan                                    # a thruster without a map
    charts = ch.ChartSet()
    ch.thruster_chart(charts, t, forces, (np.full(4, -40.0), np.full(4, 40.0)),
                      ["T1", "T2", "T3", "T4"], cmd, command_unit="V",
                      command_ranges=[(-1.0, 1.0)] * 4, failed=[3], t_end=5.0)
    doc = _as_json(charts)
    (chart,) = doc["charts"]
    assert [e["name"] for e in chart["legend"]] == ["T1 (peak 30 N, 75 %)",
                                                    "T2 (peak 3 N, 8 %)"]
    assert chart["notes"] == ["T4 failed", "idle (0 N): T3"]
    use, thrust, command = chart["panels"]
    assert use["range"] == [-115.0, 115.0]
    assert _series(chart, 0, 0)[1] == [0.0, 25.0, 50.0, -75.0, 0.0]
    assert [r["y"] for r in thrust["rules"]] == [-40.0, 40.0]
    assert command["label"] == "command (V)" and len(command["series"]) == 1
    assert chart["t_end"] == 5.0
    with pytest.raises(InputError, match="names"):
        ch.thruster_chart(charts, t, forces, (-40.0, 40.0), ["T1"])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(-3, 3), min_size=1, max_size=3000))
def test_a_thinned_step_series_changes_where_the_full_one_does(values):
    """Up to MAX_POINTS changes, the thinned series holds the same value as the full one
    at every time."""
    v = np.asarray(values, dtype=float)[:, None]
    t = np.arange(v.shape[0], dtype=float)
    idx = ch._steps(t, v, ch.MAX_POINTS)
    changes = 1 + int(np.count_nonzero(np.diff(v[:, 0])))
    assert idx[0] == 0 and idx[-1] == t.size - 1
    if changes + 1 <= ch.MAX_POINTS:
        held = v[idx[np.searchsorted(t[idx], t, side="right") - 1], 0]
        assert np.array_equal(held, v[:, 0])


def test_gaps_are_written_as_null():
    charts = ch.ChartSet()
    t = np.arange(3.0)
    ch.wrench_chart(charts, t, np.array([[np.nan] * 6, [1.0] * 6, [np.inf] * 6]))
    assert _series(_as_json(charts)["charts"][0], 0, 0)[1] == [None, 1.0, None]


def test_the_run_files_follow_the_figure_set():
    assert DEFAULT_FIGURES == "none"
    assert run_files("all") == RUN_FILES
    assert not any(f.endswith(".png") for f in run_files())
    assert {f for f in run_files("essential") if f.endswith(".png")} == set(
        FIGURE_SETS["essential"])
    with pytest.raises(InputError, match="figures: expected one of none, essential, all"):
        run_files("some")


def test_the_script_cannot_close_its_element():
    text = charts_script()
    assert "</script" not in text.lower() and "<!--" not in text


def _page(tmp_path):
    t = np.linspace(0.0, 10.0, 200)
    pose = np.column_stack([np.sin(t), np.cos(t), t / 10, 5 * t, 0 * t, 170 + 2 * t])
    charts = ch.ChartSet()
    ch.pose_chart(charts, t, pose, t, pose + 0.01, segments=[0, 4, 10], goal=pose[-1])
    ch.wrench_chart(charts, t, pose)
    body = [Section("Figures", [Chart(0, "pose", "the pose"), Chart(1, "wrench")])]
    return write_html(tmp_path / "page.html", render_report(body, None, title="charts",
                                                            charts=charts.to_json()))


def test_the_page_holds_a_place_per_chart_and_their_data(tmp_path):
    text = _page(tmp_path).read_text(encoding="utf-8")
    body = text.split("<script")[0]
    assert body.count('<div class="geoauv-chart" data-chart=') == 2
    assert 'data-chart="1"' in text and 'id="geoauv-charts"' in text
    assert "geoauvCharts" in text                     # the script is inline
    assert "charts" not in render_report([], None, title="x").split("<main>")[1]


@pytest.mark.browser
def test_the_charts_are_drawn_and_read_off_in_headless_chromium(tmp_path):
    reason = browser_unavailable_reason()
    if reason:
        pytest.skip(f"headless Chromium check unavailable: {reason}")
    res = check_page_in_chromium(_page(tmp_path), timeout=20)
    assert res.available, res.message
    assert res.console_errors == [], res.console_errors
    assert res.charts == res.charts_ready == 2, res.message
    assert res.chart_ink > 0.005, res.message
    assert res.chart_readout.startswith("t ") and "planned" in res.chart_readout, res.message
    assert res.chart_readout.endswith(" m"), res.chart_readout
