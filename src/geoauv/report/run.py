"""Run a mission end to end and write its folder of results.

:func:`run_mission` chains the pipeline: load the mission file → plan → dynamic
controls (the mission's potential and drag options) → thrust allocation on the working
thrusters, within their limits → sample-and-hold steps of the forces → simulation of
the full nonlinear model driven by those forces (clipped to the limits, so saturation
and the out-of-span parts the thrusters cannot give show up in the motion) → comparison
of the planned and simulated motion.

The output folder holds ``summary.json``, ``planned.csv``, ``simulated.csv``,
``thrusters.csv`` / ``thrusters.json`` (thrust, command and PWM per thruster, the
export format of :mod:`geoauv.actuation.export`), ``allocation.json``, the figures
(``wrench.png``, ``pose.png``, ``thrusters.png``, ``path3d.png``, ``layout.png``) and a
self-contained ``report.html``; the pose CSVs keep at most about :data:`CSV_MAX_ROWS` rows,
so a folder stays under 1.5 MB.  Everything is built in a temporary sibling folder that replaces the
output folder only at the end: a failure leaves the output folder as it was.

After the plan ends (``total_time``) the thrusters hold the forces that give the
plan's rest wrench (the potential compensation at the goal, zero when the potential
policy is "off") for the mission's ``simulation.extra_time``.

Conventions: docs/conventions.md (NED, body twists/wrenches, ZYX Euler for display).
"""

from __future__ import annotations

import datetime
import functools
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._jit import announce_compiling
from ..actuation import (
    CommandSchedule,
    actuation_energy,
    command_schedule,
    thrust_squared_integral,
)
from ..errors import InputError, MissingDependencyError
from ..geometry.pose import Pose
from ..geometry.rotations import euler_from_rotation, quaternion_from_rotation
from ..io import (
    build_then_replace,
    display_path,
    finite_json,
    write_bytes,
    write_csv,
    write_json,
    write_text,
)
from ..mission import Flight, MissionRun, MissionSchedule, execute, load_mission
from ..mission.pipeline import kernel_groups
from ..simulation.export import TRAJECTORY_COLUMNS
from .contents import DEFAULT_FIGURES, FIGURE_SETS, RUN_BYTES, RUN_FILES, run_files

__all__ = ["DEFAULT_FIGURES", "FIGURE_SETS", "POSITION_TOLERANCE", "RUN_BYTES", "RUN_FILES",
           "run_mission", "summarise", "write_run_files"]

Array = NDArray[np.float64]
Progress = Callable[[str], None] | None

#: m: the default tolerance of the final position (a mission's [tolerance] may set its own).
POSITION_TOLERANCE = 0.1


#: the columns of planned.csv / simulated.csv: the pose and twist columns of the one
#: trajectory table format (:data:`geoauv.simulation.export.TRAJECTORY_COLUMNS`, which
#: ``geoauv simulate --out`` writes, adds the wrench and thrusts)
POSE_COLUMNS = tuple(TRAJECTORY_COLUMNS[:TRAJECTORY_COLUMNS.index("omega3_deg_s") + 1])


# ---------------------------------------------------------------------------- helpers
def _say(progress: Progress, text: str) -> None:
    if progress is not None:
        progress(text)




def _pose6(positions: Array, rotations: Array) -> Array:
    """(n, 6): x, y, z (m), roll, pitch, yaw (degrees)."""
    return np.column_stack([positions, np.degrees(euler_from_rotation(rotations))])


