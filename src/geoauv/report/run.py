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

import functools
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..actuation import (
    CommandSchedule,
    actuation_energy,
    command_schedule,
    thrust_squared_integral,
)
from ..errors import InputError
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
from ..simulation.export import TRAJECTORY_COLUMNS
from ..vehicle.model import WRENCH_UNITS
from .contents import RUN_BYTES, RUN_FILES

__all__ = ["POSITION_TOLERANCE", "RUN_BYTES", "RUN_FILES", "run_mission", "summarise",
           "write_run_files"]

Array = NDArray[np.float64]
Progress = Callable[[str], None] | None

#: m: the default tolerance of the final position (a mission's [tolerance] may set its own).
POSITION_TOLERANCE = 0.1


#: the columns of planned.csv / simulated.csv: the pose and twist columns of the one
#: trajectory table format (:data:`geoauv.simulation.export.TRAJECTORY_COLUMNS`, which
#: ``geoauv simulate --out`` writes, adds the wrench and thrusts)
POSE_COLUMNS = tuple(TRAJECTORY_COLUMNS[:TRAJECTORY_COLUMNS.index("omega3") + 1])


# ---------------------------------------------------------------------------- helpers
def _say(progress: Progress, text: str) -> None:
    if progress is not None:
        progress(text)




def _pose6(positions: Array, rotations: Array) -> Array:
    """(n, 6): x, y, z (m), roll, pitch, yaw (degrees)."""
    return np.column_stack([positions, np.degrees(euler_from_rotation(rotations))])


