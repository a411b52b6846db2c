"""The failure atlas (geoauv.study.atlas, geoauv.report.atlas, ``geoauv atlas``) and the
task runner every study shares (geoauv.study.parallel).

The atlases run here are small (ODIN, one or two cases, one or two goals) so that the
file takes seconds; the whole atlases of both presets are measured in
benchmarks/bench_atlas.py.
"""

from __future__ import annotations

import html
import json
import operator
import re
from pathlib import Path

import pytest

from geoauv import load_vehicle
from geoauv.cli.app import main
from geoauv.errors import InputError
from geoauv.study.atlas import (
    STANDARD_GOALS,
    AtlasResult,
    case_count,
    case_from_text,
    choose_cases,
    comparable,
    failure_cases,
    goals_from_dict,
    run_atlas,
)
from geoauv.study.parallel import Progress, TaskFailure, run_tasks

ODIN = load_vehicle("odin")

#: two cheap goals: a heave ODIN reaches, and a yaw judged by a tolerance no flight meets
#: (the refinement stops at its own 0.02 m / 0.5°, so the miss costs no extra flights)
GOALS = {"goals": [
    {"name": "heave-1m", "goal": {"position": [0, 0, 3]}},
    {"name": "yaw-tight", "description": "a yaw judged to 1 µm and 1e-6°",
     "goal": {"position": [0, 0, 2], "euler_deg": [0, 0, 30]},
     "tolerance": {"position": 1e-6, "attitude_deg": 1e-6}},
]}


def _goals(names=("heave-1m", "yaw-tight")):
    doc = {"goals": [g for g in GOALS["goals"] if g["name"] in names]}
    return goals_from_dict(doc, ODIN, where="test goals")


# ---------------------------------------------------------------------------- cases
def test_every_single_and_double_failure_is_a_case():
    cases = failure_cases(8, 2)
    assert len(cases) == case_count(8, 2) == 37
    assert cases[0] == () and cases[1:9] == [(k,) for k in range(1, 9)]
    assert cases[9] == (1, 2) and cases[-1] == (7, 8) and len(set(cases)) == 37
    assert case_count(8, 3) == 37 + 56 and len(failure_cases(8, 8)) == 2 ** 8
    for bad in (-1, 9, 1.5, True):
        with pytest.raises(InputError, match="max_failed"):
            failure_cases(8, bad)


def test_cases_from_text_numbers_and_names():
    assert case_from_text("none", ODIN) == () == case_from_text("intact", ODIN)
    assert case_from_text("6,5", ODIN) == (5, 6)
    assert case_from_text("T7, 2", ODIN) == (2, 7)
    for bad, what in (("9", "1...8"), ("5,5", "once"), ("VX", "found 'VX'")):
        with pytest.raises(InputError, match=re.escape(what)):
            case_from_text(bad, ODIN)
    assert choose_cases(ODIN, cases=["3", (1, 2), "none", "3"]) == [(), (3,), (1, 2)]
    with pytest.raises(InputError, match="runs"):
        choose_cases(ODIN, max_failed=8, n_goals=1000)


# ---------------------------------------------------------------------------- goals
def test_standard_goals_are_the_documented_set():
    goals = goals_from_dict(STANDARD_GOALS, ODIN)
    by = {g.name: g for g in goals}
    assert list(by) == ["surge-1m", "sway-1m", "heave-1m", "yaw-90deg", "return-2m"]
    for name, axis in (("surge-1m", 0), ("sway-1m", 1), ("heave-1m", 2)):
        g = by[name]
        moved = [b - a for a, b in zip(g.start, g.goal, strict=True)]
        assert moved[axis] == pytest.approx(1.0) and sum(map(abs, moved)) == pytest.approx(1)
    assert by["yaw-90deg"].goal[5] == pytest.approx(90.0)
    ret = by["return-2m"]
    assert sum((b - a) ** 2 for a, b in zip(ret.start[:3], ret.goal[:3], strict=True)) \
        == pytest.approx(4.0)
    assert ret.start[5] - ret.goal[5] == pytest.approx(60.0)
    for g in goals:
        assert g.mission.tolerance.position == 0.1 and g.mission.tolerance.attitude_deg == 2
        assert g.start[2] == 2.0                         # 2 m deep: clear of the surface