# ---------------------------------------------------------------------------- the run
def run_mission(mission_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                progress: Progress = None, feedback: bool = False,
                figures: str = DEFAULT_FIGURES, polish: str | None = None,
                fallback: bool | None = None) -> dict[str, Any]:
    """Run one mission through the pipeline (:func:`geoauv.mission.execute`) and write
    its folder of results; returns the summary dict.

    Parameters
    ----------
    mission_path : a mission TOML file (docs/mission-format.md).
    out_dir : the output folder (created, or its geoauv files replaced at the end; the
        ``--out`` rule of :mod:`geoauv.io`).
    progress : optional callable receiving one short line per stage.
    feedback : also fly the plan with feed-forward + feedback tracking (LQR by default)
        (:mod:`geoauv.mission.tracking`) and report it beside the open loop under
        ``summary["feedback"]`` (``ok`` stays the open-loop verdict; the files show the
        open-loop run).
    figures : which PNG files to draw (:data:`FIGURE_SETS`): "none" (default; the page
        draws its charts itself), "essential" or "all" (drawing a PNG costs about
        0.2 CPU-s, most of a run's cost).
    polish, fallback : override the mission's ``[planner] polish`` and ``fallback``
        (:func:`geoauv.mission.polish.with_direct_options`; None keeps the mission's).

    Returns
    -------
    dict
        The content of ``summary.json``: ``mission``, ``vehicle``, ``feasible``,
        ``reason``, ``ok`` and ``verdict`` (the rules of :mod:`geoauv.mission.verdict`:
        ``cause`` is its first line, ``causes`` every rule broken and every explanation),
        ``problems`` (the causes' texts), ``segments``, ``total_time`` (s),
        ``final_pose``, ``goal``, ``final_error_per_axis``, ``final_position_error`` (m),
        ``final_attitude_error`` (degrees), ``tolerance``, ``refinement``,
        ``max_tracking_deviation`` (m), ``min_depth`` (m), ``saturations``,
        ``unattainable``, ``thrust_squared_integral`` (∫u² dt, N²·s; formerly ``energy``),
        ``energy_wh`` (Wh, with a power model), ``planner_final_pose_error`` (the chain's
        SE(3) log norm, m and rad) with ``planner_final_position_error`` (m) and
        ``planner_final_attitude_error_deg``,
        ``method`` (which method produced the flown plan: "geometric", "polished" or
        "direct") and ``optimisation`` (what the polish and the fallback did, both
        methods side by side; :mod:`geoauv.mission.polish`), ``files`` …

    Raises
    ------
    MissionError / InputError
        for a malformed mission (nothing is written).
    """
    if figures not in FIGURE_SETS:
        raise InputError(f"figures: expected one of {', '.join(FIGURE_SETS)}, found {figures!r}")
    started = time.perf_counter()
    path = Path(mission_path)
    announce_compiling(kernel_groups(feedback=feedback), progress)
    _say(progress, f"loading mission {path}")
    mission = load_mission(path)
    if polish is not None or fallback is not None:
        from ..mission.polish import with_direct_options

        mission = with_direct_options(mission, polish, fallback)
    failures: list[dict[str, str]] = []
    run: MissionRun | None
    try:
        run = execute(mission, feedback=feedback, progress=progress)
    except (InputError, MissingDependencyError, MemoryError):
        raise                                   # bad input (exit 2): nothing to keep
    except Exception as exc:  # noqa: BLE001 - a late failure: keep what is known
        run = None
        failures.append(_failure("planning and flight", exc))
    summary = _summary_of(mission, run, failures)
    summary["mission_file"] = str(path)

    def build(tmp: Path) -> dict[str, Any]:
        _say(progress, "writing results")
        return _write_outputs(tmp, run, summary, progress, started, failures, figures)

    summary = build_then_replace(out_dir, build, command="run", expected=run_files(figures),
                                 size=RUN_BYTES)
    _say(progress, f"done: {display_path(out_dir)} ({'ok' if summary['ok'] else 'not ok'})")
    return summary