# ---------------------------------------------------------------------------- the run
def run_mission(mission_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                progress: Progress = None, feedback: bool = False) -> dict[str, Any]:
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
        ``energy_wh`` (Wh, with a power model), ``planner_final_pose_error``,
        ``files`` …

    Raises
    ------
    MissionError / InputError
        for a malformed mission (nothing is written).
    """
    started = time.perf_counter()
    path = Path(mission_path)
    _say(progress, f"loading mission {path}")
    mission = load_mission(path)
    failures: list[dict[str, str]] = []
    run: MissionRun | None
    try:
        run = execute(mission, feedback=feedback, progress=progress)
    except (InputError, MemoryError):
        raise                                   # bad input (exit 2): nothing to keep
    except Exception as exc:  # noqa: BLE001 - a late failure: keep what is known
        run = None
        failures.append(_failure("planning and flight", exc))
    summary = _summary_of(mission, run, failures)
    summary["mission_file"] = str(path)

    def build(tmp: Path) -> dict[str, Any]:
        _say(progress, "writing results")
        return _write_outputs(tmp, run, summary, progress, started, failures)

    summary = build_then_replace(out_dir, build, command="run", expected=RUN_FILES,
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
            out["feasible"] = bool(run.plan.feasible and run.schedule is not None)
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
        "feasible": bool(plan.feasible and run.schedule is not None),
        "reason": plan.reason if plan.feasible or not plan.reason else plan.reason,
        "ok": run.verdict.ok,
        "verdict": run.verdict.to_json(),
        "problems": [c.text for c in run.verdict.causes
                     if c.kind not in ("unattainable", "unstable", "unholdable")],
        "segments": [s.to_json() for s in plan.segments],
        "total_time": float(plan.total_time),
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
    if not plan.feasible or run.schedule is None:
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

_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: below this a printed number is round-off and shown as 0 (m, deg, N)
_NOISE = 1e-9


def _clean(x: float | None, noise: float = _NOISE) -> float | None:
    """``x`` with round-off (|x| < noise) replaced by 0."""
    if x is None:
        return None
    return 0.0 if abs(float(x)) < noise else float(x)


def _csv_rows(n: int, keep: Any = ()) -> NDArray[np.intp]:
    """Indices of the rows written to a pose CSV of ``n`` samples (see CSV_MAX_ROWS)."""
    step = max(1, int(math.ceil(n / CSV_MAX_ROWS)))
    idx = np.arange(0, n, step)
    extra = [int(k) for k in keep if 0 <= int(k) < n]
    out = np.unique(np.concatenate([idx, [n - 1], extra])) if n else idx
    return np.asarray(out, dtype=np.intp)


def _write_pose_csv(path: Path, t: Array, positions: Array, rotations: Array,
                    twists: Array, rows: Any = None) -> None:
    """The pose CSV (:data:`POSE_COLUMNS`): 10 significant digits, rows ``rows`` only."""
    idx = np.arange(t.size) if rows is None else np.asarray(rows, dtype=int)
    euler = np.degrees(euler_from_rotation(rotations[idx]))
    quat = quaternion_from_rotation(rotations[idx])
    write_csv(path, POSE_COLUMNS,
              np.column_stack([t[idx], positions[idx], euler, quat, twists[idx]]))


def _round_doc(x: Any, digits: int = 10) -> Any:
    """A JSON-ready copy with floats kept to ``digits`` significant digits and round-off
    (|x| < 1e-12) written as 0."""
    if isinstance(x, dict):
        return {k: _round_doc(v, digits) for k, v in x.items()}
    if isinstance(x, list):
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
                   failures: list[dict[str, str]]) -> dict[str, Any]:
    """Every file of the run; a stage that fails is recorded in ``failures`` (and the
    verdict) and the others are still written: summary.json always is."""
    from ..actuation import write_command_csv, write_command_json

    images: dict[str, bytes] = {}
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
        _say(progress, "figures")
        images = _figures(run, flight, sched, commands, failures)
        for name, png in images.items():
            write_bytes(tmp / name, png)
        files = [f for f in RUN_FILES if f in ("summary.json", "report.html")
                 or (tmp / f).is_file()]
    summary["files"] = files
    _incomplete(summary, failures)
    _say(progress, "report")
    text = None
    if run is not None:
        try:
            text = _report_html(run, summary, images)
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


def _figures(run: MissionRun, flight: Flight, sched: MissionSchedule,
             schedule: CommandSchedule | None, failures: list[dict[str, str]]
             ) -> dict[str, bytes]:
    """The run's figures; one that fails is recorded in ``failures`` and left out.  Names
    are drawn as plain text (a ``$`` in a thruster's name is no formula)."""
    from ..vehicle.describe import vehicle_hull
    from . import figures

    mission, plan = run.mission, run.plan
    v = mission.vehicle
    sim, planned, controls = flight.simulation, flight.planned, sched.controls
    tg, produced = sched.t, flight.produced
    duration = float(sim.t[-1])
    w_app = produced @ v.thruster_matrix.T
    t_app = tg
    if tg.size > 1 and tg[-1] >= duration:     # a last step that holds for no time
        t_app, w_app = tg[:-1], w_app[:-1]
    if t_app[-1] < duration:                   # hold the last step to the end
        t_app, w_app = np.append(t_app, duration), np.vstack([w_app, w_app[-1]])
    units = {u for u in schedule.units if u} if schedule is not None else set()
    every = max(1, sim.t.size // 12)
    bounds = _segment_bounds(plan)
    failed = _failed(mission)
    goal = [float(x) for x in plan.goal_values]
    hull = vehicle_hull(v)
    size = 2 * hull[1][0] if hull[0] == "sphere" else max(hull[1])
    # the wrench the inputs cannot give: what the plan asks outside their span, or under
    # the "in-span" potential policy the compensation left out (as unattainable_summary)
    unatt = (getattr(controls, "dropped", None) if getattr(controls, "potential", "") ==
             "in-span" else getattr(controls, "unattainable", None))
    draw: dict[str, Callable[[], bytes]] = {
        "wrench.png": lambda: figures.wrench_figure(
            controls.t, controls.wrench, w_app, t_applied=t_app, unattainable=unatt,
            segments=bounds),
        "pose.png": lambda: figures.pose_figure(
            planned.t, _pose6(planned.positions, planned.rotations), sim.t,
            _pose6(sim.positions, sim.rotations), segments=bounds, goal=goal),
        "path3d.png": lambda: figures.path3d_figure(
            planned.positions, sim.positions, sim.rotations, every, goal=goal[:3],
            axis_length=0.6 * size),
        "layout.png": lambda: _layout_png(
            v.name, tuple(tuple(float(x) for x in th.position) for th in v.thrusters),
            tuple(tuple(float(x) for x in th.direction) for th in v.thrusters),
            tuple(th.name for th in v.thrusters), tuple(failed),
            (hull[0], tuple(hull[1]))),
    }
    if schedule is not None:
        draw["thrusters.png"] = lambda: figures.thruster_figure(
            tg, sched.forces, v.thrust_limits, schedule.names, commands=schedule.command,
            command_unit=units.pop() if len(units) == 1 else "command",
            command_ranges=schedule.command_ranges, failed=failed, segments=bounds,
            t_end=duration)
    images: dict[str, bytes] = {}

    def drawn(name: str) -> Callable[[], None]:
        def step() -> None:
            images[name] = draw[name]()
        return step

    with figures.plain_text():
        for name in ("wrench.png", "pose.png", "thrusters.png", "path3d.png", "layout.png"):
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


def _vehicle_blocks(mission: Any, images: dict[str, bytes]) -> list[Any]:
    """One compact table of values with units, the thruster table, the layout figure and
    one footnote per distinct source (hover a source number for its text)."""
    from ..vehicle import vehicle_to_json
    from ..vehicle.describe import vehicle_hull
    from ..vehicle.model import AXIS_NAMES
    from .html import Cell, Image, KeyValue, Notes, Table, fmt

    v = mission.vehicle
    vj = vehicle_to_json(v)
    prov: dict[str, str] = dict(vj.get("provenance", {}))
    notes: list[str] = []
    used: set[str] = set()

    def src(*paths: str) -> Cell:
        keys = [k for k in sorted(prov) if any(k == p or k.startswith(p + ".") for p in paths)]
        used.update(keys)
        nums = []
        for k in keys:
            text = prov[k]
            if text not in notes:
                notes.append(text)
            n = notes.index(text) + 1
            if n not in nums:
                nums.append(n)
        est = any("ESTIMATED" in prov[k] or "estimated" in prov[k].lower()[:40] for k in keys)
        label = (", ".join(f"[{n}]" for n in nums) or "—") + (" est." if est else "")
        return Cell(label, title=" | ".join(dict.fromkeys(prov[k] for k in keys)) or None)

    net = v.weight - v.buoyancy
    rows: list[list[Any]] = [
        ["density ρ", v.density, "kg/m³", src("environment.density")],
        ["gravity g", v.gravity, "m/s²", src("environment.gravity")],
        ["mass m", v.mass, "kg", src("rigid_body.mass")],
        ["weight W", v.weight, "N", src("rigid_body.weight")],
        ["buoyancy B", v.buoyancy, "N", src("rigid_body.buoyancy")],
        ["W − B", net, "N " + ("(rises)" if net < 0 else "(sinks)" if net > 0 else "(neutral)"),
         Cell("derived")],
        ["displaced volume V", v.displaced_volume, "m³", src("rigid_body.displaced_volume")],
        ["centre of gravity r_G", np.asarray(v.cg), "m", src("rigid_body.cg")],
        ["centre of buoyancy r_B", np.asarray(v.cb), "m", src("rigid_body.cb")],
        ["inertia J (diagonal)", np.diag(v.inertia), "kg·m²", src("rigid_body.inertia")],
        ["added mass (diagonal)", np.diag(v.added_mass), "kg ×3, kg·m² ×3", src("added_mass")],
        ["linear damping (diagonal)", np.diag(v.linear_damping), "N·s/m ×3, N·m·s ×3",
         src("damping.linear")],
        ["quadratic damping at 0 speed", np.asarray(v.quadratic_damping.at_zero_speed()),
         "kg/m ×3, kg·m² ×3", src("damping.quadratic")],
    ]
    qd = v.quadratic_damping
    for axis, (speed, coef) in sorted(qd.tables.items()):
        name = AXIS_NAMES[axis]
        rot = axis >= 3
        rows.append([f"{name} drag table: D at speeds {fmt(list(speed))} "
                     + ("rad/s" if rot else "m/s"), np.asarray(coef), "kg·m²" if rot else "kg/m",
                     src(f"damping.quadratic_table.{name}")])
    kind, dims = vehicle_hull(v)
    failed = set(_failed(mission))
    th_rows = []
    for k, th in enumerate(v.thrusters):
        cm = th.command_map
        th_rows.append([k + 1, th.name, "failed" if k in failed else "working",
                        np.asarray(th.position), np.asarray(th.direction),
                        f"{th.min_thrust:g} … {th.max_thrust:g}",
                        "—" if cm is None else
                        f"{cm.kind}, {cm.command_range[0]:g} … {cm.command_range[1]:g} {cm.unit}",
                        src(f"thrusters.{th.name}")])
    rest = sorted(set(prov) - used)
    if rest:
        rows.append(["other entries: " + ", ".join(rest), "", "", src(*rest)])
    hull_text = (f"sphere of radius {dims[0]:.3g} m (the displaced volume)" if kind == "sphere"
                 else "box " + " × ".join(f"{d:.3g}" for d in dims)
                 + " m (uniform box with the vehicle's mass and inertia)")
    blocks: list[Any] = [
        KeyValue([("name", v.name), ("description", vj.get("description") or "—"),
                  ("file", vj.get("source_file") or "built-in preset"),
                  ("drawn as", hull_text)]),
        Table(["parameter", "value", "unit", "source"], rows,
              caption="Parameters (SI, body frame NED; hover a source for its text)"),
        Table(["#", "name", "status", "position (m)", "direction", "thrust range (N)",
               "command map", "source"], th_rows, caption="Thrusters"),
    ]
    if "layout.png" in images:
        blocks.append(Image(images["layout.png"], alt="thruster layout",
                            caption="Thruster positions and directions seen from above and "
                                    "from starboard; failed thrusters crossed out in red."))
    if notes:
        blocks.append(Notes(notes, caption="Sources (est. marks estimated values)"))
    return blocks


def _displacement(field: Any, disp: float) -> str:
    from .html import displacement_text

    return displacement_text(field, disp)


def _report_html(run: MissionRun, s: dict[str, Any], images: dict[str, bytes]) -> str:
    from .html import (
        Image,
        KeyValue,
        Paragraph,
        Section,
        Table,
        Verdict,
        Viewer,
        named_thrusters,
        render_report,
        viewer_data,
    )

    mission, plan = run.mission, run.plan
    v = mission.vehicle
    verdict = s["verdict"]
    tol = s.get("tolerance") or {}
    pos_tol = tol.get("position", POSITION_TOLERANCE)
    sections: list[Section] = []
    head = (("OK: " if verdict["ok"] else "NOT OK: ")
            + (verdict.get("cause") or "; ".join(s["problems"])) + ".")
    outcome: list[Any] = [Verdict(head, ok=bool(verdict["ok"]))]
    others = [c.get("text") for c in verdict.get("causes", [])[1:] if c.get("text")
              and c.get("text") not in head]
    if others:
        outcome.append(Paragraph("Also: " + "; ".join(others) + "."))
    fp, goal, err = s.get("final_pose"), s.get("goal"), s.get("final_error_per_axis") or {}
    if fp and goal:
        units = ("m", "m", "m", "°", "°", "°")
        att_tol = tol.get("attitude_deg")
        outcome.append(Table(
            ["axis", "goal", "final (simulated)", "error", "tolerance"],
            [[a, _with_unit(goal[i], units[i]), _with_unit(fp[i], units[i]),
              _with_unit(err.get(a), units[i]),
              _with_unit(pos_tol if i < 3 else att_tol, "m (distance)" if i < 3 else "°")
              if (i == 0 or (i == 3 and att_tol is not None)) else ""]
             for i, a in enumerate(_AXES)],
            caption="Final pose beside the goal (NED; ZYX Euler angles)"))
    sim_s = s.get("simulation") or {}
    tsi = s.get("thrust_squared_integral") or {}
    kv: list[Any] = [
        ("feasible", s["feasible"]),
        ("planned duration", s["total_time"], "s"),
        ("simulated duration", sim_s.get("duration"), "s"),
        ("final position error |simulated − goal|", _clean(s["final_position_error"]), "m"),
        ("final attitude error (rotation angle)", _clean(s["final_attitude_error"]), "°"),
        ("max tracking deviation |planned − simulated|"
         + (" (the refined chain is aimed off the goal by the drift it absorbs)"
            if s.get("refinement") else ""), _clean(s["max_tracking_deviation"]), "m"),
        ("kinematic chain's end vs goal (SE(3) log norm, m and rad)"
         + (": the drift the refinement absorbs" if s.get("refinement") else ""),
         _clean(s["planner_final_pose_error"])),
        ("allocation status", s["allocation_status"]),
        ("saturation intervals", len(s["saturations"])),
        ("thrust² integral ∫u² dt (all thrusters)", tsi.get("total"), "N²·s"),
    ]
    if s.get("energy_wh"):
        kv.append(("electrical energy (power model)", s["energy_wh"]["total"], "Wh"))
    if sim_s:
        kv.append(("simulation", f"{sim_s['status']}: {sim_s['message']}"))
    outcome.append(KeyValue(kv, caption="Outcome"))
    fb = s.get("feedback")
    if fb:
        ol, cl = fb["open_loop"], fb["closed_loop"]
        outcome.append(Table(
            ["", "final position error", "final attitude error", "max tracking deviation",
             "verdict"],
            [["open loop (the verdict)", _with_unit(ol["final_position_error"], "m"),
              _with_unit(ol["final_attitude_error"], "°"),
              _with_unit(ol["max_tracking_deviation"], "m"),
              "OK" if s["ok"] else "NOT OK"],
             [f"feedback ({fb['controller']}" + (f", {fb['bandwidth']:g} rad/s)"
                                                  if fb["bandwidth"] is not None else ")"),
              _with_unit(cl["final_position_error"], "m"),
              _with_unit(cl["final_attitude_error"], "°"),
              _with_unit(cl["max_tracking_deviation"], "m"),
              "OK" if fb["ok"] else "NOT OK"]],
            caption="Open loop and feedback side by side (the same refined plan and schedule)"))
    sections.append(Section("Outcome", outcome))

    start = s["start"]
    sections.append(Section("Mission", [KeyValue([
        ("name", mission.name),
        ("description", mission.description or "—"),
        ("file", s.get("mission_file", mission.path)),
        ("vehicle", v.name),
        ("inputs", mission.inputs.label),
        ("start position", start[:3], "m"),
        ("start attitude (roll, pitch, yaw)", start[3:], "°"),
        ("goal position", goal[:3] if goal else None, "m"),
        ("goal attitude (roll, pitch, yaw)", goal[3:] if goal else None, "°"),
        ("mode", "explicit segments" if mission.segments else "automatic planner"),
        ("potential compensation", mission.controls.potential),
        ("drag", mission.controls.drag),
        ("control sample step", mission.controls.sample_dt, "s"),
        ("integrator", f"{mission.simulation.method}, dt {mission.simulation.dt:g} s"),
        ("extra simulated time", s["extra_time"], "s"),
    ])]))

    sections.append(Section("Vehicle", _vehicle_blocks(mission, images)))

    cj: dict[str, Any] = plan.controllability.to_json()
    dj = plan.decoupling.to_json()
    th_names = [th.name for th in v.thrusters]

    def named(val: Any) -> Any:
        if isinstance(val, list):
            return ", ".join(named(x) for x in val) or "none"
        if isinstance(val, dict) and "name" in val and "degree" in val:
            return (f"{named(val['name'])} (degree {val['degree']}, "
                    + ("neutralised)" if val.get("neutralised") else "NOT neutralised)"))
        if isinstance(val, dict):
            return ", ".join(f"{k} {named(x)}" for k, x in val.items())
        return named_thrusters(val, th_names) if isinstance(val, str) else val

    def bad_products(val: list[dict[str, Any]]) -> str:
        # the ones that decide the verdict by name; the neutralised ones counted by degree
        if not val:
            return "none"
        worst = [named(b) for b in val if not b.get("neutralised")]
        fine: dict[int, int] = {}
        for b in val:
            if b.get("neutralised"):
                fine[int(b["degree"])] = fine.get(int(b["degree"]), 0) + 1
        parts = ([f"{len(worst)} NOT neutralised: " + ", ".join(worst)] if worst else [])
        parts += [f"{n} of degree {d} neutralised" for d, n in sorted(fine.items())]
        return "; ".join(parts)

    sections.append(Section("Controllability", [KeyValue(
        [(k.replace("_", " "), bad_products(val) if k == "bad_products" else named(val))
         for k, val in cj.items()])]))
    comps = [[c["name"], c["kind"], c["dimension"], "; ".join(c["equations"]),
              c["parametrization"]] for c in dj["components"]]
    dec_blocks: list[Any] = [KeyValue([
        ("inputs", dj["inputs"]), ("rank of the input span", dj["rank"]),
        ("exact arithmetic", dj["exact"]),
        ("every field decoupling", dj["every_field_decoupling"]),
        ("drag-relevant axes", ", ".join(dj["drag_relevant_axes"]) or "none")])]
    dec_blocks.append(Table(["component", "kind", "dimension", "equations", "fields"], comps,
                            caption="Decoupling vector fields") if comps
                      else Paragraph("No decoupling vector fields."))
    dec_blocks += [Paragraph(n) for n in dj.get("notes", [])]
    sections.append(Section("Decoupling vector fields", dec_blocks))

    seg_rows = [[k + 1, sj.get("component") or "", sj["field"],
                 _displacement(sj["field"], sj["displacement"]),
                 _with_unit(sj["start_time"], "s"), _with_unit(sj["duration"], "s"), sj["scaling"]]
                for k, sj in enumerate(s["segments"])]
    sections.append(Section("Plan", [
        Table(["#", "name", "field (body twist)", "motion", "start", "duration", "scaling"],
              seg_rows, caption="Kinematic motions (numbered as on the figures)")
        if seg_rows else Paragraph("No segments" + ("." if not s["feasible"] else
                                                    ": " + (plan.reason or "no plan"))),
    ]))

    flight, sched = run.flight, run.schedule
    if flight is not None and sched is not None:
        un = s["unattainable"] or {}
        peaks = un.get("peak_per_axis") or {}
        wunits = WRENCH_UNITS
        act: list[Any] = [KeyValue([
            ("allocation status", s["allocation_status"]),
            ("max wrench residual", _clean(s.get("allocation_max_residual")), "N or N·m"),
            ("wrench the inputs cannot give, peak norm", _clean(un.get("max_norm")),
             "N or N·m"),
            ("… peak per axis", ", ".join(
                f"{k} {_clean(val):.3g} {wunits.get(k, '')}" for k, val in peaks.items()
                if val is not None) or "—"),
            ("schedule", f"{s['schedule']['steps']} steps, {s['schedule']['mode']}"
                         + ("" if s["schedule"]["step"] is None else
                            f", {s['schedule']['step']:g} s each")),
        ])]
        if s["saturations"]:
            act.append(Table(["thruster", "side", "start (s)", "end (s)", "requested (N)",
                              "limit (N)", "excess (N)"],
                             [[f"{x['number']}: {x['name']}", x["side"], x["start"], x["end"],
                               x["requested"], x["limit"], x["excess"]]
                              for x in s["saturations"]], caption="Saturations"))
        else:
            act.append(Paragraph("No thruster saturates."))
        per = tsi.get("per_thruster") or {}
        wh = (s.get("energy_wh") or {}).get("per_thruster") or {}
        act.append(Table(["thruster", "∫u² dt (N²·s)"] + (["energy (Wh)"] if wh else []),
                         [[k, val] + ([wh.get(k)] if wh else []) for k, val in per.items()],
                         caption="Thrust-squared integral per thruster"))
        sections.append(Section("Actuation", act))
        captions = {
            "wrench.png": "Control wrench σ1..σ6: planned (blue), produced by the thrusters "
                          "(orange steps) and the part the inputs cannot give (dotted red); "
                          "dotted grey lines separate the numbered motions.",
            "pose.png": "Pose: planned (dashed) and simulated (solid) on the same axes, goal "
                        "as a green star; still axes span at least 1 cm or 0.1°.",
            "thrusters.png": "Each thruster's thrust as a share of its limit (top), then the "
                             "thrust of every working, used thruster with its limits (dashed "
                             "red) and its command (grey).",
            "path3d.png": "Path in the NED frame (z down) with the simulated body axes, the "
                          "goal and the sea surface.",
        }
        sections.append(Section("Figures", [Image(images[name], alt=name,
                                                  caption=captions.get(name))
                                            for name in captions if name in images]))
        sim, planned = flight.simulation, flight.planned
        from ..vehicle.describe import vehicle_hull

        kind, dims = vehicle_hull(v)
        vdata = viewer_data(planned=(planned.t, planned.positions, planned.rotations),
                            simulated=sim, start=Pose(*plan.start), goal=Pose(*plan.goal),
                            vehicle_name=v.name,
                            vehicle_size=(2 * dims[0],) * 3 if kind == "sphere" else dims,
                            max_samples=VIEWER_MAX_SAMPLES)
        vdata["vehicle"]["shape"] = kind
        vdata["thrust"] = _viewer_thrust(v, sched.t, flight.produced, vdata)
        sections.append(Section("Motion in 3D", [Viewer(
            "Planned (dashed blue) and simulated (solid orange) motion in the NED frame, "
            "z down; the vehicle at its real size, thrust arrows scaled to the commands; "
            "drag to rotate, wheel to zoom.")]))
    else:
        vdata = None
    sections.append(Section("Files", [Paragraph(
        "Written next to this report: " + ", ".join(s["files"]) + ".")]))
    return render_report(sections, vdata, title=f"Mission {mission.name}",
                         subtitle=f"{v.name}, {mission.inputs.label} — "
                                  + ("OK" if verdict["ok"] else "NOT OK"))


def _with_unit(x: Any, unit: str) -> str:
    """A table cell with its unit (round-off shown as 0)."""
    from .html import fmt

    if x is None or x == "":
        return "—"
    if isinstance(x, list | tuple):
        return fmt([_clean(float(v)) for v in x], unit)
    return fmt(_clean(float(x)), unit)


def _viewer_thrust(v: Any, tg: Array, produced: Array, vdata: dict[str, Any]
                   ) -> dict[str, Any]:
    """Thrusters for the 3D view: body positions and directions, the limit, and the thrust
    (N, the produced forces held as steps at the schedule times ``tg``) at the viewer's
    times."""
    times = np.asarray(vdata.get("t", []), dtype=float)
    idx = np.clip(np.searchsorted(tg, times, side="right") - 1, 0, tg.size - 1)
    forces = np.round(produced[idx], 3) if times.size else np.zeros((0, v.n_thrusters))
    lo, hi = v.thrust_limits
    scale = float(np.max(np.abs(np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)]]))
                         )) if np.any(np.isfinite(lo)) or np.any(np.isfinite(hi)) else 1.0
    return {"names": [th.name for th in v.thrusters],
            "positions": [[round(float(x), 5) for x in th.position] for th in v.thrusters],
            "directions": [[round(float(x), 5) for x in th.direction] for th in v.thrusters],
            "limit": scale, "t": times, "forces": forces}