@pytest.mark.parametrize("doc, field", [
    ({}, "goals"),
    ({"goals": []}, "goals"),
    ({"goals": [{"name": "a"}]}, "goals[0].goal"),
    ({"goals": [{"name": "a b", "goal": {"position": [1, 0, 2]}}]}, "goals[0].name"),
    ({"goals": [{"name": "a", "goal": {"position": [1, 0, 2]}},
                {"name": "a", "goal": {"position": [2, 0, 2]}}]}, "goals[1].name"),
    ({"goals": [{"name": "a", "goal": {"position": [1, 0]}}]}, "goal.position"),
    ({"goals": [{"name": "a", "goal": {"position": [1, 0, 2]}, "inputs": {}}]},
     "goals[0].inputs"),
    ({"options": {"segments": []}, "goals": [{"name": "a", "goal": {"position": [1, 0, 2]}}]},
     "options.segments"),
    ({"options": {"tolerance": {"position": -1}},
      "goals": [{"name": "a", "goal": {"position": [1, 0, 2]}}]}, "tolerance.position"),
    ({"goal": []}, "goal"),
])
def test_bad_goal_files_name_the_field(doc, field):
    with pytest.raises(InputError, match=re.escape(field)):
        goals_from_dict(doc, ODIN, where="g.toml")


def test_goal_options_apply_to_every_goal_and_a_goal_overrides_them():
    doc = {"options": {"tolerance": {"position": 0.05}, "simulation": {"dt": 0.02}},
           "goals": [{"name": "a", "goal": {"position": [1, 0, 2]}},
                     {"name": "b", "goal": {"position": [2, 0, 2]},
                      "tolerance": {"position": 0.2}}]}
    a, b = goals_from_dict(doc, ODIN)
    assert a.mission.tolerance.position == 0.05 and b.mission.tolerance.position == 0.2
    assert a.mission.simulation.dt == b.mission.simulation.dt == 0.02
    assert a.start == (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)


# ---------------------------------------------------------------------------- runner
def test_run_tasks_here_and_on_processes_agree_and_capture_errors():
    here = run_tasks(operator.add, 10, [1, 2, 3], order=[2, 0, 1])
    assert here == [11, 12, 13]
    seen = []
    there = run_tasks(operator.truediv, 6.0, [1.0, 0.0, 3.0], processes=2,
                      capture_errors=True, on_result=lambda i, v: seen.append(i))
    assert there[0] == 6.0 and there[2] == 2.0 and sorted(seen) == [0, 1, 2]
    assert isinstance(there[1], TaskFailure) and there[1].kind == "ZeroDivisionError"
    with pytest.raises(ZeroDivisionError):
        run_tasks(operator.truediv, 1.0, [0.0])
    with pytest.raises(InputError, match="not several"):
        run_tasks(operator.add, 1, [1], processes=2, scheduler="tcp://x:1")


def _threads(_shared, _item):
    import numba

    return numba.get_num_threads()