def _failure(stage: str, exc: BaseException) -> dict[str, str]:
    """What failed late, for the summary and the verdict."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return {"stage": stage, "error": f"{type(exc).__name__}: {text}"}


def _summary_of(mission: Any, run: MissionRun | None, failures: list[dict[str, str]]
                ) -> dict[str, Any]:
    """The run's summary (:func:`summarise`); if that fails (recorded in ``failures``), or
    there is no run, what the mission alone tells."""
    if run is None:
        return _mission_summary(mission, None)
    try:
        return summarise(run)
    except Exception as exc:  # noqa: BLE001 - a late failure: keep what is known
        failures.append(_failure("the summary of the run", exc))
        return _mission_summary(mission, run)


def _mission_summary(mission: Any, run: MissionRun | None) -> dict[str, Any]:
    """The part of a summary known from the mission (and the run's verdict) alone: what
    summary.json holds when the full summary could not be made."""
    out: dict[str, Any] = {
        "mission": mission.name, "description": mission.description,
        "vehicle": mission.vehicle.name, "inputs": mission.inputs.label,
        "feasible": False, "reason": "", "segments": [], "total_time": 0.0,
        "extra_time": float(mission.simulation.extra_time),
        "start": Pose(*mission.start).to_values(),
        "goal": None if mission.goal_values is None else [float(x) for x in
                                                          mission.goal_values],
        "tolerance": {"position": mission.tolerance.position,
                      "attitude_deg": mission.tolerance.attitude_deg,
                      "allow_surface": mission.tolerance.allow_surface},
        "final_position_error": None, "final_attitude_error": None,
        "max_tracking_deviation": None, "saturations": [], "unattainable": None,
        "thrust_squared_integral": None, "planner_final_pose_error": None,
        "problems": [], "ok": False,
        "verdict": {"status": "incomplete", "ok": False, "cause": "", "reproduction": None,
                    "causes": []},
    }
    if run is not None:
        try:
            out["verdict"] = run.verdict.to_json()
            out["ok"] = bool(run.verdict.ok)
            out["feasible"] = run.schedule is not None
        except Exception:  # noqa: BLE001 - the summary of a summary: keep the minimum
            pass
    return out


def _incomplete(summary: dict[str, Any], failures: list[dict[str, str]]) -> None:
    """Mark ``summary`` as a run that is not ok because stages failed late: the verdict
    leads with what failed, then the flight's own causes; ``flight_verdict`` keeps the
    flight's verdict and ``flight_ok`` whether it was ok (None: nothing flew)."""
    if not failures:
        return
    verdict = summary.setdefault("flight_verdict", dict(summary.get("verdict") or {}))
    flown = "planning and flight" not in [f["stage"] for f in failures]
    summary["flight_ok"] = bool(verdict.get("ok", False)) if flown else None
    first = failures[0]
    more = f" (and {len(failures) - 1} more stage(s): " + ", ".join(
        f["stage"] for f in failures[1:]) + ")" if len(failures) > 1 else ""
    cause = f"the run is incomplete: {first['stage']} failed ({first['error']}){more}"
    if summary["flight_ok"]:
        cause += "; the flight itself: OK" + (": " + verdict["cause"] if verdict.get("cause")
                                               else "")
    causes = [{"kind": "incomplete", "text": f"{f['stage']} failed ({f['error']})",
               "stage": f["stage"], "error": f["error"]} for f in failures]
    summary["verdict"] = {"status": "incomplete", "ok": False, "cause": cause,
                          "reproduction": verdict.get("reproduction"),
                          "causes": causes + list(verdict.get("causes") or [])}
    summary["ok"] = False
    summary["failures"] = list(failures)
    summary["problems"] = [c["text"] for c in causes] + list(summary.get("problems") or [])


def _flight_errors(flight: Flight) -> dict[str, Any]:
    return {"final_position_error": flight.final_position_error,
            "final_attitude_error": flight.final_attitude_error_deg,
            "max_tracking_deviation": flight.max_tracking_deviation,
            "min_depth": flight.min_depth,
            "status": flight.simulation.status, "message": flight.simulation.message}


def summarise(run: MissionRun) -> dict[str, Any]:
    """The summary of a run: what ``summary.json`` holds, less ``files``, ``run_time``
    and ``mission_file``.

    Parameters
    ----------
    run : the pipeline's result (:func:`geoauv.mission.execute`).

    Returns
    -------
    dict
        The keys listed in :func:`run_mission`.
    """
    mission, plan = run.mission, run.plan
    ct, sim_opts, tol = mission.controls, mission.simulation, mission.tolerance
    summary: dict[str, Any] = {
        "mission": mission.name,
        "description": mission.description,
        "vehicle": mission.vehicle.name,
        "inputs": mission.inputs.label,
        "feasible": run.schedule is not None,
        "reason": plan.reason if plan.feasible or not plan.reason else plan.reason,
        "ok": run.verdict.ok,
        "verdict": run.verdict.to_json(),
        "problems": [c.text for c in run.verdict.causes
                     if c.kind not in ("unattainable", "unstable", "unholdable",
                                       "refinement")],
        "segments": [s.to_json() for s in plan.segments],
        "total_time": run.motion_time,
        "method": run.method,
        "optimisation": None if run.optimisation is None else run.optimisation.to_json(),
        "extra_time": float(sim_opts.extra_time),
        "start": Pose(*plan.start).to_values(),
        "goal": [float(x) for x in plan.goal_values],
        "tolerance": {"position": tol.position, "attitude_deg": tol.attitude_deg,
                      "allow_surface": tol.allow_surface},
        "expect": None if mission.expect is None else {
            "final_position_error": mission.expect.final_position_error,
            "final_attitude_error_deg": mission.expect.final_attitude_error_deg,
            "note": mission.expect.note},
        "planner_final_pose_error": float(plan.final_pose_error),
        "planner_final_position_error": None if plan.end_errors is None
        else plan.end_errors[0],
        "planner_final_attitude_error_deg": None if plan.end_errors is None
        else plan.end_errors[1],
        "kinematic_chain": {"segments": [s.to_json() for s in run.kinematic.segments],
                            "total_time": float(run.kinematic.total_time)},
        "refinement": None if run.refinement is None else run.refinement.to_json(),
        "assessment": None if plan.assessment is None else plan.assessment.to_json(),
        "notes": list(plan.notes),
        "final_position_error": None,
        "final_attitude_error": None,
        "max_tracking_deviation": None,
        "saturations": [],
        "allocation_status": None,
        "unattainable": None,
        "simulation": None,
        "controls": {"potential": ct.potential, "drag": ct.drag,
                     "on_unattainable": ct.on_unattainable, "sample_dt": ct.sample_dt},
    }
    if run.schedule is None:
        summary["feasible"] = False
        summary["reason"] = run.verdict.causes[0].text.removeprefix("infeasible: ")
    flight, sched = run.flight, run.schedule
    if flight is None or sched is None:
        summary["thrust_squared_integral"] = None
        return summary
    v = mission.vehicle
    sim = flight.simulation
    names = [t.name for t in v.thrusters]
    per, tot = thrust_squared_integral(sched.t, flight.produced, hold=True, end=sched.duration)
    summary.update({
        "final_pose": flight.final_pose,
        "final_position": flight.final_pose[:3],
        "final_euler_deg": flight.final_pose[3:],
        "final_error_per_axis": flight.error_per_axis,
        "final_position_error": flight.final_position_error,
        "final_attitude_error": flight.final_attitude_error_deg,
        "max_tracking_deviation": flight.max_tracking_deviation,
        "max_tracking_deviation_time": flight.max_tracking_deviation_time,
        "min_depth": flight.min_depth,
        "min_depth_time": flight.min_depth_time,
        "saturations": [x.to_json() for x in sched.allocation.saturations],
        "allocation_status": sched.allocation.status,
        "allocation_max_residual": sched.allocation.max_residual,
        "unattainable": sched.controls.unattainable_summary(),
        "schedule": {"step": sched.step, "mode": sched.mode, "steps": int(sched.t.size)},
        "simulation": {"status": sim.status, "message": sim.message, "method": sim.method,
                       "dt": float(sim_opts.dt), "duration": sched.duration,
                       "samples": int(sim.t.size)},
        "position_tolerance": tol.position,
    })
    if run.feedback is not None and run.feedback_verdict is not None:
        fb = run.feedback
        summary["feedback"] = {
            "controller": ("feed-forward + finite-horizon LQR along the plan"
                           if fb.controller is not None and fb.controller.law == "lqr"
                           else "feed-forward + SE(3) PD, Kp = G w^2, Kd = 2 G w"),
            "bandwidth": float(fb.controller.bandwidth)
            if fb.controller is not None and fb.controller.law == "pd" else None,
            "open_loop": _flight_errors(flight),
            "closed_loop": _flight_errors(fb),
            "final_position_error": fb.final_position_error,
            "final_attitude_error": fb.final_attitude_error_deg,
            "ok": run.feedback_verdict.ok,
            "verdict": run.feedback_verdict.to_json(),
        }
    summary.update(_energy(v, sched.t, flight.produced, sched.duration, tot, per, names))
    return summary


def _energy(v: Any, tg: Array, produced: Array, duration: float, tot: float, per: Array,
            names: Any) -> dict[str, Any]:
    """``thrust_squared_integral`` (∫u² dt, N²·s), and ``energy_wh`` (Wh) when every
    thruster has a power model."""
    out: dict[str, Any] = {"thrust_squared_integral": {
        "unit": "N^2 s", "total": tot,
        "per_thruster": {name: float(x) for name, x in zip(names, per, strict=True)}}}
    if v.thrusters and all(t.power for t in v.thrusters):
        rep = actuation_energy(tg, produced, power=[list(t.power) for t in v.thrusters],
                               hold=True, end=duration)
        out["energy_wh"] = {"unit": "Wh", "total": rep.total_energy_wh,
                            "per_thruster": {name: float(x) for name, x in zip(
                                names, rep.energy_wh if rep.energy_wh is not None else [],
                                strict=False)}}
    return out



# ---------------------------------------------------------------------------- files
#: at most about this many rows in planned.csv / simulated.csv (every k-th sample, the
#: last one and the sample of the largest tracking deviation are kept)
CSV_MAX_ROWS = 400
#: at most this many samples per trajectory in the report's 3D view
VIEWER_MAX_SAMPLES = 600

def _csv_rows(n: int, keep: Any = ()) -> NDArray[np.intp]:
    """Indices of the rows written to a pose CSV of ``n`` samples (see CSV_MAX_ROWS)."""
    step = max(1, int(math.ceil(n / CSV_MAX_ROWS)))
    idx = np.arange(0, n, step)
    extra = [int(k) for k in keep if 0 <= int(k) < n]
    out = np.unique(np.concatenate([idx, [n - 1], extra])) if n else idx
    return np.asarray(out, dtype=np.intp)


def _write_pose_csv(path: Path, t: Array, positions: Array, rotations: Array,
                    twists: Array, rows: Any = None) -> None:
    """The pose CSV (:data:`POSE_COLUMNS`; angular velocity in deg/s): 10 significant
    digits, rows ``rows`` only."""
    idx = np.arange(t.size) if rows is None else np.asarray(rows, dtype=int)
    euler = np.degrees(euler_from_rotation(rotations[idx]))
    quat = quaternion_from_rotation(rotations[idx])
    tw = np.array(twists[idx], dtype=float)
    tw[:, 3:] = np.degrees(tw[:, 3:])
    write_csv(path, POSE_COLUMNS, np.column_stack([t[idx], positions[idx], euler, quat, tw]))


def _round_doc(x: Any, digits: int = 10) -> Any:
    """A JSON-ready copy with floats kept to ``digits`` significant digits and round-off
    (|x| < 1e-12) written as 0."""
    if isinstance(x, dict):
        return {k: _round_doc(v, digits) for k, v in x.items()}
    if isinstance(x, list):
        if x and all(type(v) is float for v in x):       # a row of floats in one pass
            fmt = f".{digits}g"
            return [0.0 if abs(v) < 1e-12 else float(format(v, fmt)) for v in x]
        return [_round_doc(v, digits) for v in x]
    if isinstance(x, float):
        return 0.0 if abs(x) < 1e-12 else float(f"{x:.{digits}g}")
    return x


def _write_compact_json(path: Path, doc: Any, digits: int = 10) -> None:
    """JSON with one top-level key per line, compact arrays, floats kept to ``digits``
    significant digits (allocation.json, thrusters.json)."""
    doc = _round_doc(finite_json(doc), digits)
    items = [f" {json.dumps(key)}: {json.dumps(value, separators=(',', ':'), allow_nan=False)}"
             for key, value in doc.items()]
    write_text(path, "{\n" + ",\n".join(items) + ("\n" if items else "") + "}\n")


def write_run_files(folder: str | os.PathLike[str], run: MissionRun, *,
                    progress: Progress = None) -> dict[str, Any]:
    """Write the files of a run already computed (:data:`RUN_FILES`, as ``geoauv run``
    writes them) into ``folder``, an existing folder of the caller's (e.g. one being
    built aside); returns the summary.  A stage that fails late is named by the verdict
    and the rest is written, as in :func:`run_mission`.

    Parameters
    ----------
    folder : the folder the files go into.
    run : the pipeline's result (:func:`geoauv.mission.execute`).
    progress : optional callable receiving one short line per stage.

    Returns
    -------
    dict
        The content of ``summary.json`` (:func:`run_mission`).
    """
    failures: list[dict[str, str]] = []
    return _write_outputs(Path(folder), run, _summary_of(run.mission, run, failures),
                          progress, time.perf_counter(), failures)


def _write_outputs(tmp: Path, run: MissionRun | None, summary: dict[str, Any],
                   progress: Progress, started: float,
                   failures: list[dict[str, str]],
                   figures: str = DEFAULT_FIGURES) -> dict[str, Any]:
    """Every file of the run; a stage that fails is recorded in ``failures`` (and the
    verdict) and the others are still written: summary.json always is."""
    from ..actuation import write_command_csv, write_command_json
    from .mission_page import mission_page, viewer_for

    images: dict[str, bytes] = {}
    chart_data: dict[str, Any] | None = None
    files = ["summary.json", "report.html"]
    flight = None if run is None else run.flight
    sched = None if run is None else run.schedule
    if run is not None and flight is not None and sched is not None:
        sim, planned = flight.simulation, flight.planned
        commands = None

        def tables() -> None:
            deviation = np.linalg.norm(planned.positions - sim.positions, axis=1)
            rows = _csv_rows(sim.t.size, [int(np.argmax(deviation))])
            _write_pose_csv(tmp / "planned.csv", planned.t, planned.positions,
                            planned.rotations, planned.twists, rows)
            _write_pose_csv(tmp / "simulated.csv", sim.t, sim.positions, sim.rotations,
                            sim.twists, rows)

        def thrusters() -> None:
            nonlocal commands
            commands = command_schedule(run.mission.vehicle, sched.t, sched.forces)
            write_command_csv(tmp / "thrusters.csv", commands)
            write_command_json(tmp / "thrusters.json", commands)
            # thrusters.json as written by the exporter, without its one-number-a-line indent
            _write_compact_json(tmp / "thrusters.json",
                                json.loads((tmp / "thrusters.json").read_text(encoding="utf-8")),
                                digits=10)

        def allocation() -> None:
            _write_compact_json(tmp / "allocation.json", sched.allocation.to_json(arrays=True),
                                digits=6)

        for stage, step in (("the trajectory tables", tables),
                            ("the thruster commands", thrusters),
                            ("the allocation table", allocation)):
            _guarded(stage, step, failures)
        if FIGURE_SETS[figures]:
            _say(progress, f"figures ({figures})")
        # what the time plots show, for the PNGs and the charts: computed once, by the
        # first of them that needs it
        plot = functools.cache(lambda: _plot_data(run, flight, sched))
        images = _figures(run, flight, sched, commands, failures, figures, plot)
        for name, png in images.items():
            write_bytes(tmp / name, png)

        def charts() -> None:
            nonlocal chart_data
            chart_data = _charts(run, sched, commands, plot)

        _guarded("the report's charts", charts, failures)
        files = [f for f in RUN_FILES if f in ("summary.json", "report.html")
                 or (tmp / f).is_file()]
    summary["files"] = files
    _incomplete(summary, failures)
    _say(progress, "report")
    text = None
    if run is not None:
        try:
            vdata = (viewer_for(run, flight, sched, VIEWER_MAX_SAMPLES)
                     if flight is not None and sched is not None else None)
            written = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            text = mission_page(run, summary, images, viewer=vdata, charts=chart_data,
                                failed=_failed(run.mission), written=written)
        except Exception as exc:  # noqa: BLE001 - the report fails late: keep the rest
            failures.append(_failure("the report page", exc))
            _incomplete(summary, failures)
    _write_report(tmp / "report.html", text, summary)
    summary["run_time"] = time.perf_counter() - started
    try:
        write_json(tmp / "summary.json", summary)
    except (TypeError, ValueError):             # a value JSON cannot hold: as text
        write_text(tmp / "summary.json", json.dumps(finite_json(summary), indent=1,
                                                    default=str, allow_nan=False) + "\n")
    return summary


def _guarded(stage: str, step: Callable[[], None], failures: list[dict[str, str]]) -> bool:
    """Run one stage of writing; a failure is recorded, not raised."""
    try:
        step()
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - one stage failing must not lose the others
        failures.append(_failure(stage, exc))
        return False
    return True


def _write_report(path: Path, text: str | None, summary: dict[str, Any]) -> None:
    """report.html: the full report, or (when it could not be made) a short page with the
    verdict, what failed and the files written."""
    from .html import write_html

    if text is None:
        text = _short_report(summary)
    write_html(path, text)


def _short_report(summary: dict[str, Any]) -> str:
    """A page that needs nothing but the summary: the verdict and what failed."""
    from .html import KeyValue, Paragraph, Section, Verdict, render_report

    verdict = summary.get("verdict") or {}
    try:
        kv = [("mission", summary.get("mission")), ("vehicle", summary.get("vehicle")),
              ("inputs", summary.get("inputs")),
              ("final position error", summary.get("final_position_error"), "m"),
              ("final attitude error", summary.get("final_attitude_error"), "°")]
        blocks: list[Any] = [Verdict(("OK: " if verdict.get("ok") else "NOT OK: ")
                                     + str(verdict.get("cause") or ""),
                                     ok=bool(verdict.get("ok"))),
                             KeyValue(kv, caption="Run")]
        blocks += [Paragraph(f"{f['stage']} failed: {f['error']}")
                   for f in summary.get("failures", [])]
        blocks.append(Paragraph("Written next to this page: "
                                + ", ".join(summary.get("files", [])) + "."))
        return render_report([Section("Outcome", blocks)], None,
                             title=f"Mission {summary.get('mission')}",
                             subtitle="NOT OK (incomplete)")
    except Exception:  # noqa: BLE001 - the last resort: plain, escaped text
        import html

        lines = [str(verdict.get("cause") or "NOT OK")] + [
            f"{f['stage']} failed: {f['error']}" for f in summary.get("failures", [])]
        body = "".join(f"<p>{html.escape(x)}</p>" for x in lines)
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
                f"{html.escape(str(summary.get('mission')))}</title></head>"
                f"<body>{body}</body></html>\n")


