"""The folder of a failure atlas: ``atlas.json``, the matrix page and a page per case.

:func:`write_atlas` runs :func:`geoauv.study.atlas.run_atlas` inside a folder built aside
and swapped in at the end (:func:`geoauv.io.build_then_replace`, the ``--out`` rule), and
writes each case's files as the case finishes:

* ``atlas.json`` — the atlas (:meth:`~geoauv.study.atlas.AtlasResult.to_json`);
* ``index.html`` — the matrix: one row per case, one column per goal, green when the goal
  is reached, red when not (the cause and the final errors on hover, and listed below the
  matrix); each row links to its case page, each cell to its run report;
* ``cases/<case>/index.html`` — the case's analysis, families and goals;
* ``cases/<case>/<goal>/`` — the run report of a goal, exactly as ``geoauv run`` writes
  it, for the goals ``reports`` asks for: "failed" (default: the goals not reached),
  "all" or "none".  A report costs a few CPU-seconds (its figures), more than a run of
  the intact vehicle, so by default only the ones worth reading are drawn.

The reports are drawn in the workers and sent back as bytes, so the cases may run on any
Dask cluster, shared file system or not.  A page that cannot be drawn becomes a short
page naming the error; the atlas and its JSON are kept.
"""

from __future__ import annotations

import functools
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..io import build_then_replace, write_bytes, write_json
from ..study.atlas import (
    AtlasCase,
    AtlasGoal,
    AtlasResult,
    GoalOutcome,
    choose_cases,
    goal_set,
    run_atlas,
)
from ..vehicle import load_vehicle
from ..vehicle.model import Vehicle

__all__ = ["ATLAS_FILE", "CASES_DIR", "INDEX_FILE", "REPORT_CHOICES", "atlas_page",
           "case_page", "write_atlas"]

ATLAS_FILE = "atlas.json"
INDEX_FILE = "index.html"
CASES_DIR = "cases"
#: which goals get a full run report
REPORT_CHOICES = ("none", "failed", "all")

_SYMBOL = {"reached": "✔", "missed": "✘", "error": "⚠"}


# ---------------------------------------------------------------------------- reports
def _report_files(which: str, run: Any, outcome: GoalOutcome) -> dict[str, bytes] | None:
    """The files of a run report, drawn in the worker (the ``attach`` hook of
    :func:`~geoauv.study.atlas.run_atlas`), or None when ``which`` does not ask for one."""
    from .run import write_run_files

    if which == "none" or (which == "failed" and outcome.reached):
        return None
    with tempfile.TemporaryDirectory(prefix="geoauv-atlas-report-") as tmp:
        write_run_files(tmp, run)
        return {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir()) if p.is_file()}


# ---------------------------------------------------------------------------- text
def _num(x: float | None, unit: str) -> str:
    from .html import fmt

    if x is None:
        return "—"
    return fmt(0.0 if abs(x) < 1e-9 else x, unit, 3)


def _kind(g: GoalOutcome) -> str:
    if g.reached:
        return "reached"
    return "error" if g.status in ("error", "not run") else "missed"


def _hover(g: GoalOutcome, goal: AtlasGoal | None) -> str:
    head = ("reached" if g.reached else g.status) + f": {g.goal}"
    if goal is not None and goal.description:
        head += f" ({goal.description})"
    parts = [head]
    if g.final_position_error is not None:
        parts.append(f"final error {_num(g.final_position_error, 'm')}, "
                     f"{_num(g.final_attitude_error, '°')}")
    if g.method not in (None, "geometric"):
        parts.append(f"plan by the {g.method} method")
    if g.cause:
        parts.append(g.cause)
    if g.attach_error:
        parts.append(f"no run report: it raised {g.attach_error}")
    return " — ".join(parts)


def _families_text(case: AtlasCase) -> str:
    if case.families is None:
        return "not known: the analysis raised"
    if not case.families:
        return "none"
    dims: list[Any] = (list(case.family_dimensions) if case.family_dimensions is not None
                       else ["?"] * len(case.families))
    pieces = case.family_pieces or [1] * len(case.families)
    return "; ".join(f"{n} (dimension {d}" + (f", {k} pieces: one per drag sign pattern)"
                                             if k > 1 else ")")
                     for n, d, k in zip(case.families, dims, pieces, strict=False))