def test_worker_processes_share_the_cores_out():
    """K local workers each run their compiled kernels on cores // K threads (at least
    one), not a thread per core each; this process keeps its own."""
    import numba

    from geoauv.study.parallel import _cores

    before = numba.get_num_threads()
    got = run_tasks(_threads, None, [0, 1], processes=2)
    want = min(max(1, _cores() // 2), numba.config.NUMBA_NUM_THREADS)
    assert got == [want, want]
    assert numba.get_num_threads() == before


def test_progress_line_has_an_estimate_of_the_time_left(capsys):
    bar = Progress("lines", 4, "atlas x", unit="case")          # the lines tqdm replaces
    bar.started -= 30.0                                           # 30 s in
    bar.update(1)
    err = capsys.readouterr().err
    assert "1/4 cases" in err and "30 s elapsed" in err and "about 1 min 30 s left" in err


# ---------------------------------------------------------------------------- the atlas
@pytest.fixture(scope="module")
def small_atlas():
    """ODIN intact, both test goals, in this process."""
    return run_atlas(ODIN, goals=_goals(), cases=["none"], workers=1)


def test_atlas_json_schema(small_atlas):
    doc = json.loads(json.dumps(small_atlas.to_json()))
    assert set(doc) == {"atlas", "summary", "goals", "cases"}
    assert doc["atlas"]["vehicle"] == ODIN.name and doc["atlas"]["executed"] == "local"
    assert [g["name"] for g in doc["goals"]] == ["heave-1m", "yaw-tight"]
    (case,) = doc["cases"]
    assert case["failed"] == [] and case["name"] == "intact"
    assert isinstance(case["controllable"], bool) and case["controllable"]
    assert isinstance(case["families"], list) and all(isinstance(f, str)
                                                      for f in case["families"])
    assert case["families"] and case["analysis_error"] is None
    heave, tight = case["goals"]
    for g in (heave, tight):
        assert set(g) >= {"goal", "reached", "final_position_error", "final_attitude_error",
                          "cause"}
        assert isinstance(g["reached"], bool)
        assert isinstance(g["final_position_error"], float)
        assert isinstance(g["final_attitude_error"], float)
        assert (g["cause"] is None) == g["reached"]
        assert g["method"] == "geometric"              # no direct method without fallback
    assert case["family_pieces"] == [1] * len(case["families"])
    assert heave["goal"] == "heave-1m" and heave["reached"]
    assert heave["final_position_error"] <= 0.1 and heave["final_attitude_error"] <= 2.0
    # judged to 1e-6°: flown, within the refinement's 0.5°, but not within its tolerance
    assert tight["planned"] and not tight["reached"] and tight["status"] == "missed"
    assert 1e-6 < tight["final_attitude_error"] < 0.5
    assert "tolerance" in tight["cause"] and "attitude" in tight["cause_kinds"]
    assert doc["summary"]["runs"] == 2 and doc["summary"]["reached"] == 1


def test_a_case_whose_analysis_raises_is_recorded_and_the_atlas_goes_on(monkeypatch):
    import geoauv.planning.api as api

    real = api.analysis_of

    def analysis_of(vehicle, inputs, decoupling=None):
        if inputs.thrusters is not None and 2 not in inputs.thrusters:   # T3 failed
            raise RuntimeError("could not sample the component 'test'")
        return real(vehicle, inputs, decoupling)

    monkeypatch.setattr(api, "analysis_of", analysis_of)
    res = run_atlas(ODIN, goals=_goals(["heave-1m"]), cases=["none", "3"], workers=1)
    intact, broken = res.cases
    assert intact.analysis_error is None and intact.goals[0].reached
    assert broken.failed == [3] and broken.controllable is None and broken.families is None
    assert broken.analysis_error == "RuntimeError: could not sample the component 'test'"
    assert broken.accessible is True and broken.stlcc      # the verdicts that need no fields
    (g,) = broken.goals
    assert g.status == "not run" and not g.reached and "could not sample" in g.cause
    assert not res.complete and res.summary()["analysis_errors"] == 1


def test_a_component_without_parametrisation_is_an_analysis_error_but_is_flown(monkeypatch):
    from geoauv.analysis.decoupling import DecouplingResult

    def to_json(self):
        raise RuntimeError("could not sample the component 'test'")

    monkeypatch.setattr(DecouplingResult, "to_json", to_json)
    res = run_atlas(ODIN, goals=_goals(["heave-1m"]), cases=["none"], workers=1)
    (case,) = res.cases
    assert case.analysis_error == "RuntimeError: could not sample the component 'test'"
    assert case.controllable is True and case.families          # what the planner has
    assert case.goals[0].reached and not res.complete


def test_a_run_that_raises_is_recorded(monkeypatch):
    import geoauv.mission.pipeline as pipeline

    def execute(mission, **kw):
        raise ValueError("boom")

    monkeypatch.setattr(pipeline, "execute", execute)
    res = run_atlas(ODIN, goals=_goals(["heave-1m"]), cases=["none"], workers=1)
    (g,) = res.cases[0].goals
    assert g.status == "error" and g.cause == "the run raised ValueError: boom"
    assert res.cases[0].controllable is True and not res.complete


def test_dask_starts_the_tasks_in_the_order_given():
    distributed = pytest.importorskip("distributed")
    done = []
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        out = run_tasks(operator.add, 100, list(range(8)), order=[7, 6, 5, 4, 3, 2, 1, 0],
                        scheduler=cluster.scheduler_address,
                        on_result=lambda i, v: done.append(i))
    assert out == [100 + k for k in range(8)] and done == [7, 6, 5, 4, 3, 2, 1, 0]


@pytest.mark.slow
def test_atlas_on_a_dask_cluster_is_the_local_atlas():
    distributed = pytest.importorskip("distributed")
    goals = _goals(["heave-1m"])
    local = run_atlas(ODIN, goals=goals, cases=["none", "3"], workers=1)
    with distributed.LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        remote = run_atlas(ODIN, goals=goals, cases=["none", "3"],
                           scheduler=cluster.scheduler_address)
    assert remote.info["executed"] == "dask (scheduler)"
    assert comparable(remote.to_json()) == comparable(local.to_json())
    assert [c.failed for c in remote.cases] == [[], [3]]


# ---------------------------------------------------------------------------- the folder
def test_atlas_folder_and_page(tmp_path):
    from geoauv.io import MANIFEST
    from geoauv.report.atlas import write_atlas

    out = tmp_path / "atlas"
    res = write_atlas(out, "odin", goals=_goals(), cases=["none"], workers=1,
                      reports="failed")
    doc = json.loads((out / "atlas.json").read_text())
    assert doc["cases"][0]["goals"][0]["report"] is None          # reached: no report
    report = doc["cases"][0]["goals"][1]["report"]
    assert report == "cases/intact/yaw-tight/report.html" and (out / report).is_file()
    summary = json.loads((out / report).with_name("summary.json").read_text())
    assert summary["ok"] is False and summary["final_position_error"] == pytest.approx(
        doc["cases"][0]["goals"][1]["final_position_error"])
    assert (out / MANIFEST).is_file() and (out / "cases" / "intact" / "index.html").is_file()
    page = (out / "index.html").read_text()
    cells = re.findall(r'<td class="mark (ok|fail|none)"( title="[^"]*")?>(.*?)</td>', page)
    marks = [(cls, inner) for cls, _, inner in cells]
    assert ("ok", '<a href="cases/intact/index.html#goals">✔</a>') in marks
    assert any(cls == "fail" and "yaw-tight/report.html" in inner for cls, inner in marks)
    titles = [html.unescape(t) for _, t, _ in cells if t]
    assert any("yaw-tight" in t and "tolerance" in t for t in titles)   # cause on hover
    for href in re.findall(r'<a href="([^"#]+)', page):
        assert (out / href).exists(), href                       # every link resolves
    case_page = (out / "cases" / "intact" / "index.html").read_text()
    for href in re.findall(r'<a href="([^"#]+)', case_page):
        assert (out / "cases" / "intact" / href).resolve().exists(), href
    assert res.cases[0].goals[1].report == report


@pytest.mark.browser
def test_atlas_page_renders_in_chromium(tmp_path):
    from geoauv.report.atlas import write_atlas
    from geoauv.report.browser import browser_unavailable_reason, image_ink, screenshot_pages

    reason = browser_unavailable_reason()
    if reason:
        pytest.skip(reason)
    out = tmp_path / "atlas"
    write_atlas(out, "odin", goals=_goals(["yaw-tight"]), cases=["none"], workers=1,
                reports="none")
    (shot,) = screenshot_pages([out / "index.html"])
    assert shot.png.startswith(b"\x89PNG") and image_ink(shot.png) > 0.01


# ---------------------------------------------------------------------------- the CLI
def test_cli_atlas_json(tmp_path, capsys):
    goals = tmp_path / "goals.toml"
    goals.write_text('[[goals]]\nname = "heave-1m"\ngoal = { position = [0, 0, 3] }\n')
    code = main(["-q", "atlas", "odin", "--out", str(tmp_path / "a"), "--case", "none",
                 "--goals", str(goals), "--workers", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert doc["cases"][0]["goals"][0]["reached"] is True
    assert AtlasResult.__name__ and (tmp_path / "a" / "index.html").is_file()


@pytest.mark.parametrize("args, text", [
    (["atlas", "nosuch", "--out", "{out}"], "nosuch"),
    (["atlas", "odin", "--out", "{out}", "--max-failed", "9"], "max_failed"),
    (["atlas", "odin", "--out", "{out}", "--case", "9"], "1...8"),
    (["atlas", "odin", "--out", "{out}", "--case", "1", "--max-failed", "1"], "not allowed"),
    (["atlas", "odin", "--out", "{out}", "--workers", "2", "--scheduler", "x"], "not allowed"),
    (["atlas", "odin", "--out", "{out}", "--goals", "{out}/none.toml"], "goals"),
    (["atlas", "odin", "--out", "{out}", "--reports", "some"], "--reports"),
    (["atlas", "odin"], "--out"),
])
def test_cli_atlas_bad_input_exits_2_with_one_line(tmp_path, capsys, args, text):
    out = tmp_path / "a"
    code = main([a.replace("{out}", str(out)) for a in args])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and text in err and "Traceback" not in err
    assert not out.exists()


def test_cli_atlas_fallback_without_the_extra_exits_2_with_one_line(tmp_path, capsys,
                                                                   monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "casadi", None)     # import casadi raises ImportError
    out = tmp_path / "a"
    code = main(["atlas", "odin", "--out", str(out), "--case", "none", "--fallback"])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "geoauv[optimal]" in err
    assert "Traceback" not in err and not out.exists()


def test_fallback_flies_every_goal_with_the_direct_method_as_fallback(monkeypatch):
    pytest.importorskip("casadi")
    import geoauv.mission.pipeline as pipeline

    seen = []

    def execute(mission, **kw):
        seen.append(mission.fallback)
        raise ValueError("stop here")

    monkeypatch.setattr(pipeline, "execute", execute)
    res = run_atlas(ODIN, goals=_goals(), cases=["none"], workers=1,
                    fallback=True)
    assert seen == [True, True] and res.info["fallback"] is True
    res = run_atlas(ODIN, goals=_goals(["heave-1m"]), cases=["none"], workers=1)
    assert seen[-1] is False and res.info["fallback"] is False


def test_cli_atlas_refuses_a_folder_it_did_not_write(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    code = main(["atlas", "odin", "--out", str(mine), "--case", "none"])
    _, err = capsys.readouterr()
    assert code == 2 and "geoauv" in err and (mine / "notes.txt").read_text() == "keep"


def test_cli_reports_choices_match_the_report_module():
    from geoauv.cli.atlas import REPORTS
    from geoauv.report.atlas import REPORT_CHOICES

    assert REPORTS == REPORT_CHOICES
    assert Path  # noqa: B018 - keeps the import used in every Python version