def _failed(mission: Any) -> list[int]:
    """0-based indices of the thrusters the mission's input set leaves out."""
    working = getattr(mission.inputs, "thrusters", None)
    n = mission.vehicle.n_thrusters
    return [] if working is None else [k for k in range(n) if k not in set(working)]


def _segment_bounds(plan: Any) -> list[float]:
    segs = list(plan.segments)
    if not segs:
        return []
    return [float(s.start_time) for s in segs] + [float(plan.total_time)]


@dataclass(frozen=True)
class _PlotData:
    """What the time plots of a run show, shared by its PNG figures and its page's charts."""

    t_control: Array            # the control samples (s)
    planned_wrench: Array       # (n, 6) at t_control
    unattainable: Array | None  # (n, 6) at t_control, what the inputs cannot give
    t_applied: Array            # step start times of the produced wrench, held to the end
    applied_wrench: Array       # (m, 6)
    t_plan: Array
    plan_pose6: Array
    t_sim: Array
    sim_pose6: Array
    goal: list[float]
    bounds: list[float]         # the motion boundaries (s); none for a direct-method plan
    failed: list[int]
    duration: float


def _plot_data(run: MissionRun, flight: Flight, sched: MissionSchedule) -> _PlotData:
    mission, plan = run.mission, run.plan
    v = mission.vehicle
    sim, planned, controls = flight.simulation, flight.planned, sched.controls
    tg = sched.t
    duration = float(sim.t[-1])
    w_app = flight.produced @ v.thruster_matrix.T
    t_app = tg
    if tg.size > 1 and tg[-1] >= duration:     # a last step that holds for no time
        t_app, w_app = tg[:-1], w_app[:-1]
    if t_app[-1] < duration:                   # hold the last step to the end
        t_app, w_app = np.append(t_app, duration), np.vstack([w_app, w_app[-1]])
    # the wrench the inputs cannot give: what the plan asks outside their span, or under
    # the "in-span" potential policy the compensation left out (as unattainable_summary)
    unatt = (getattr(controls, "dropped", None) if getattr(controls, "potential", "") ==
             "in-span" else getattr(controls, "unattainable", None))
    return _PlotData(
        t_control=controls.t, planned_wrench=controls.wrench, unattainable=unatt,
        t_applied=t_app, applied_wrench=w_app,
        t_plan=planned.t, plan_pose6=_pose6(planned.positions, planned.rotations),
        t_sim=sim.t, sim_pose6=_pose6(sim.positions, sim.rotations),
        goal=[float(x) for x in plan.goal_values],
        # a direct-method plan is not made of the chain's motions
        bounds=_segment_bounds(plan) if run.method == "geometric" else [],
        failed=_failed(mission), duration=duration)