def _controllable_text(case: AtlasCase) -> str:
    if case.controllable is None:
        return "unknown"
    return "yes" if case.controllable else "no"


def _thruster(k: int, name: str) -> str:
    """"T5", or "T5 (VFL)" when the thruster has a name of its own."""
    return f"T{k}" if name == f"T{k}" else f"T{k} ({name})"


def _case_label(case: AtlasCase) -> str:
    if not case.failed:
        return "intact"
    return ", ".join(_thruster(k, n) for k, n in zip(case.failed, case.failed_names,
                                                      strict=True))


# ---------------------------------------------------------------------------- pages
def atlas_page(result: AtlasResult, *, reports: str = "failed") -> str:
    """The matrix page (``index.html``): cases × goals, green / red, causes on hover and
    listed below, links to the case pages and run reports.

    Parameters
    ----------
    result : the atlas (reports' paths set in the goal outcomes by :func:`write_atlas`).
    reports : which run reports were written (for the page's note).

    Returns
    -------
    str
        The HTML page.
    """
    from .html import KeyValue, Link, Mark, Paragraph, Section, Table, render_report

    goals = {g.name: g for g in result.goals}
    s = result.summary()
    head = ["case (failed thrusters)", "controllable", "families"] + \
        [g.name for g in result.goals] + ["reached"]
    rows: list[list[Any]] = []
    for case in result.cases:
        href = f"{CASES_DIR}/{case.slug}/index.html"
        row: list[Any] = [
            Link(_case_label(case), href, title=case.inputs),
            Mark(_controllable_text(case) if case.analysis_error is None
                 else f"⚠ {_controllable_text(case)}",
                 case.controllable if case.analysis_error is None else False,
                 title=(f"kinematically controllable: {_controllable_text(case)}; "
                        f"accessible: {case.accessible}; STLCC: {case.stlcc}"
                        + (f"; the analysis raised {case.analysis_error}"
                           if case.analysis_error else ""))),
            Mark("—" if case.families is None else str(len(case.families)), None,
                 title=_families_text(case)),
        ]
        for g in case.goals:
            kind = _kind(g)
            row.append(Mark(_SYMBOL[kind], kind == "reached", title=_hover(g, goals.get(g.goal)),
                            href=g.report or f"{href}#goals"))
        row.append(f"{case.reached}/{len(case.goals)}")
        rows.append(row)
    missed = [[Link(case.name, f"{CASES_DIR}/{case.slug}/index.html"),
               Link(g.goal, g.report) if g.report else
               g.goal + (f" (no report: it raised {g.attach_error})" if g.attach_error else ""),
               g.status,
               _num(g.final_position_error, "m"), _num(g.final_attitude_error, "°"),
               g.cause or ""]
              for case in result.cases for g in case.goals if not g.reached]
    info = result.info
    sections = [
        Section("Matrix", [
            Paragraph("One row per case (the intact vehicle, then each set of failed "
                      "thrusters), one column per goal: ✔ reached (flown open loop on the "
                      "full model, within the goal's tolerance, no saturation, below the "
                      "surface), ✘ not reached, ⚠ the run or the case's analysis raised "
                      "(in the controllable column: the analysis raised; hover for it). "
                      "Hover a cell for its final errors and cause; click it for its run "
                      "report (" + ("written for every goal" if reports == "all" else
                                    "written for the goals not reached" if reports == "failed"
                                    else "none written") + ") or the case page. "
                      "'controllable': kinematically controllable (Proposition 4.1: chains "
                      "of decoupling motions reach every pose); 'families': the decoupling "
                      "families of the working thrusters (hover for their names)."),
            Table(head, rows, caption=f"{s['reached']} of {s['runs']} goals reached; "
                                      f"{s['controllable']} of {s['cases']} cases "
                                      "kinematically controllable"),
        ]),
        Section("Goals", [Table(
            ["goal", "what it asks", "start (x, y, z m; roll, pitch, yaw °)", "goal",
             "tolerance", "reached in"],
            [[g.name, g.description, _pose_text(g.start), _pose_text(g.goal),
              f"{_num(g.mission.tolerance.position, 'm')}, "
              f"{_num(g.mission.tolerance.attitude_deg, '°')}",
              f"{sum(c.goals[k].reached for c in result.cases)}/{len(result.cases)} cases"]
             for k, g in enumerate(result.goals)])]),
        Section("Goals not reached", [
            Table(["case", "goal", "status", "final position error", "final attitude error",
                   "cause"], missed) if missed else Paragraph("Every goal is reached.")]),
        Section("How it ran", [KeyValue([
            ("vehicle", result.vehicle),
            ("thrusters", ", ".join(_thruster(k, n) for k, n in
                                    enumerate(info.get("thrusters", []), 1))),
            ("cases", s["cases"]),
            ("max failed thrusters", info.get("max_failed")),
            ("runs", s["runs"]),
            ("analyses that raised", s["analysis_errors"]),
            ("runs that raised or were not flown", s["errors"]),
            ("executed", info.get("executed")),
            ("wall time", info.get("wall_time"), "s"),
            ("CPU time of the cases", info.get("cpu_time"), "s"),
            ("geoauv", info.get("geoauv_version")),
            ("data", ATLAS_FILE),
        ])]),
    ]
    return render_report(sections, None, title=f"Failure atlas: {result.vehicle}",
                         subtitle=f"{s['cases']} cases × {len(result.goals)} goals: "
                                  f"{s['reached']} of {s['runs']} goals reached")