def _command_unit(schedule: CommandSchedule) -> str:
    units = {u for u in schedule.units if u}
    return units.pop() if len(units) == 1 else "command"


def _charts(run: MissionRun, sched: MissionSchedule, schedule: CommandSchedule | None,
            plot: Callable[[], _PlotData]) -> dict[str, Any]:
    """The page's charts (pose, wrench, thrusters; :mod:`geoauv.report.charts`) of what
    the time plots show (``plot()``)."""
    from . import charts as ch

    d = plot()
    v = run.mission.vehicle
    out = ch.ChartSet()
    ch.pose_chart(out, d.t_plan, d.plan_pose6, d.t_sim, d.sim_pose6, segments=d.bounds,
                  goal=d.goal)
    ch.wrench_chart(out, d.t_control, d.planned_wrench, d.applied_wrench,
                    t_applied=d.t_applied, unattainable=d.unattainable, segments=d.bounds)
    ch.thruster_chart(
        out, sched.t, sched.forces, v.thrust_limits, [th.name for th in v.thrusters],
        commands=None if schedule is None else schedule.command,
        command_unit="" if schedule is None else _command_unit(schedule),
        command_ranges=None if schedule is None else schedule.command_ranges,
        failed=d.failed, segments=d.bounds, t_end=d.duration)
    return out.to_json()


def _figures(run: MissionRun, flight: Flight, sched: MissionSchedule,
             schedule: CommandSchedule | None, failures: list[dict[str, str]],
             which: str, plot: Callable[[], _PlotData]) -> dict[str, bytes]:
    """The run's PNG figures of :data:`FIGURE_SETS` ``[which]`` (``plot()``: what the
    time plots show); one that fails is recorded in ``failures`` and left out.  Names
    are drawn as plain text (a ``$`` in a thruster's name is no formula)."""
    if not FIGURE_SETS[which]:
        return {}
    from ..vehicle.describe import vehicle_hull
    from . import figures

    v = run.mission.vehicle
    d = plot()
    sim, planned = flight.simulation, flight.planned
    every = max(1, sim.t.size // 12)
    hull = vehicle_hull(v)
    size = 2 * hull[1][0] if hull[0] == "sphere" else max(hull[1])
    draw: dict[str, Callable[[], bytes]] = {
        "wrench.png": lambda: figures.wrench_figure(
            d.t_control, d.planned_wrench, d.applied_wrench, t_applied=d.t_applied,
            unattainable=d.unattainable, segments=d.bounds),
        "pose.png": lambda: figures.pose_figure(
            d.t_plan, d.plan_pose6, d.t_sim, d.sim_pose6, segments=d.bounds, goal=d.goal),
        "path3d.png": lambda: figures.path3d_figure(
            planned.positions, sim.positions, sim.rotations, every, goal=d.goal[:3],
            axis_length=0.6 * size),
        "layout.png": lambda: _layout_png(
            v.name, tuple(tuple(float(x) for x in th.position) for th in v.thrusters),
            tuple(tuple(float(x) for x in th.direction) for th in v.thrusters),
            tuple(th.name for th in v.thrusters), tuple(d.failed),
            (hull[0], tuple(hull[1]))),
    }
    if schedule is not None:
        draw["thrusters.png"] = lambda: figures.thruster_figure(
            sched.t, sched.forces, v.thrust_limits, schedule.names, commands=schedule.command,
            command_unit=_command_unit(schedule), command_ranges=schedule.command_ranges,
            failed=d.failed, segments=d.bounds, t_end=d.duration)
    images: dict[str, bytes] = {}

    def drawn(name: str) -> Callable[[], None]:
        def step() -> None:
            images[name] = draw[name]()
        return step

    with figures.plain_text():
        for name in FIGURE_SETS[which]:
            if name in draw:
                _guarded(f"the figure {name}", drawn(name), failures)
    return images


@functools.lru_cache(maxsize=16)
def _layout_png(name: str, positions: tuple[tuple[float, ...], ...],
                directions: tuple[tuple[float, ...], ...], names: tuple[str, ...],
                failed: tuple[int, ...], hull: tuple[str, tuple[float, ...]]) -> bytes:
    """The thruster-layout figure, drawn once per vehicle layout and failure set (the
    demo's ODIN missions share one)."""
    from . import figures

    return figures.thruster_layout_figure(
        positions, directions, names, failed=failed, hull=hull,
        title=f"{name}: thruster layout (arrows: positive thrust; circle: vertical)")