def _pose_text(values: Sequence[float]) -> str:
    from .html import fmt

    return f"{fmt(list(values[:3]))}; {fmt(list(values[3:]))}"


def case_page(result: AtlasResult, case: AtlasCase) -> str:
    """The page of one case: its analysis, families and goals, linking to the run reports.

    Parameters
    ----------
    result : the atlas (for the vehicle and the goal set).
    case : the case.

    Returns
    -------
    str
        The HTML page (it lives in ``cases/<case>/``).
    """
    from .html import KeyValue, Link, Mark, Paragraph, Section, Table, Verdict, render_report

    goals = {g.name: g for g in result.goals}
    n = len(case.goals)
    rows = [[Mark(_SYMBOL[_kind(g)], _kind(g) == "reached", title=_hover(g, goals.get(g.goal)),
                  href=_local(g.report, case)),
             g.goal, goals[g.goal].description if g.goal in goals else "", g.status,
             _num(g.final_position_error, "m"), _num(g.final_attitude_error, "°"),
             g.refine_flights, _num(g.plan_duration, "s"), g.method or "—", g.cause or "",
             Link("report", _local(g.report, case) or "") if g.report else
             (g.attach_error or "—")]
            for g in case.goals]
    fam_rows = [[name, dim, k] for name, dim, k in zip(
        case.families or [], case.family_dimensions or [],
        case.family_pieces or [1] * len(case.families or []), strict=False)]
    analysis: list[Any] = [KeyValue([
        ("inputs", case.inputs),
        ("failed thrusters", _case_label(case)),
        ("kinematically controllable (Proposition 4.1)", _controllable_text(case)),
        ("configuration accessible", case.accessible),
        ("small-time locally configuration controllable", case.stlcc),
        ("analysis time", case.analysis_time, "s"),
        ("case wall time / CPU time", f"{_num(case.wall_time, 's')} / "
                                      f"{_num(case.cpu_time, 's')}"),
    ])]
    if case.analysis_error:
        analysis.insert(0, Verdict(f"The analysis raised {case.analysis_error}"
                                   + ("" if case.families is None else
                                      " (parametrising a component; the goals were flown on "
                                      "the components the planner can use)"), ok=False))
    if case.error:
        analysis.insert(0, Verdict(case.error, ok=False))
    sections = [
        Section("Goals", [
            Verdict(f"{case.reached} of {n} goals reached", ok=case.reached == n),
            Table(["", "goal", "what it asks", "status", "final position error",
                   "final attitude error", "refinement flights", "plan duration",
                   "plan by", "cause", "run report"], rows),
            Link("← the atlas", "../../index.html")]),
        Section("Analysis", analysis),
        Section("Decoupling families", [
            Table(["family (as geoauv analyze names it)", "dimension",
                   "pieces (one per drag sign pattern)"], fam_rows)
            if fam_rows else Paragraph(_families_text(case))]),
    ]
    return render_report(sections, None, title=f"{result.vehicle}: {_case_label(case)}"
                         + ("" if not case.failed else " failed"),
                         subtitle=f"{case.inputs} — {case.reached} of {n} goals reached")


def _local(report: str | None, case: AtlasCase) -> str | None:
    """A report path of the atlas folder, relative to the case's page."""
    prefix = f"{CASES_DIR}/{case.slug}/"
    if report is None:
        return None
    return report[len(prefix):] if report.startswith(prefix) else report


def _safe_page(render: Callable[[], str], what: str, errors: list[str]) -> str:
    """The page, or a short page naming why it could not be drawn (the atlas is kept)."""
    from .html import Link, Paragraph, Section, render_report

    try:
        return render()
    except Exception as exc:
        text = f"{what}: {type(exc).__name__}: {' '.join(str(exc).split())}"
        errors.append(text)
        return render_report([Section("Error", [
            Paragraph(f"This page could not be drawn ({text}). The data is in "
                      f"{ATLAS_FILE}."), Link(ATLAS_FILE, ATLAS_FILE)])], None,
            title=what)


# ---------------------------------------------------------------------------- folder
def write_atlas(
    out_dir: str | os.PathLike[str],
    vehicle: Any,
    *,
    goals: Sequence[AtlasGoal] | str | os.PathLike[str] | None = None,
    max_failed: int = 2,
    cases: Iterable[Sequence[int | str] | str] | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    reports: str = "failed",
    progress: Any = None,
    fallback: bool = False,
) -> AtlasResult:
    """Run the atlas (:func:`geoauv.study.atlas.run_atlas`) into the folder ``out_dir``.

    Parameters
    ----------
    out_dir : the output folder (new, or one geoauv wrote; :mod:`geoauv.io`).
    vehicle, goals, max_failed, cases, workers, scheduler, progress, fallback : as for
        :func:`~geoauv.study.atlas.run_atlas`.
    reports : "failed" (default: a run report for every goal not reached), "all" or
        "none".

    Returns
    -------
    AtlasResult
        The atlas; each goal outcome's ``report`` is its report's path in the folder.

    Raises
    ------
    InputError
        Bad input (nothing is written).
    """
    from .html import write_html

    if reports not in REPORT_CHOICES:
        raise InputError(f"reports: expected one of {', '.join(REPORT_CHOICES)}, found "
                         f"{reports!r}")
    # bad input is refused before the output folder is touched
    cases = None if cases is None else list(cases)
    v = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    goals = goal_set(v, goals)
    choose_cases(v, max_failed=max_failed, cases=cases, n_goals=len(goals))
    if fallback:
        from ..mission.polish import require_optimal

        require_optimal("fallback")

    def build(tmp: Path) -> AtlasResult:
        page_errors: list[str] = []

        def write_case(case: AtlasCase) -> None:
            folder = tmp / CASES_DIR / case.slug
            for g in case.goals:
                files = g.attached
                g.attached = None                 # written once, then let go
                if files:
                    for name, data in files.items():
                        write_bytes(folder / g.goal / Path(name).name, data)
                    g.report = f"{CASES_DIR}/{case.slug}/{g.goal}/report.html"

        result = run_atlas(v, goals=goals, max_failed=max_failed, cases=cases,
                           workers=workers, scheduler=scheduler, progress=progress,
                           attach=functools.partial(_report_files, reports),
                           on_case=write_case, fallback=fallback)
        for case in result.cases:
            write_html(tmp / CASES_DIR / case.slug / INDEX_FILE, _safe_page(
                functools.partial(case_page, result, case), f"case {case.name}", page_errors))
        index = _safe_page(functools.partial(atlas_page, result, reports=reports),
                           f"atlas {result.vehicle}", page_errors)
        result.info["reports"] = reports
        result.info["page_errors"] = page_errors
        write_json(tmp / ATLAS_FILE, result.to_json())
        write_html(tmp / INDEX_FILE, index)
        return result

    return build_then_replace(out_dir, build, command="atlas")
